"""Whole-body BoB problems: constraints hold at quiet stance and flag a violating state."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

from bobgym.labelers.bob import make_problem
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
    q = np.array(data.qpos)
    zero = np.zeros(problem.nv)
    viol, names = _path_values(problem, q, zero, zero)
    assert np.max(viol) <= 1.0, names[int(np.argmax(viol))]
    # a large forward whole-body acceleration puts the COP far behind the heel / breaks friction
    qdd = zero.copy()
    qdd[0] = 30.0
    viol, names = _path_values(problem, q, zero, qdd)
    bad = {n for n, v in zip(names, viol) if v > 1.0}
    assert bad & {"cop >= LL", "friction+", "friction-"}
    assert problem.home_x() == pytest.approx(0.001, abs=1e-3)  # paper: x0 = 0.001 m
