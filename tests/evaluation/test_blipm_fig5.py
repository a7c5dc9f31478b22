"""The bLIPM paper's Fig. 5 experiments (evaluation/blipm_fig5.py) and their command."""

import json

import pytest

from bobgym.cli import main
from bobgym.evaluation import blipm_fig5 as ex
from bobgym.evaluation.scoring import grid_then_bisect


def test_scenario_fig5a():
    result = ex.scenario()
    s = result["summary"]
    assert set(s) == {
        "fell",
        "steps_to_stop",
        "max_backward_speed",
        "corrective_steps",
        "final_speed_mean",
    }
    assert not s["fell"]
    assert s["steps_to_stop"] is not None and s["steps_to_stop"] <= 4  # stands after v* = 0
    assert s["corrective_steps"] is not None  # and again after the -60 % bw push
    assert s["max_backward_speed"] < -1.0  # the -60 % bw push drives it backward
    assert s["final_speed_mean"] == pytest.approx(1.5, rel=0.1)
    kinds = {e["type"] for e in result["events"]}
    assert {"touchdown", "liftoff", "push", "target_speed"} <= kinds
    pushes = [e for e in result["events"] if e["type"] == "push"]
    assert [(e["t"], e["percent_bw"]) for e in pushes] == [(4.5, -60.0), (9.0, 160.0)]
    uncontrolled = ex.uncontrolled_speed(result["trajectory"], result["mass"])
    after = result["trajectory"].time > 4.9
    assert uncontrolled[after][0] == pytest.approx(-0.6 * 9.81 * 0.35, rel=1e-2)  # < -2 m/s


def test_push_survival_is_monotone_and_symmetric_coarse():
    assert ex.survives_standing_push(20.0, None, horizon=3.0)
    assert not ex.survives_standing_push(1000.0, None, horizon=3.0)
    for bw in (60.0, 120.0):  # the standing start is symmetric: so is the outcome
        assert ex.survives_standing_push(bw, 400.0, horizon=3.0) == ex.survives_standing_push(
            -bw, 400.0, horizon=3.0
        )


def test_grid_then_bisect_never_reports_a_value_above_a_failing_grid_point():
    def survives(v):  # not monotone: fails in (30, 50), survives again above
        return v <= 30.0 or v >= 50.0

    assert grid_then_bisect(survives, [20.0, 40.0, 60.0, 80.0, 100.0], 0.5) == pytest.approx(
        30.0, abs=0.5
    )
    assert grid_then_bisect(lambda v: v <= 3.3, [10.0], 0.01) == pytest.approx(3.3, abs=0.01)
    assert grid_then_bisect(lambda v: True, [20.0, 100.0], 0.5) == 100.0


def test_constant_force_coarse():
    assert ex.survives_constant_force(0.0, duration=6.0)
    assert not ex.survives_constant_force(60.0, duration=6.0)


def test_cli_scenario_json_and_errors(capsys, tmp_path):
    plot = tmp_path / "fig5a.png"
    assert main(["blipm", "scenario", "--json", "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"summary", "events"} and plot.stat().st_size > 1000
    assert main(["blipm", "push-sweep", "--torques", "-5"]) == 2
    assert "positive" in capsys.readouterr().err
    assert main(["blipm", "constant-force", "--target-speed", "9"]) == 2
    assert main(["blipm", "nonsense"]) == 2
