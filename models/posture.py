"""Postures of the standing models: place the foot flat at home, read foot and toe angles."""

from __future__ import annotations

import math

import mujoco
import numpy as np

ROOT_JOINTS = {"rootx", "rootz", "rooty", "footx", "footz", "footy"}


def pitch(xmat: np.ndarray) -> float:
    """MuJoCo pitch (rotation about +y) of a body from its 3x3 (or flat 9) orientation matrix."""
    m = np.asarray(xmat).ravel()
    return math.atan2(m[2], m[0])


def foot_bodies(model: mujoco.MjModel) -> tuple[int, int]:
    """Body ids of the foot and of the toe link (the foot again where there is none)."""
    foot = model.body("foot").id if _has_body(model, "foot") else model.body("lip_foot").id
    toe = model.body("toe").id if _has_body(model, "toe") else foot
    return foot, toe


def foot_angles(
    model: mujoco.MjModel, data: mujoco.MjData, bodies: tuple[int, int] | None = None
) -> tuple[float, float]:
    """The paper's global foot and toe angles (rad, positive = nose up), from ``data.xmat``.

    ``bodies`` (from :func:`foot_bodies`) saves the name look-ups on a hot path.
    """
    foot, toe = bodies or foot_bodies(model)
    return -pitch(data.xmat[foot]), -pitch(data.xmat[toe])


def _has_body(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def stand(
    model: mujoco.MjModel, data: mujoco.MjData, joints: dict[str, float] | None = None
) -> None:
    """Set ``data.qpos`` to the given joint angles (others 0) with the foot flat at its home pose.

    The floating base (the thigh) is solved from the leg chain, so any knee/ankle angles keep the
    foot where it stands at home. Velocities are zeroed and kinematics recomputed.
    """
    joints = joints or {}
    unknown = set(joints) - {model.joint(i).name for i in range(model.njnt)}
    if unknown:
        raise ValueError(f"unknown joint(s) {sorted(unknown)}")
    if set(joints) & ROOT_JOINTS:
        raise ValueError("the floating base is solved from the foot; give only joint angles")
    data.qpos[:] = model.qpos0
    data.qvel[:] = 0.0
    for name, value in joints.items():
        data.qpos[model.joint(name).qposadr[0]] = value
    if _has_body(model, "thigh"):
        # foot pitch = base pitch + knee + ankle (all about +y): keep it zero
        rooty = model.joint("rooty").qposadr[0]
        data.qpos[rooty] = -(joints.get("knee", 0.0) + joints.get("ankle", 0.0))
        mujoco.mj_kinematics(model, data)
        foot = model.body("foot").id
        home_ankle = np.array([0.0, model.body_pos[foot][2] + _chain_z(model)])
        ankle = data.xpos[foot][[0, 2]]
        data.qpos[model.joint("rootx").qposadr[0]] += home_ankle[0] - ankle[0]
        data.qpos[model.joint("rootz").qposadr[0]] += home_ankle[1] - ankle[1]
    mujoco.mj_forward(model, data)


def _chain_z(model: mujoco.MjModel) -> float:
    """Home height of the foot body's parent (the shank origin) above the world origin."""
    shank = model.body("shank").id
    thigh = model.body("thigh").id
    return float(model.body_pos[thigh][2] + model.body_pos[shank][2])
