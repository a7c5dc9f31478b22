"""Labeling chains of states: warm starts give the cold labels, a killed run loses nothing it
wrote, and Ray labels as the local processes do."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bobgym.labelers import margins
from bobgym.labelers.margins import chains_of, label_states

STATES = [(0.02, 0.2), (0.025, 0.21), (0.03, 0.22), (-0.03, -0.1), (-0.035, -0.12)]


@pytest.fixture()
def states(tmp_path):
    path = tmp_path / "states.parquet"
    rows = [{"id": i, "chain": int(i >= 3), "qpos": [x], "qvel": [v]}
            for i, (x, v) in enumerate(STATES)]  # fmt: skip
    pq.write_table(pa.Table.from_pylist(rows), path)
    return path


def _ends(rows):
    return np.array([[r["s_min"], r["s_max"]] for r in rows])


def test_chains_group_rows_in_file_order():
    rows = [{"id": 0, "chain": 5}, {"id": 1}, {"id": 2, "chain": 5}, {"id": 3, "chain": 1}]
    assert [[r["id"] for r in c] for c in chains_of(rows)] == [[0, 2], [1], [3]]


def test_warm_chains_label_as_cold_solves(states, tmp_path):
    warm = label_states("lip", states)["rows"]
    t = pq.read_table(states).drop(["chain"])
    cold_states = tmp_path / "cold.parquet"
    pq.write_table(t, cold_states)
    cold = label_states("lip", cold_states)["rows"]
    assert _ends(warm) == pytest.approx(_ends(cold), abs=1e-6)


def test_a_spent_solve_budget_is_a_failure_never_a_label(states):
    """With a CPU budget below one IPOPT iteration's, every solve ends ``max_time``: no margin,
    no class."""
    rows = label_states("lip", states, max_solve_s=1e-6)["rows"]
    for r in rows:
        assert (r["status_min"], r["status_max"]) == ("max_time", "max_time")
        assert r["s_min"] is None and r["s_max"] is None and r["balanced"] is None
    with pytest.raises(ValueError, match="max_solve_s must be > 0"):
        label_states("lip", states, max_solve_s=0.0)


def test_a_killed_run_resumes_with_what_it_wrote(states, tmp_path, monkeypatch):
    out = tmp_path / "labels.parquet"
    real = margins._label_chain

    def dies_on_the_second_chain(labeler, rows):
        if rows[0]["id"] >= 3:
            raise KeyboardInterrupt
        return real(labeler, rows)

    monkeypatch.setattr(margins, "_label_chain", dies_on_the_second_chain)
    with pytest.raises(KeyboardInterrupt):
        label_states("lip", states, out)
    assert not out.exists() and len(list(margins.ds.parts_dir(out).glob("*.parquet"))) == 3
    monkeypatch.setattr(margins, "_label_chain", real)
    again = label_states("lip", states, out)
    assert again["resumed"] == 3 and again["states"] == 5
    assert _ends(again["rows"]) == pytest.approx(_ends(label_states("lip", states)["rows"]))


def test_ray_labels_as_local_processes(states):
    pytest.importorskip("ray")
    import ray

    try:
        on_ray = label_states("lip", states, workers=2, backend="ray")["rows"]
    finally:
        ray.shutdown()
    assert _ends(on_ray) == pytest.approx(_ends(label_states("lip", states)["rows"]), abs=1e-9)


def test_a_run_does_not_resume_rows_of_another_trunk_bound(states, tmp_path):
    out = tmp_path / "labels.parquet"
    rows = label_states("lip", states, out)["rows"]
    assert {r["trunk_pitch"] for r in rows} == {None}
    table = pq.read_table(out)
    bounded = table.set_column(
        table.schema.get_field_index("trunk_pitch"), "trunk_pitch", pa.array([0.5] * len(rows))
    )
    pq.write_table(bounded, out)
    with pytest.raises(ValueError, match="trunk-pitch bound"):
        label_states("lip", states, out)
