"""Whole-body BoB problems: constraints hold at quiet stance and flag a violating state."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

from bobgym.labelers import dataset as ds
from bobgym.labelers.analysis.lip import lip_boundary, lip_params_from_model
from bobgym.labelers.bob import BobConfig, make_problem, run_bob
from bobgym.models import load_model, model_hash
from bobgym.models.posture import stand


def _path_values(problem, q, qd, qdd):
    sq, sqd, sqdd = (ca.SX.sym(n, problem.nv) for n in ("q", "qd", "qdd"))
    c = problem.path(sq, sqd, sqdd)
    f = ca.Function("p", [sq, sqd, sqdd], [c.stacked()])
    v = np.array(f(q, qd, qdd)).ravel()
    viol = np.maximum(np.array(c.lb) - v, v - np.array(c.ub)) / np.array(c.tol)
    return viol, c.names


@pytest.mark.parametrize("name", ["flat", "segmented"])
def test_quiet_stance_is_feasible_and_push_is_not(name: str) -> None:
    problem = make_problem(name)
    data = mujoco.MjData(problem.model)
    stand(problem.model, data, {"knee": 0.1, "ankle": -0.05})
    q = problem.stance.reduce(data.qpos)
    zero = np.zeros(problem.nv)
    viol, names = _path_values(problem, q, zero, zero)
    assert np.max(viol) <= 1.0, names[int(np.argmax(viol))]
    # a fast forward lean of the whole body moves the COP out of the foot / breaks friction
    qdd = zero.copy()
    qdd[problem.index("ankle")] = -30.0
    viol, names = _path_values(problem, q, zero, qdd)
    bad = {n for n, v in zip(names, viol) if v > 1.0}
    assert bad & {"cop >= LL", "friction+", "friction-"}
    assert problem.home_x() == pytest.approx(0.001, abs=1e-3)  # paper: x0 = 0.001 m


@pytest.fixture(scope="module")
def home_points() -> dict:
    """A small BoB of each whole-body model: the home point and its forward neighbour (the
    forward chains only, each warm-starting its second point from the first)."""
    out = {}
    for name in ("flat", "segmented"):
        cfg = BobConfig(model=name, spacing=0.04, max_points=2, x_range=(0.0, 0.6))
        res = run_bob(cfg, workers=2)
        out[name] = {round(p["x"], 3): p for p in res["points"]}
    return out


def test_small_whole_body_bob_is_valid_and_ordered(home_points: dict) -> None:
    """Both directions solve and pass the re-check at home; both bodies absorb more velocity than
    the LIP, and heel rocking lets the segmented foot absorb more backward velocity than the flat
    foot. (Forward, the segmented foot's COP on the toe is limited by the toe flexors, which the
    rigid flat foot does not have: see docs/labeler.md.)"""
    lip = lip_params_from_model(load_model("lip"))
    flat, seg = home_points["flat"][0.001], home_points["segmented"][0.001]
    for p in (flat, seg):
        assert p["status_max"] == "ok" and p["status_min"] == "ok", p
    lip_min, lip_max = lip_boundary(0.001, lip)
    assert min(seg["v_max"], flat["v_max"]) > lip_max > 0
    assert seg["v_min"] < flat["v_min"] < lip_min < 0
    for name in ("flat", "segmented"):  # both segments slope down, as the LIP's
        home, ahead = home_points[name][0.001], home_points[name][0.041]
        assert ahead["status_min"] == "ok" and ahead["status_max"] == "ok", ahead
        assert ahead["v_min"] < home["v_min"] and ahead["v_max"] < home["v_max"]


def test_velocity_continuation_extends_the_optima_and_resume_keeps_them_apart(tmp_path) -> None:
    """``extend``: from the optimum's own initial state at a higher velocity scale the labeler
    still finds a re-checked recovery (IPOPT's optimum is local and regularised), so the value is
    that scale times the optimum's; a plain dataset's rows are not reused by an extended run."""
    out = tmp_path / "flat.parquet"
    cfg = dict(model="flat", spacing=0.04, x_range=(0.0, 0.01))  # the home point only
    plain = run_bob(BobConfig(**cfg), out=out)
    extended = run_bob(BobConfig(**cfg, extend=True), out=out)
    assert not plain["extend"] and extended["extend"] and extended["solves"] == 2
    rows = {r["direction"]: r for r in ds.load_dataset(out, "flat", model_hash("flat")).to_pylist()}
    for p0, p1 in zip(plain["points"], extended["points"]):
        for d, sign in (("max", 1), ("min", -1)):
            row = rows[d]
            assert row["status"] == "ok" and row["violation"] <= 1.0
            assert row["scale"] > 1.0
            assert p1[f"v_{d}"] == pytest.approx(row["scale"] * p0[f"v_{d}"], rel=1e-9)
            assert sign * p1[f"v_{d}"] > sign * p0[f"v_{d}"]
    again = run_bob(BobConfig(**cfg, extend=True), out=out)  # now reused as they are
    assert again["points"] == extended["points"]
