"""Stance coordinates and Newton-Euler forces against MuJoCo (mj_inverse, mj_jac, sites)."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

from bobgym.labelers.model.stance import ROCK_DELTA, StanceModel
from bobgym.models import load_model


def _random_states(st: StanceModel, rng: np.random.Generator, n: int):
    m = st.model
    lo, hi = np.full(st.nr, -0.8), np.full(st.nr, 0.8)  # theta1 well past the pivot switch
    for k, d in enumerate(st.joint_dofs):
        lo[k + st.rocking], hi[k + st.rocking] = m.jnt_range[m.dof_jntid[d]]
    for _ in range(n):
        yield rng.uniform(lo, hi), rng.normal(0, 2, st.nr), rng.normal(0, 20, st.nr)


@pytest.mark.parametrize("name", ["flat", "segmented"])
@pytest.mark.parametrize("push_body", ["trunk", "thigh"])
def test_newton_euler_equals_mujoco_inverse_dynamics(name: str, push_body: str) -> None:
    """Ground reaction, COP and torques, with a push on a body (MuJoCo's ``xfrc_applied`` at
    its COM): what mj_inverse needs, to 1e-8."""
    model = load_model(name)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    st = StanceModel(model, rocking=name == "segmented", push_body=push_body)
    f = ca.Function(
        "ne",
        [st.r, st.rd, st.rdd, st.toe_share, st.push],
        [st.fx, st.fz, st.px, st.tau, st.com],
    )
    data = mujoco.MjData(model)
    foot, toe = model.body("foot").id, model.body("toe").id
    pushed = model.body(push_body).id
    rng = np.random.default_rng(0)
    for r, rd, rdd in _random_states(st, rng, 100):
        share = rng.uniform() if name == "segmented" else 0.0
        push = rng.normal(0.0, 300.0)
        fx, fz, px, tau, com = (np.array(v).ravel() for v in f(r, rd, rdd, share, push))
        data.qpos[:], data.qvel[:], data.qacc[:] = st.full(r, rd, rdd)
        data.xfrc_applied[:] = 0.0
        data.xfrc_applied[pushed, 0] = push
        mujoco.mj_inverse(model, data)
        jac = np.zeros((3, model.nv))
        gen = np.zeros(model.nv)
        # mj_inverse returns every applied force: xfrc_applied's J^T f is part of it
        mujoco.mj_jac(model, data, jac, None, data.xipos[pushed], pushed)
        gen += jac.T @ np.array([push, 0.0, 0.0])
        for body, w in ((foot, 1 - share), (toe, share)):
            mujoco.mj_jac(model, data, jac, None, np.array([px[0], 0.0, 0.0]), body)
            gen += w * jac.T @ np.array([fx[0], 0.0, fz[0]])
        gen[st.joint_dofs] += tau
        scale = np.max(np.abs(data.qfrc_inverse)) + 1.0
        np.testing.assert_allclose(gen, data.qfrc_inverse, rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(com, data.subtree_com[1], atol=1e-10)


def test_rocking_foot_rolls_on_heel_or_ball_without_slipping() -> None:
    model = load_model("segmented")
    st = StanceModel(model, rocking=True)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    heel0, ball0 = data.site("heel").xpos.copy(), data.site("ball").xpos.copy()
    rng = np.random.default_rng(1)
    pivots = {"heel": 0, "ball": 0}
    sink = 0.14 * ROCK_DELTA * st.rock_length  # the switch's most heel or ball sink, at theta1 ~ 0
    for r, _, _ in _random_states(st, rng, 50):
        data.qpos[:] = st.full(r, np.zeros(st.nr))[0]
        mujoco.mj_kinematics(model, data)
        foot_pitch = np.arctan2(data.body("foot").xmat[2], data.body("foot").xmat[0])
        assert foot_pitch == pytest.approx(-r[0], abs=1e-12)
        assert np.allclose(st.reduce(data.qpos), r, atol=1e-12)
        if r[0] > 10 * ROCK_DELTA:  # rocking back on the heel
            np.testing.assert_allclose(data.site("heel").xpos, heel0, atol=1e-9)
            pivots["heel"] += 1
        elif r[0] < -10 * ROCK_DELTA:  # heel lifted, rolling on the ball
            np.testing.assert_allclose(data.site("ball").xpos, ball0, atol=1e-9)
            pivots["ball"] += 1
        assert min(data.site("heel").xpos[2], data.site("ball").xpos[2]) > -1.01 * sink
    assert min(pivots.values()) >= 5, pivots
