"""Replay of BoB recoveries in MuJoCo: inside states recover, hard kicks fail, bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from bobgym.evaluation.replay import MARGINS, OUTSIDE_SCALE, Replayer, reference, replay_dataset
from bobgym.labelers.bob import BobConfig, run_bob
from bobgym.labelers.trajectory import load_points


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """The home point of the flat-foot BoB (both directions, ~15 s)."""
    path = tmp_path_factory.mktemp("bob") / "flat.parquet"
    run_bob(BobConfig(model="flat", spacing=0.04, max_points=1, x_range=(0.0, 0.6)), out=path)
    return path


@pytest.fixture(scope="module")
def replayer():
    return Replayer("flat")


@pytest.mark.parametrize("direction", ["max", "min"])
def test_home_point_recovers_just_inside_the_bob(dataset, replayer, direction):
    """The issue's check at the home point: 0.95 of the extreme velocity comes to rest, along a
    re-plan with margins (20 mm COP forward; the backward one only has 10 mm)."""
    row, w = next(p for p in load_points(dataset, "flat") if p[0]["direction"] == direction)
    outcome = replayer.replay(row, w, 0.95)
    assert outcome.recovered, outcome.reason
    assert outcome.margins in MARGINS[:2]


def test_twice_the_extreme_velocity_has_no_plan_and_falls(dataset, replayer):
    row, w = load_points(dataset, "flat")[0]
    outcome = replayer.replay(row, w, 2.0)
    assert outcome.margins is None  # no margin, not even zero, gives a recovery: outside the BoB
    assert not outcome.recovered and outcome.reason


def test_reference_interpolates_and_holds_the_last_posture():
    t = np.array([0.0, 1.0, 2.0])
    r = np.array([[0.0], [1.0], [3.0]])
    ref = [r, r + 10, r + 20]
    assert [a[0] for a in reference(t, ref, 1.5)] == [2.0, 12.0, 22.0]
    assert [a[0] for a in reference(t, ref, 0.0)] == [0.0, 10.0, 20.0]
    assert [a[0] for a in reference(t, ref, 2.5)] == [3.0, 0.0, 0.0]  # at rest after the plan


def test_dataset_replay_counts_every_ok_point(dataset):
    res = replay_dataset(dataset, "flat", shrink=0.95)
    n = len(load_points(dataset, "flat"))
    assert res["n"] == n == 2
    assert res["recovered"] + len(res["failures"]) == n
    assert res["recovered_fraction"] == res["recovered"] / n
    assert res["planned"] == n  # both inside states have a plan
    assert all(f["direction"] in ("max", "min") and f["reason"] for f in res["failures"])
    out = res["outside"]
    assert out["scale"] == OUTSIDE_SCALE and out["n"] == n
    assert len(out["recovered_points"]) == out["recovered"]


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
        (["--model", "flat", "--shrink", "0"], "shrink must be > 0"),
        (["--model", "flat", "--shrink", "-1"], "shrink must be > 0"),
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
