"""The CasADi dynamics built from an MjModel equal MuJoCo's own at random states."""

from __future__ import annotations

import os

import gymnasium
import mujoco
import numpy as np
import pytest

from bobgym.labelers.model.dynamics import RigidBodyModel, actuated_limits

CHAIN_XML = """
<mujoco>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="root" pos="0 0 1">
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0.05 0 0.1"/>
      <inertial pos="0.01 0 -0.2" quat="0.9 0 0.3 0" mass="7" diaginertia="0.3 0.25 0.05"/>
      <body name="b1" pos="0 0 -0.4" quat="0.95 0 -0.31 0">
        <joint name="j1" type="hinge" axis="0 1 0" pos="0 0 0.02" armature="0.03"/>
        <inertial pos="0.02 0 -0.2" mass="3" diaginertia="0.05 0.04 0.01"/>
        <body name="b2" pos="0.01 0 -0.4">
          <joint name="j2" type="hinge" axis="0 -1 0" armature="0.01"/>
          <inertial pos="0.05 0 -0.02" quat="0.7 0 0.7 0" mass="1.2"
                    diaginertia="0.01 0.009 0.002"/>
          <site name="tip" pos="0.1 0 -0.05"/>
        </body>
      </body>
      <body name="b3" pos="0 0 0.1">
        <joint name="j3" type="hinge" axis="0 1 0" range="-1 1"/>
        <inertial pos="0 0 0.3" mass="20" diaginertia="1.1 1.0 0.2"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" gear="2" ctrlrange="-50 80" ctrllimited="true"/>
  </actuator>
</mujoco>
"""


def _walker_path() -> str:
    base = os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets")
    return os.path.join(base, "walker2d_v5.xml")


def _models() -> list[tuple[str, mujoco.MjModel]]:
    out = [("chain", mujoco.MjModel.from_xml_string(CHAIN_XML))]
    if os.path.exists(_walker_path()):
        out.append(("walker2d", mujoco.MjModel.from_xml_path(_walker_path())))
    from bobgym.catalogue import model_names
    from bobgym.models import load_model

    out += [(name, load_model(name)) for name in model_names()]
    return out


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.mark.parametrize("name,model", _models(), ids=[n for n, _ in _models()])
def test_dynamics_match_mujoco(name: str, model: mujoco.MjModel) -> None:
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    rb = RigidBodyModel(model)
    f = rb.functions()
    fx, fy, px = rb.planar_cop()
    import casadi as ca

    cop = ca.Function("cop", [rb.q, rb.qd, rb.qdd], [ca.vertcat(fx, fy, px)])
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    root = 1
    for _ in range(100):
        q = model.qpos0 + rng.uniform(-0.6, 0.6, model.nq)
        qd = rng.uniform(-2, 2, model.nv)
        qdd = rng.uniform(-5, 5, model.nv)
        data.qpos[:] = q
        data.qvel[:] = qd
        data.qacc[:] = qdd
        mujoco.mj_forward(model, data)
        full_m = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full_m)
        assert _rel(np.array(f["mass_matrix"](q, qd, qdd)), full_m) < 1e-8
        assert _rel(np.array(f["bias"](q, qd, qdd)).ravel(), data.qfrc_bias) < 1e-8
        data.qacc[:] = qdd
        mujoco.mj_inverse(model, data)
        tau = data.qfrc_inverse + data.qfrc_passive
        assert _rel(np.array(f["passive"](q, qd, qdd)).ravel(), data.qfrc_passive) < 1e-8
        assert _rel(np.array(f["inverse_dynamics"](q, qd, qdd)).ravel(), tau) < 1e-8
        mujoco.mj_subtreeVel(model, data)
        com = np.array(f["com"](q, qd, qdd)).ravel()
        assert _rel(com, data.subtree_com[root]) < 1e-8
        mass = rb.total_mass
        assert _rel(np.array(f["com_vel"](q, qd, qdd)).ravel(), data.subtree_linvel[root]) < 1e-8
        assert _rel(np.array(f["ang_mom"](q, qd, qdd)).ravel(), data.subtree_angmom[root]) < 1e-8
        if name in ("chain", "segmented", "flat"):
            # planar floating root (slide x, slide z, hinge y): the root rows of the inverse
            # dynamics are the net external wrench -> checks COM acceleration, Hdot and the COP.
            acc = np.array(f["com_acc"](q, qd, qdd)).ravel()
            hdot = np.array(f["ang_mom_rate"](q, qd, qdd)).ravel()
            g = model.opt.gravity
            force = mass * (acc - g)
            assert _rel(force[[0, 2]], tau[[0, 1]]) < 1e-8
            anchor = data.xanchor[model.body_jntadr[root] + 2]
            moment = hdot + np.cross(com - anchor, force)
            assert _rel(moment[1:2], tau[2:3]) < 1e-8
            # COP: the resultant at (px, 0) gives the same moment about the anchor.
            fxv, fyv, pxv = np.array(cop(q, qd, qdd)).ravel()
            arm = np.array([pxv, 0.0, 0.0]) - anchor
            m_cop = np.cross(arm, np.array([fxv, 0.0, fyv]))[1]
            assert abs(m_cop - tau[2]) < 1e-8 * max(1.0, abs(tau[2]))


def test_unsupported_joint_refused() -> None:
    xml = '<mujoco><worldbody><body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>'
    with pytest.raises(ValueError):
        RigidBodyModel(mujoco.MjModel.from_xml_string(xml))


def test_site_and_limits() -> None:
    model = mujoco.MjModel.from_xml_string(CHAIN_XML)
    rb = RigidBodyModel(model)
    import casadi as ca

    fsite = ca.Function("s", [rb.q], [rb.site("tip")])
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    for _ in range(20):
        data.qpos[:] = rng.uniform(-1, 1, model.nq)
        mujoco.mj_kinematics(model, data)
        assert np.allclose(np.array(fsite(data.qpos)).ravel(), data.site_xpos[0], atol=1e-12)
    with pytest.raises(ValueError):
        rb.site("nope")
    lims = actuated_limits(model)
    assert lims == {3: (-100.0, 160.0)}
