"""Postures of the standing models: place the foot flat at home, read foot and toe angles."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

#: the bipeds' floating base, the foot at the ankle: slide x, slide z, hinge y
ROOT_JOINTS = ("footx", "footz", "footy")


def pitch(rot: Any) -> Any:
    """MuJoCo pitch (rotation about +y) of a body from its orientation matrix.

    A numeric 3x3 matrix (or MuJoCo's flat 9 ``xmat``) gives a float; a CasADi 3x3 matrix gives
    a CasADi expression (the labeler's symbolic kinematics).
    """
    if isinstance(rot, (np.ndarray, list, tuple)):
        m = np.asarray(rot).ravel()
        return math.atan2(m[2], m[0])
    import casadi as ca  # a symbolic matrix: CasADi is loaded already

    return ca.atan2(rot[0, 2], rot[0, 0])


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

    The bipeds' tree is rooted at the foot, so a zero root keeps the foot where it stands at home
    whatever the leg angles. Velocities are zeroed and kinematics recomputed.
    """
    joints = joints or {}
    unknown = set(joints) - {model.joint(i).name for i in range(model.njnt)}
    if unknown:
        raise ValueError(f"unknown joint(s) {sorted(unknown)}")
    if set(joints) & set(ROOT_JOINTS):
        raise ValueError("the floating base is the foot, flat at home; give only joint angles")
    data.qpos[:] = model.qpos0
    data.qvel[:] = 0.0
    for name, value in joints.items():
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_forward(model, data)


def home_com(model: mujoco.MjModel) -> np.ndarray:
    """COM (x, z) of the home posture (:func:`stand` with every joint at 0): the subtree COM of
    the root body, the project's COM convention."""
    data = mujoco.MjData(model)
    stand(model, data)
    return data.subtree_com[1][[0, 2]].copy()


def pitch_coefficients(model: mujoco.MjModel, body: int | str) -> np.ndarray:
    """``c`` with ``pitch(body) = c @ qpos`` (rotation about +y), exact for a chain of hinges
    about +-y (the body's id or name)."""
    c = np.zeros(model.nq)
    b = model.body(body).id
    while b > 0:
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE):
                c[model.jnt_qposadr[j]] = model.jnt_axis[j][1]
        b = int(model.body_parentid[b])
    return c


def lean_com_x(model: mujoco.MjModel, joint: str, value: float) -> float:
    """COM x of the canonical lean: ``joint`` at ``value``, every other joint 0, the foot flat
    at home (:func:`stand`), the state ``bobgym evaluate`` starts its trials from."""
    data = mujoco.MjData(model)
    stand(model, data, {joint: value})
    return float(data.subtree_com[1][0])


def lean_for_com(
    model: mujoco.MjModel, joint: str, x: float, bracket: tuple[float, float], tol: float = 1e-5
) -> float | None:
    """The ``joint`` angle whose canonical lean puts the COM at ``x``, by bisection in
    ``bracket`` (None: the lean does not reach ``x`` there)."""
    lo, hi = bracket
    f_lo = lean_com_x(model, joint, lo) - x
    if f_lo * (lean_com_x(model, joint, hi) - x) > 0:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = lean_com_x(model, joint, mid) - x
        if abs(f_mid) < tol:
            return mid
        lo, hi, f_lo = (mid, hi, f_mid) if f_mid * f_lo > 0 else (lo, mid, f_lo)
    return 0.5 * (lo + hi)
