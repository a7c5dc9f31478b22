"""The two-foot model's coordinates and per-foot Newton-Euler forces against MuJoCo."""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np
import pytest

from bobgym import catalogue
from bobgym.labelers.model.two_feet import TwoFootModel
from bobgym.models import load_model

MODELS = catalogue.model_names(family=catalogue.TWO_LEG)


def _states(st: TwoFootModel, rng: np.random.Generator, n: int):
    m = st.model
    for _ in range(n):
        lo = np.array([m.jnt_range[m.dof_jntid[d]][0] for d in st.joint_dofs])
        hi = np.array([m.jnt_range[m.dof_jntid[d]][1] for d in st.joint_dofs])
        r = rng.uniform(np.maximum(lo, -0.6), np.minimum(hi, 0.6))
        load, beta, gamma = rng.uniform(0.1, 0.9, 3)  # a split within the cone and the sole
        split = np.array([load, load * (2 * beta - 1), load * gamma])
        yield r, rng.normal(0, 2, st.nr), rng.normal(0, 20, st.nr), split


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("stance", ["r", "l"])
def test_forces_equal_mujoco_inverse_dynamics(name: str, stance: str) -> None:
    """Both feet's reactions, the push and the hinge torques are what mj_inverse needs, to
    1e-8; the stance foot stays flat at its home pose."""
    model = load_model(name)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    st = TwoFootModel(model, stance)
    f = ca.Function(
        "ne",
        [st.r, st.rd, st.rdd, st.split, st.push],
        [st.stance_force, st.other_force, st.tau, st.com],
    )
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    ankle0 = data.site(f"ankle_{stance}").xpos.copy()
    feet = model.body(f"foot_{stance}").id, model.body(f"foot_{st.swing}").id
    trunk = model.body("trunk").id
    rng = np.random.default_rng(0)
    for r, rd, rdd, split in _states(st, rng, 40):
        push = rng.normal(0.0, 0.2 * st.rb.total_mass * 9.81)
        fs, fw, tau, com = (np.array(v).ravel() for v in f(r, rd, rdd, split, push))
        data.qpos[:], data.qvel[:], data.qacc[:] = st.full(r, rd, rdd)
        data.xfrc_applied[:] = 0.0
        data.xfrc_applied[trunk, 0] = push
        mujoco.mj_inverse(model, data)
        np.testing.assert_allclose(data.site(f"ankle_{stance}").xpos, ankle0, atol=1e-12)
        assert abs(np.arctan2(data.xmat[feet[0]][2], data.xmat[feet[0]][0])) < 1e-12
        jac = np.zeros((3, model.nv))
        gen = np.zeros(model.nv)
        mujoco.mj_jac(model, data, jac, None, data.xipos[trunk], trunk)
        gen += jac.T @ np.array([push, 0.0, 0.0])
        for body, (fx, fz, mz) in zip(feet, (fs, fw)):
            mujoco.mj_jac(model, data, jac, None, np.array([mz / fz, 0.0, 0.0]), body)
            gen += jac.T @ np.array([fx, 0.0, fz])
        gen[st.joint_dofs] += tau
        scale = np.max(np.abs(data.qfrc_inverse)) + 1.0
        np.testing.assert_allclose(gen, data.qfrc_inverse, rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(com, data.subtree_com[1], atol=1e-10)
        np.testing.assert_allclose(st.reduce(data.qpos), r, atol=0)


@pytest.mark.parametrize("name", MODELS)
def test_other_foot_wrench_stays_within_its_sole(name: str) -> None:
    """The split's parametrisation: for a load in [0, 1], |friction| <= load and 0 <= cop <= load
    (the problems' linear rows) the other foot's normal force is that share of the total, its
    friction inside the cone, its COP between its heel and toe tip."""
    model = load_model(name)
    st = TwoFootModel(model, "r")
    f = ca.Function("w", [st.r, st.rd, st.rdd, st.split, st.push],
                    [st.other_force, st.fz, st.site("heel_l"), st.site("toe_tip_l")])  # fmt: skip
    rng = np.random.default_rng(1)
    for r, rd, rdd, split in _states(st, rng, 20):
        (fx, fz, mz), total, heel, tip = (np.array(v).ravel() for v in f(r, rd, rdd, split, 0.0))
        assert fz == pytest.approx(split[0] * total[0])
        assert abs(fx) <= st.mu * abs(fz) + 1e-9
        cop = mz / fz
        assert min(heel[0], tip[0]) - 1e-9 <= cop <= max(heel[0], tip[0]) + 1e-9


@pytest.mark.parametrize("name", MODELS)
def test_floor_clearance_is_mujocos_geom_to_floor_distance(name: str) -> None:
    """The lowest of each geom's candidate points is MuJoCo's own distance from that geom to the
    floor (``mj_geomDistance``), at random postures; every geom that can touch the floor but the
    feet's is there."""
    model = load_model(name)
    st = TwoFootModel(model, "r")
    heights = st.floor_clearance()
    f = ca.Function("h", [st.r], [ca.vertcat(*[ca.mmin(v) for v in heights.values()])])
    floor = model.geom("floor").id
    touching = {
        model.geom(g).name
        for g in range(model.ngeom)
        if model.geom_contype[g]
        and g != floor
        and model.geom_bodyid[g] not in (model.body("foot_r").id, model.body("foot_l").id)
    }
    assert set(heights) == touching and touching
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    for r, rd, rdd, _ in _states(st, rng, 10):
        data.qpos[:] = st.full(r, rd, rdd)[0]
        mujoco.mj_kinematics(model, data)
        ours = np.array(f(r)).ravel()
        theirs = [mujoco.mj_geomDistance(model, data, model.geom(g).id, floor, 10.0, None)
                  for g in heights]  # fmt: skip
        np.testing.assert_allclose(ours, theirs, atol=1e-9)


def test_unknown_side_and_body_are_refused() -> None:
    model = load_model(MODELS[0])
    with pytest.raises(ValueError, match="unknown side"):
        TwoFootModel(model, "x")
    with pytest.raises(ValueError, match="not in the model"):
        TwoFootModel(model, "r", push_body="nose")
