"""CasADi rigid-body dynamics built from a loaded ``mujoco.MjModel``.

One source of truth: every mass, inertia, frame, joint axis and armature is read from the MjModel;
nothing is copied into a second table. The kinematic tree may contain ``slide`` and ``hinge``
joints (any number per body, any axes); ``free`` and ``ball`` joints are refused.

The equations of motion come from the Lagrangian ``L = T - V`` evaluated symbolically:

    tau = M(q) qdd + d(M qd)/dq qd - dT/dq + dV/dq,

with ``M = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i + diag(armature)``. This equals MuJoCo's
``mj_rne`` (bias + ``M qacc``) for models without springs, damping or contact.

Centroidal quantities (paper Eq. 1-4): whole-body COM ``c``, its velocity and acceleration, the
angular momentum about the COM ``H`` and its rate ``Hdot``; for a planar model in MuJoCo's x-z
plane the paper's ``H_z`` (X forward, Y up, Z out of the plane) is ``-H_y`` of MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def _axis_angle_mat(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rotation matrix about a unit ``axis`` (numeric) by a symbolic ``angle`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    k = ca.SX(np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]))
    return ca.SX.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


@dataclass
class BodyKinematics:
    """Symbolic world pose of one body: origin ``pos``, rotation ``rot``, COM ``com``."""

    pos: ca.SX
    rot: ca.SX
    com: ca.SX
    omega_jac: ca.SX  # 3 x nv: world angular velocity = omega_jac @ qd


class RigidBodyModel:
    """Symbolic kinematics and dynamics of a MuJoCo model with hinge/slide joints.

    Attributes ``q``, ``qd``, ``qdd`` are CasADi SX symbols (size ``nv``; ``nq == nv``).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        for j in range(model.njnt):
            if int(model.jnt_type[j]) not in (_HINGE, _SLIDE):
                raise ValueError(f"joint {j} is not a hinge or slide joint; unsupported")
        if model.nq != model.nv:
            raise ValueError("nq != nv: unsupported model")
        self.model = model
        self.nv = model.nv
        self.q = ca.SX.sym("q", self.nv)
        self.qd = ca.SX.sym("qd", self.nv)
        self.qdd = ca.SX.sym("qdd", self.nv)
        self.gravity = np.array(model.opt.gravity, dtype=float)
        self.total_mass = float(np.sum(model.body_mass[1:]))
        self.bodies = self._forward_kinematics()
        self._build_dynamics()

    # ------------------------------------------------------------------ kinematics
    def _forward_kinematics(self) -> list[BodyKinematics]:
        m = self.model
        q0 = m.qpos0
        bodies: list[BodyKinematics] = [
            BodyKinematics(ca.SX.zeros(3), ca.SX.eye(3), ca.SX.zeros(3), ca.SX.zeros(3, self.nv))
        ]
        for b in range(1, m.nbody):
            parent = bodies[m.body_parentid[b]]
            pos = parent.pos + parent.rot @ ca.SX(m.body_pos[b])
            rot = parent.rot @ ca.SX(_quat_to_mat(m.body_quat[b]))
            wjac = ca.SX(parent.omega_jac)
            for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
                dof = m.jnt_dofadr[j]
                qa = m.jnt_qposadr[j]
                axis = np.asarray(m.jnt_axis[j], dtype=float)
                if int(m.jnt_type[j]) == _SLIDE:
                    pos = pos + (rot @ ca.SX(axis)) * (self.q[qa] - q0[qa])
                else:
                    anchor = pos + rot @ ca.SX(m.jnt_pos[j])
                    wjac[:, dof] = rot @ ca.SX(axis / np.linalg.norm(axis))
                    rot = rot @ _axis_angle_mat(axis, self.q[qa] - q0[qa])
                    pos = anchor - rot @ ca.SX(m.jnt_pos[j])
            com = pos + rot @ ca.SX(m.body_ipos[b])
            bodies.append(BodyKinematics(pos, rot, com, wjac))
        return bodies

    def point(self, body: int, local: np.ndarray) -> ca.SX:
        """World position of a point fixed in ``body`` at body-frame coordinates ``local``."""
        bk = self.bodies[body]
        return bk.pos + bk.rot @ ca.SX(np.asarray(local, dtype=float))

    def site(self, name: str) -> ca.SX:
        """World position of a named site."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid < 0:
            raise ValueError(f"no site named {name!r} in the model")
        return self.point(int(self.model.site_bodyid[sid]), self.model.site_pos[sid])

    # ------------------------------------------------------------------ dynamics
    def _build_dynamics(self) -> None:
        m = self.model
        q, qd, qdd = self.q, self.qd, self.qdd
        mass_matrix = ca.SX(np.diag(m.dof_armature))
        potential = ca.SX(0)
        lin_mom = ca.SX.zeros(3)
        mc = ca.SX.zeros(3)
        for b in range(1, m.nbody):
            bk = self.bodies[b]
            mb = float(m.body_mass[b])
            jv = ca.jacobian(bk.com, q)
            rot_i = bk.rot @ ca.SX(_quat_to_mat(m.body_iquat[b]))
            inertia = rot_i @ ca.SX(np.diag(m.body_inertia[b])) @ rot_i.T
            mass_matrix += mb * (jv.T @ jv) + bk.omega_jac.T @ inertia @ bk.omega_jac
            potential -= mb * ca.dot(ca.SX(self.gravity), bk.com)
            mc += mb * bk.com
            lin_mom += mb * (jv @ qd)
        self.mass_matrix = mass_matrix
        kinetic = 0.5 * ca.dot(qd, mass_matrix @ qd)
        mqd = mass_matrix @ qd
        self.bias = ca.jacobian(mqd, q) @ qd - ca.gradient(kinetic, q) + ca.gradient(potential, q)
        self.inverse_dynamics = mass_matrix @ qdd + self.bias
        # joint springs and dampers (MuJoCo's qfrc_passive without contact or fluid terms)
        stiff = np.zeros(self.nv)
        ref = np.zeros(self.nv)
        for j in range(m.njnt):
            dof, qa = m.jnt_dofadr[j], m.jnt_qposadr[j]
            stiff[dof] = m.jnt_stiffness[j]
            ref[dof] = m.qpos_spring[qa]
        self.passive = -ca.SX(np.diag(m.dof_damping)) @ qd - ca.SX(np.diag(stiff)) @ (q - ref)
        # generalized force the actuators and external forces must supply
        self.required_force = self.inverse_dynamics - self.passive
        # centroidal quantities
        self.com = mc / self.total_mass
        self.com_vel = ca.jacobian(self.com, q) @ qd
        self.com_acc = ca.jacobian(self.com_vel, q) @ qd + ca.jacobian(self.com_vel, qd) @ qdd
        ang = ca.SX.zeros(3)
        for b in range(1, m.nbody):
            bk = self.bodies[b]
            mb = float(m.body_mass[b])
            rot_i = bk.rot @ ca.SX(_quat_to_mat(m.body_iquat[b]))
            inertia = rot_i @ ca.SX(np.diag(m.body_inertia[b])) @ rot_i.T
            vb = ca.jacobian(bk.com, q) @ qd
            ang += inertia @ (bk.omega_jac @ qd) + mb * ca.cross(bk.com - self.com, vb)
        self.ang_mom = ang
        self.ang_mom_rate = ca.jacobian(ang, q) @ qd + ca.jacobian(ang, qd) @ qdd

    def functions(self) -> dict[str, ca.Function]:
        """Numeric CasADi functions of ``(q, qd, qdd)`` for the main quantities."""
        args = [self.q, self.qd, self.qdd]
        names = ["q", "qd", "qdd"]
        out = {
            "inverse_dynamics": self.inverse_dynamics,
            "passive": self.passive,
            "mass_matrix": self.mass_matrix,
            "bias": self.bias,
            "com": self.com,
            "com_vel": self.com_vel,
            "com_acc": self.com_acc,
            "ang_mom": self.ang_mom,
            "ang_mom_rate": self.ang_mom_rate,
        }
        return {k: ca.Function(k, args, [v], names, [k]) for k, v in out.items()}

    def planar_cop(self) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Resultant ground reaction ``(Fx, Fy)`` and COP ``px`` on the ground (paper Eq. 1-4).

        Paper axes: X = MuJoCo x, Y = MuJoCo z; ``H_z`` (paper) = ``-H_y`` (MuJoCo).
        """
        g = -float(self.gravity[2])
        m = self.total_mass
        acc = self.com_acc
        fx = m * acc[0]
        fy = m * (acc[2] + g)
        hz = -self.ang_mom_rate[1]
        px = (hz - self.com[2] * fx) / fy + self.com[0]
        return fx, fy, px


def actuated_limits(model: mujoco.MjModel) -> dict[int, tuple[float, float]]:
    """Map dof index -> (lo, hi) generalized-force limits from joint actuators (gear applied)."""
    out: dict[int, tuple[float, float]] = {}
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            raise ValueError(f"actuator {a} does not drive a joint; unsupported")
        j = int(model.actuator_trnid[a, 0])
        gear = float(model.actuator_gear[a, 0])
        lo, hi = (float(v) for v in model.actuator_ctrlrange[a])
        if not model.actuator_ctrllimited[a]:
            lo, hi = -np.inf, np.inf
        lims = sorted((lo * gear, hi * gear))
        out[int(model.jnt_dofadr[j])] = (lims[0], lims[1])
    return out
