"""Replay of BoB recoveries in MuJoCo: the tracking holds a rest, a hard kick fails, bad input."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from bobgym.labelers.bob import BobConfig, run_bob
from bobgym.labelers.trajectory import load_recoveries
from bobgym.training.replay import OUTSIDE_SCALE, Replayer, replay_dataset


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """The home point of the flat-foot BoB (both directions, ~15 s)."""
    path = tmp_path_factory.mktemp("bob") / "flat.parquet"
    run_bob(BobConfig(model="flat", spacing=0.04, max_points=1, x_range=(0.0, 0.6)), out=path)
    return path


@pytest.fixture(scope="module")
def recovery(dataset):
    return load_recoveries(dataset, "flat")[0]


def held(rec, kick=0.0):
    """The recovery's final rest state held for the whole horizon, started with ``kick`` times
    the optimal initial velocity."""
    n = len(rec.t)
    qvel = np.zeros_like(rec.qvel)
    qvel[0] = kick * rec.qvel[0]
    return dataclasses.replace(
        rec,
        qpos=np.repeat(rec.qpos[-1:], n, axis=0),
        qvel=qvel,
        qacc=np.zeros_like(rec.qacc),
        ctrl=np.repeat(rec.ctrl[-1:], n, axis=0),
    )


def test_tracking_brings_a_mild_push_to_rest(recovery):
    # 0.1 of the optimal initial velocity (~0.07 m/s COM); feedforward alone (BANDWIDTH 0) tips
    outcome = Replayer("flat").replay(held(recovery, kick=0.1), 1.0)
    assert outcome.recovered, outcome.reason


def test_hard_kick_does_not_recover(recovery):
    outcome = Replayer("flat").replay(held(recovery, kick=3.0), 1.0)
    assert not outcome.recovered and outcome.reason


def test_dataset_replay_counts_every_ok_point(dataset):
    res = replay_dataset(dataset, "flat", shrink=0.95)
    n = len(load_recoveries(dataset, "flat"))
    assert res["n"] == n == 2
    assert res["recovered"] + len(res["failures"]) == n
    assert res["recovered_fraction"] == res["recovered"] / n
    assert all(f["direction"] in ("max", "min") and f["reason"] for f in res["failures"])
    assert res["outside"]["scale"] == OUTSIDE_SCALE and res["outside"]["n"] == n


def test_video_writes_gifs(dataset, tmp_path):
    res = replay_dataset(dataset, "flat", video=tmp_path, n_videos=1)
    assert len(res["videos"]) == 1 and (tmp_path / res["videos"][0]).stat().st_size > 1000


def bobgym(*args):
    return subprocess.run(
        [sys.executable, "-m", "bobgym.cli", "replay", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--model", "lip"], "invalid choice"),
        (["--model", "flat", "--shrink", "0"], "--shrink must be > 0"),
        (["--model", "flat", "--shrink", "-1"], "--shrink must be > 0"),
    ],
)
def test_bad_input_is_one_line(args, message):
    result = bobgym(*args)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and message in result.stderr


def test_dataset_of_another_model_is_refused(dataset):
    result = bobgym("--model", "segmented", "--dataset", str(dataset), "--json")
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "do not match model 'segmented'" in result.stderr
    with pytest.raises(json.JSONDecodeError):
        json.loads(result.stdout)
