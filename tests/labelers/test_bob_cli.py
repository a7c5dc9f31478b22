"""The ``bobgym bob`` command, the dataset (schema, hash, resume, kill) and bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bobgym.cli import main
from bobgym.labelers import dataset as ds
from bobgym.labelers.bob import BobConfig, make_problem, run_bob, run_chain
from bobgym.models import custom_numeric, load_model, model_hash


def test_json_output_and_files(tmp_path, capsys) -> None:
    out = tmp_path / "lip.parquet"
    png = tmp_path / "lip.png"
    rc = main(
        [
            "bob",
            "--model",
            "lip",
            "--spacing",
            "0.3",
            "--out",
            str(out),
            "--plot",
            str(png),
            "--json",
        ]
    )
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    for k in (
        "model",
        "model_hash",
        "spacing",
        "y",
        "points",
        "wall_s",
        "solves",
        "median_solve_s",
    ):
        assert k in res
    assert res["model_hash"] == model_hash("lip")
    assert all(set(p) == {"x", "v_min", "v_max", "status_min", "status_max"} for p in res["points"])
    bad = [p for p in res["points"] if p["status_max"] != "ok"]
    assert bad and all(p["v_max"] is None for p in bad)
    table = ds.load_dataset(out, "lip", model_hash("lip"))
    assert table.num_rows == res["solves"]
    assert set(table.column("version").to_pylist()) == {ds.package_version()}
    assert pq.read_table(ds.traj_path(out)).num_rows == table.num_rows
    assert png.stat().st_size > 1000
    assert not ds.parts_dir(out).exists()


def test_resume_skips_finished_rows(tmp_path) -> None:
    out = tmp_path / "lip.parquet"
    cfg = BobConfig(model="lip", spacing=0.3)
    run_chain(cfg, "max", [[0.0, 0.3]], str(out), {})  # as if killed after two points
    first = {ds.key(r): r["solve_s"] for r in ds.read_all(out, "lip", model_hash("lip"))[0]}
    assert len(first) == 2
    res = run_bob(cfg, out=out)
    rows = ds.load_dataset(out, "lip", model_hash("lip")).to_pylist()
    again = {ds.key(r): r["solve_s"] for r in rows}
    assert all(again[k] == v for k, v in first.items())  # reused, not re-solved
    assert len(rows) == res["solves"]
    n = len(rows)
    run_bob(cfg, out=out)
    assert ds.load_dataset(out, "lip", model_hash("lip")).num_rows == n


def test_kill_loses_nothing_written(tmp_path) -> None:
    out = tmp_path / "k.parquet"
    cmd = [
        sys.executable,
        "-m",
        "bobgym.cli",
        "bob",
        "--model",
        "lip",
        "--spacing",
        "0.01",
        "--out",
        str(out),
        "--json",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parts = ds.parts_dir(out)
    t0 = time.time()
    while time.time() - t0 < 60 and len(list(parts.glob("*.parquet"))) < 5:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    written = list(parts.glob("*.parquet"))
    assert len(written) >= 5
    for f in written:  # every part file is complete (atomic writes)
        assert pq.read_table(f).num_rows == 1
    before = {ds.key(r): r["solve_s"] for r in ds.read_all(out, "lip", model_hash("lip"))[0]}
    run_bob(BobConfig(model="lip", spacing=0.01), out=out)
    after = {
        ds.key(r): r["solve_s"] for r in ds.load_dataset(out, "lip", model_hash("lip")).to_pylist()
    }
    assert all(after[k] == v for k, v in before.items())
    assert len(after) > len(before)


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["bob", "--model", "nope"], "invalid choice"),
        (["bob", "--model", "lip", "--spacing", "0"], "spacing"),
        (["bob", "--model", "lip", "--spacing", "-0.1"], "spacing"),
        (["bob", "--model", "lip", "--workers", "0"], "workers"),
    ],
)
def test_bad_input(argv, msg, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_library_checks_its_parameters_by_name() -> None:
    with pytest.raises(ValueError, match="unknown BoB model 'blipm'; choose segmented, flat, lip"):
        BobConfig(model="blipm")
    with pytest.raises(ValueError, match="^workers must be >= 1, got 0$"):
        run_bob(BobConfig(model="lip"), workers=0)
    with pytest.raises(ValueError, match="unknown BoB model"):
        make_problem("nope")
    assert BobConfig(model="lip").y == custom_numeric(load_model("lip"), "lip_y0") == 1.12


def test_corrupt_and_mismatched_dataset(tmp_path, capsys) -> None:
    corrupt = tmp_path / "c.parquet"
    corrupt.write_bytes(b"not parquet at all")
    assert main(["bob", "--model", "lip", "--out", str(corrupt)]) == 2
    assert "not a readable Parquet" in capsys.readouterr().err
    wrong = tmp_path / "w.parquet"
    pq.write_table(pa.table({"a": [1]}), wrong)
    assert main(["bob", "--model", "lip", "--out", str(wrong)]) == 2
    assert "missing columns" in capsys.readouterr().err
    out = tmp_path / "lip.parquet"
    run_bob(BobConfig(model="lip", spacing=0.5), out=out)
    t = pq.read_table(out)
    hashes = pa.array(["0000deadbeef0000"] * t.num_rows)
    pq.write_table(t.set_column(t.schema.get_field_index("model_hash"), "model_hash", hashes), out)
    assert main(["bob", "--model", "lip", "--out", str(out)]) == 2
    assert "do not match" in capsys.readouterr().err
    with pytest.raises(ValueError, match="do not match"):
        ds.load_dataset(out, "lip", model_hash("lip"))
    os.remove(out)
