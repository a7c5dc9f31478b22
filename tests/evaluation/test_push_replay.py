"""Replay of the push-protocol boundary in MuJoCo: 1.2 J* has no plan; bad model refused."""

import pytest

from bobgym.evaluation.push_replay import PushReplayer
from bobgym.labelers.push_boundary import (
    PushConfig,
    load_push_boundary,
    load_push_trajectories,
    run_push,
)


@pytest.fixture(scope="module")
def boundary(flat_home_push):
    """The flat foot's home point, both directions."""
    path = flat_home_push
    return load_push_boundary(path, "flat"), load_push_trajectories(path, "flat")


def test_beyond_the_boundary_impulse_there_is_no_plan(boundary):
    b, trajectories = boundary
    point = next(p for p in b.points if p.direction == 1 and p.lean == 0.0)  # home
    assert point.impulse == pytest.approx(33.2, abs=0.5)  # measured, docs/ground_truth.md
    assert (round(point.x, 4), 1) in trajectories
    outcome = PushReplayer(b, trajectories).replay(point, 1.2)
    assert not outcome.recovered and outcome.reason.startswith("no plan")
    assert outcome.impulse == pytest.approx(1.2 * point.impulse)


def test_lip_boundary_is_refused(tmp_path):
    out = tmp_path / "lip.push.parquet"
    run_push(PushConfig("lip", max_points=1), out=out)
    with pytest.raises(ValueError, match="whole-body model"):
        PushReplayer(load_push_boundary(out, "lip"))


def test_replay_command_refuses_a_missing_boundary(tmp_path, capsys):
    from bobgym.cli import main

    assert main(["replay", "--model", "flat", "--push", str(tmp_path / "none.parquet")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such push-protocol dataset" in err
