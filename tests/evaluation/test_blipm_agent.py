"""The shipped bLIPM agents and the policy-generic push experiments (issue 6)."""

import json
import pickle

import pytest

from bobgym.cli import main
from bobgym.evaluation import blipm_fig5 as ex
from bobgym.evaluation.blipm_agent import BLIPMPolicy


def _shipped(env_id):
    return BLIPMPolicy("pretrained", env_id)


def test_shipped_stand_agent_recovers_a_small_push_not_a_large_one():
    stand = _shipped("BLIPMStand-v0")
    assert stand.frame_skip == 10  # acts at its training rate
    assert ex.survives_standing_push(40.0, None, policy=stand)
    # the reactive controller recovers from this one (max 298.75 % bw), the agent does not
    assert not ex.survives_standing_push(-200.0, None, policy=stand)


def test_shipped_walk_agent_standing_push_check():
    walk = _shipped("BLIPMWalk-v0")
    assert walk.frame_skip == 10
    assert ex.survives_standing_push(40.0, None, policy=walk)
    assert not ex.survives_standing_push(400.0, None, policy=walk)
    # walking at 1.25 m/s (docs/blipm.md): limits 219.4 % bw forward and 113.1 % bw backward,
    # the grid's first failures at 220 and 120
    assert ex.survives_walking_push(200.0, None, policy=walk)
    assert not ex.survives_walking_push(220.0, None, policy=walk)
    assert ex.survives_walking_push(-100.0, None, policy=walk)
    assert not ex.survives_walking_push(-120.0, None, policy=walk)


def test_controller_answers_as_before_the_policy_argument():
    """Values measured with the controller-only code (git HEAD before issue 6)."""
    controller = BLIPMPolicy()
    assert controller.frame_skip == 1
    for bw, recovered in ((20.0, True), (100.0, True), (-60.0, True), (250.0, True),
                          (300.0, False)):  # fmt: skip
        assert ex.survives_standing_push(bw, None, policy=controller) is recovered
    assert ex.max_standing_push(450.0, 1.0, policy=controller) == 157.5  # docs/blipm.md table


def test_walking_push_controller_coarse():
    assert ex.survives_walking_push(100.0, None)
    assert not ex.survives_walking_push(250.0, None)  # forward limit 176.25 % bw


def test_policy_is_picklable_and_bad_agents_are_one_line_errors(capsys):
    stand = _shipped("BLIPMStand-v0")
    assert pickle.loads(pickle.dumps(stand)) == stand  # travels to the sweep's workers
    assert BLIPMPolicy(decision_steps=10).frame_skip == 10
    with pytest.raises(ValueError, match="no such file"):
        BLIPMPolicy("no/such/run", "BLIPMStand-v0")
    with pytest.raises(ValueError, match="unknown bLIPM env"):
        BLIPMPolicy("pretrained", "LIPStand-v0")
    assert main(["blipm", "compare", "--agent", "no/such/run"]) == 2
    assert main(["blipm", "compare", "--agent-env", "Nope-v0"]) == 2
    assert main(["blipm", "push-sweep", "--agent", "no/such/run", "--torques", "400"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("bobgym: error:") for line in err)


def test_cli_compare_json_controller(capsys):
    args = ["blipm", "compare", "--agent", "controller", "--push-step", "200", "--push-tol",
            "100", "--workers", "1", "--json"]  # fmt: skip
    assert main(args) == 0
    (row,) = json.loads(capsys.readouterr().out)["rows"]
    assert row["agent"] == "controller" and row["tau_max"] == 1000.0
    assert row["max_standing_push_forward_bw"] == 200.0  # 200 and 300 recovered, 400 not
    assert row["max_walking_push_forward_bw"] == 100.0  # 100 recovered, 200 not
    assert row["max_standing_push_forward_Ns"] == pytest.approx(
        row["max_standing_push_forward_bw"] / 100 * 50 * 9.81 * 0.1, abs=1e-3
    )
    assert row["walking_speed"] == pytest.approx(1.25, rel=0.02)
