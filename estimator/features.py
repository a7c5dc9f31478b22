"""The estimator's input features of a whole-body state: one function for the env, the
labeler's datasets and the command line.

A state is what every bobgym env holds: MuJoCo's ``qpos`` and ``qvel``, the whole-body COM
``(x, z)`` and its velocity (the root's subtree COM, the project's convention) and the contact
mode. The features are those, plus the two velocity margins of the XCoM rule (Hof 2005: the
extrapolated COM ``xi = x + v / omega``, ``omega = sqrt(g / z)``, must stay between the heel and
the toe tip): ``omega (toe - x) - v`` and ``v - omega (heel - x)`` in m/s, and the mode one-hot
over :data:`~bobgym.models.contact_modes.FEASIBLE_MODES`. Everything is vectorised over a batch
(leading axis) and plain numpy: no MuJoCo call once the layout is read from the model.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from bobgym.models.contact_modes import FEASIBLE_MODES
from bobgym.models.posture import stand


@dataclass(frozen=True)
class FeatureLayout:
    """What the features of one model need from it: sizes, gravity and the sole's ends."""

    nq: int
    nv: int
    gravity: float
    heel: float  # m: the heel and toe tip's x at home (World x = 0 under the ankle)
    toe: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> FeatureLayout:
        data = mujoco.MjData(model)
        stand(model, data)
        heel, toe = (float(data.site(name).xpos[0]) for name in ("heel", "toe_tip"))
        return cls(model.nq, model.nv, float(-model.opt.gravity[2]), heel, toe)

    @property
    def size(self) -> int:
        return self.nq + self.nv + 4 + 2 + len(FEASIBLE_MODES)

    def names(self) -> list[str]:
        return ([f"qpos{i}" for i in range(self.nq)] + [f"qvel{i}" for i in range(self.nv)]
                + ["com_x", "com_z", "com_vx", "com_vz", "xcom_front", "xcom_back"]
                + [f"mode{m}" for m in FEASIBLE_MODES])  # fmt: skip


def xcom_margins(layout: FeatureLayout, com: np.ndarray, com_vel: np.ndarray) -> np.ndarray:
    """The XCoM rule's velocity margins ``(front, back)`` (m/s, positive inside), ``(..., 2)``."""
    omega = np.sqrt(layout.gravity / np.maximum(com[..., 1], 1e-3))
    x, v = com[..., 0], com_vel[..., 0]
    return np.stack([omega * (layout.toe - x) - v, v - omega * (layout.heel - x)], axis=-1)


def xcom_ends(layout: FeatureLayout, x: np.ndarray) -> np.ndarray:
    """The XCoM rule's ray ends ``(d_lo, d_hi)`` (m/s) from feature rows ``(..., size)``: the
    margin to the edge the COM moves away from, then to the one it moves towards. The learned
    ends are this plus a correction (for the LIP the rule is exact)."""
    k = layout.nq + layout.nv
    front, back = x[..., k + 4], x[..., k + 5]
    forward = x[..., k + 2] >= 0
    return np.stack([np.where(forward, back, front), np.where(forward, front, back)], axis=-1)


def features(
    layout: FeatureLayout,
    qpos: np.ndarray,
    qvel: np.ndarray,
    com: np.ndarray,
    com_vel: np.ndarray,
    mode: np.ndarray | int,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """The feature rows ``(..., layout.size)`` of states (module docstring), written into
    ``out`` if given; a one-line ValueError for wrong sizes, non-finite values or a mode outside
    the feasible ones."""
    qpos, qvel = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
    com, com_vel = np.asarray(com, dtype=float), np.asarray(com_vel, dtype=float)
    if qpos.shape[-1:] != (layout.nq,) or qvel.shape[-1:] != (layout.nv,):
        raise ValueError(
            f"a state needs qpos of {layout.nq} and qvel of {layout.nv} values, got "
            f"{qpos.shape[-1:]} and {qvel.shape[-1:]}"
        )
    if com.shape[-1:] != (2,) or com_vel.shape[-1:] != (2,):
        raise ValueError("com and com_vel need 2 values each (x, z)")
    mode = np.broadcast_to(np.asarray(mode), qpos.shape[:-1])
    onehot = mode[..., None] == np.asarray(FEASIBLE_MODES)
    if not onehot.any(axis=-1).all():
        raise ValueError(f"contact mode must be one of {FEASIBLE_MODES}")
    out = np.concatenate(
        [qpos, qvel, com, com_vel, xcom_margins(layout, com, com_vel), onehot], axis=-1, out=out
    )
    if not np.isfinite(out).all():
        raise ValueError("the state has non-finite values")
    return out


def com_state(model: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """``(x, z, vx, vz)`` of the whole-body COM of states ``(..., nq)``, ``(..., nv)`` (one
    MuJoCo pass per state: for datasets and single states, not the env's loop)."""
    qpos, qvel = np.atleast_2d(qpos), np.atleast_2d(qvel)
    data, out = mujoco.MjData(model), np.empty((len(qpos), 4))
    for i, (q, v) in enumerate(zip(qpos, qvel)):
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        mujoco.mj_subtreeVel(model, data)
        out[i] = (*data.subtree_com[1, ::2], *data.subtree_linvel[1, ::2])
    return out
