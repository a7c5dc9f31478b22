"""Planar biped standing on one foot: stance coordinates and Newton-Euler forces from the MJCF.

The stance is never changed in a BoB problem, so the foot's pose on the ground is a known
function of at most one angle and the floating base follows from the leg chain. The stance
coordinates ``r`` are the joint angles in MuJoCo's dof order, preceded, for a rocking foot, by the
paper's global foot angle theta1 (nose up positive):

* fixed foot (the flat foot, mode 1): the foot stays at its home pose;
* rocking foot (the segmented foot): the foot rolls without slipping on the heel (theta1 > 0) or
  on the ball (theta1 < 0): the paper's arc constraints as one smooth pose law of theta1, heel at
  ``(-hl + b L (1 - cos theta1), -b L sin theta1)`` with ``b = (1 - tanh(theta1 / ROCK_DELTA)) / 2``
  and ``L`` the heel-ball distance (at most 0.14 ROCK_DELTA L = 0.44 mm of heel or ball
  penetration, next to theta1 = 0; the paper's flat band, -0.012..0.0628 rad, allows for the heel
  pad's deformation).

Forces come from the planar Newton-Euler equations of the MjModel's bodies (masses, COMs,
inertias, joint anchors and axes, armature, damping), which are much smaller expressions than the
floating-base Lagrangian of :mod:`bobgym.labelers.model.dynamics`, whose kinematics they reuse:

* ground reaction ``F = sum_i m_i (a_i - g)``; its moment about the origin
  ``M = sum_i [c_i x m_i (a_i - g)]_y + I_i alpha_i`` puts the COP at ``px = -M / F_z`` (Eq. 1-4);
* joint torque: Euler's equation of the joint's MuJoCo subtree about the joint anchor, minus the
  moment of the ground reaction where it acts on that subtree, plus armature and damping terms.
  The reaction acts on the toe instead of the foot by the ``toe_share`` fraction;
* an external push: a horizontal force ``push`` (N, +x forward) on the COM of the body
  ``push_body`` (MuJoCo's ``xfrc_applied``) enters the ground reaction, its moment and the torque
  of every joint whose subtree holds that body.

``tests/labelers/test_stance.py`` holds these equal to MuJoCo's ``mj_inverse`` and ``mj_jac``.
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.model.contact import smooth_step
from bobgym.labelers.model.dynamics import RigidBodyModel
from bobgym.models.posture import ROOT_JOINTS as ROOT
from bobgym.models.posture import pitch, pitch_coefficients

ROCK_DELTA = 0.02  # rad, smoothness of the heel/ball pivot switch (within the flat band)


def _cross_y(a: ca.SX, bx: ca.SX, bz: ca.SX) -> ca.SX:
    """y component of ``a x b`` for ``a = (ax, ., az)``, ``b = (bx, 0, bz)``."""
    return a[2] * bx - a[0] * bz


class BodyTerms:
    """The planar Newton-Euler terms of every body of a model whose ``q`` is written in some
    coordinates ``r`` (``of_q`` rewrites a kinematic expression; ``qd``, ``qdd`` are ``q``'s
    rates in them): per body its COM, COM velocity, ``a - g`` (x, z), pitch rate and
    acceleration and pitch inertia; shared by the stance and the two-foot models."""

    def __init__(self, rb: RigidBodyModel, of_q, r, rd, rdd, qd, qdd) -> None:
        m = rb.model
        g = -float(m.opt.gravity[2])
        self.mass = m.body_mass
        self.com, self.vel, self.acc_g, self.alpha, self.omega, self.iyy = {}, {}, {}, {}, {}, {}
        for b in range(1, m.nbody):
            c = of_q(rb.bodies[b].com)
            v = ca.jacobian(c, r) @ rd
            a = ca.jacobian(c, r) @ rdd + ca.jacobian(v, r) @ rd
            self.com[b], self.vel[b], self.acc_g[b] = c, v, (a[0], a[2] + g)
            coeff = ca.DM(pitch_coefficients(m, b))
            self.alpha[b], self.omega[b] = ca.dot(coeff, qdd), ca.dot(coeff, qd)
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, m.body_iquat[b])
            rot = rot.reshape(3, 3)
            self.iyy[b] = float((rot @ np.diag(m.body_inertia[b]) @ rot.T)[1, 1])
        self.total = sum(self.mass[b] * self.com[b] for b in self.com) / rb.total_mass

    def h_z(self) -> ca.SX:
        """Centroidal angular momentum, the paper's H_z (Z out of its X-Y plane) = -H_y."""
        mass, com, vel = self.mass, self.com, self.vel
        return -sum(
            mass[b] * _cross_y(com[b] - self.total, vel[b][0], vel[b][2])
            + self.iyy[b] * self.omega[b]
            for b in com
        )

    def force(self, push: ca.SX) -> tuple[ca.SX, ca.SX]:
        """Ground reaction ``(fx, fz)`` with a horizontal ``push`` on some body."""
        fx = sum(self.mass[b] * self.acc_g[b][0] for b in self.com) - push
        return fx, sum(self.mass[b] * self.acc_g[b][1] for b in self.com)

    def moment(self, bodies, point: ca.SX) -> ca.SX:
        """Rate of angular momentum minus gravity moment of ``bodies`` about ``point``."""
        return sum(
            self.mass[b] * _cross_y(self.com[b] - point, *self.acc_g[b])
            + self.iyy[b] * self.alpha[b]
            for b in bodies
        )

    def push_moment(self, body: int, push: ca.SX, point: ca.SX) -> ca.SX:
        """Moment about ``point`` of a horizontal ``push`` on ``body``'s COM."""
        return _cross_y(self.com[body] - point, push, 0)


class StanceModel:
    """Stance coordinates, kinematics and Newton-Euler forces of a planar biped on its foot.

    The root must be MuJoCo's planar triple (slide x, slide z, hinge y) and every other joint a
    hinge about the body's +-y axis; the foot is the body ``foot`` with ``heel`` and ``ball``
    sites on its sole. Symbols: ``r``, ``rd``, ``rdd``, ``toe_share`` and ``push`` (the force on
    ``push_body``).
    """

    def __init__(self, model: mujoco.MjModel, rocking: bool, push_body: str = "trunk") -> None:
        m = model
        if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, push_body) < 0:
            raise ValueError(f"push body {push_body!r} is not a body of the model")
        self.model, self.rocking, self.push_body = m, rocking, push_body
        root_axes = [m.joint(n).axis.tolist() for n in ROOT]
        if root_axes != [[1, 0, 0], [0, 0, 1], [0, 1, 0]]:
            raise ValueError("stance model needs a planar root: slide x, slide z, hinge y")
        self.rb = RigidBodyModel(m)
        self.root_dofs = [int(m.joint(n).dofadr[0]) for n in ROOT]
        self.joint_dofs = [d for d in range(m.nv) if d not in self.root_dofs]
        for d in self.joint_dofs:
            j = int(m.dof_jntid[d])
            if int(m.jnt_type[j]) != int(mujoco.mjtJoint.mjJNT_HINGE) or abs(m.jnt_axis[j][1]) != 1:
                raise ValueError(f"joint {m.joint(j).name!r} is not a hinge about y")
        if np.any(m.jnt_stiffness):
            raise ValueError("joint springs are not supported by the stance model")
        self.names = (["theta1"] if rocking else []) + [
            m.joint(int(m.dof_jntid[d])).name for d in self.joint_dofs
        ]
        self.nr = len(self.names)
        self.r = ca.SX.sym("r", self.nr)
        self.rd = ca.SX.sym("rd", self.nr)
        self.rdd = ca.SX.sym("rdd", self.nr)
        self.toe_share = ca.SX.sym("toe_share")
        self.push = ca.SX.sym("push")
        self._stance_map()
        self._newton_euler()

    def _stance_map(self) -> None:
        m, rb, r = self.model, self.rb, self.r
        joints = r[1:] if self.rocking else r
        theta1 = r[0] if self.rocking else ca.SX(0)
        coeff = pitch_coefficients(m, "foot")
        q = ca.SX.zeros(m.nv)
        for k, d in enumerate(self.joint_dofs):
            q[d] = joints[k]
        rooty = self.root_dofs[2]
        others = sum(coeff[d] * q[d] for d in self.joint_dofs)
        q[rooty] = (-theta1 - others) / coeff[rooty]  # foot pitch (MuJoCo) = -theta1
        # the heel goes where the rocking law puts it; the root slides carry the foot
        data = mujoco.MjData(m)
        mujoco.mj_kinematics(m, data)
        heel0 = data.site("heel").xpos.copy()
        self.rock_length = float(data.site("ball").xpos[0] - heel0[0])
        b = smooth_step(-theta1 / ROCK_DELTA) if self.rocking else 0
        heel = ca.substitute(rb.site("heel"), rb.q, q)
        q[self.root_dofs[0]] = heel0[0] + b * self.rock_length * (1 - ca.cos(theta1)) - heel[0]
        q[self.root_dofs[1]] = heel0[2] - b * self.rock_length * ca.sin(theta1) - heel[2]
        jac = ca.jacobian(q, r)
        self.q = q
        self.qd = jac @ self.rd
        self.qdd = jac @ self.rdd + ca.jacobian(self.qd, r) @ self.rd
        #: (r, rd, rdd) -> MuJoCo (qpos, qvel, qacc)
        self.to_mujoco = ca.Function("stance", [r, self.rd, self.rdd], [q, self.qd, self.qdd])

    def of_q(self, expr: ca.SX) -> ca.SX:
        """A kinematic expression of the full ``q`` rewritten in stance coordinates."""
        return ca.substitute(expr, self.rb.q, self.q)

    def _newton_euler(self) -> None:
        m, rb, rd = self.model, self.rb, self.rd
        terms = BodyTerms(rb, self.of_q, self.r, rd, self.rdd, self.qd, self.qdd)
        mass, com, vel, iyy, omega = terms.mass, terms.com, terms.vel, terms.iyy, terms.omega
        self.com = terms.total
        self.com_vel = ca.jacobian(self.com, self.r) @ rd
        self.h_z = terms.h_z()
        kinetic = 0.5 * sum(mass[b] * ca.sumsqr(vel[b]) + iyy[b] * omega[b] ** 2 for b in com)
        kinetic += 0.5 * sum(m.dof_armature[d] * self.qd[d] ** 2 for d in range(m.nv))
        #: generalised momentum M(r) rd of the stance coordinates
        self.momentum = ca.gradient(kinetic, rd)
        #: COM of every body (world x, y, z) in stance coordinates
        self.body_com = com
        pushed = m.body(self.push_body).id
        fx, fz = terms.force(self.push)
        moment = terms.moment

        def push_moment(point: ca.SX) -> ca.SX:
            return terms.push_moment(pushed, self.push, point)

        origin = ca.SX.zeros(3)
        self.fx, self.fz = fx, fz
        self.px = -(moment(list(com), origin) - push_moment(origin)) / fz
        cop = ca.vertcat(self.px, 0, 0)
        foot, toe = m.body("foot").id, m.body("toe").id if self._has("toe") else -1
        tau = []
        for d in self.joint_dofs:
            j = int(m.dof_jntid[d])
            body = int(m.jnt_bodyid[j])
            subtree = [b for b in com if self._descends(b, body)]
            anchor = self.of_q(rb.bodies[body].pos + rb.bodies[body].rot @ ca.DM(m.jnt_pos[j]))
            t = moment(subtree, anchor)
            share = 0
            if foot in subtree:
                share = 1 if toe < 0 or toe in subtree else 1 - self.toe_share
            elif toe in subtree:
                share = self.toe_share
            t -= share * _cross_y(cop - anchor, fx, fz)
            if pushed in subtree:
                t -= push_moment(anchor)
            t = float(np.sign(m.jnt_axis[j][1])) * t
            t += m.dof_armature[d] * self.qdd[d] + m.dof_damping[d] * self.qd[d]
            tau.append(t)
        self.tau = ca.vertcat(*tau)

    def _has(self, body: str) -> bool:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body) >= 0

    def _descends(self, b: int, ancestor: int) -> bool:
        while b > 0:
            if b == ancestor:
                return True
            b = int(self.model.body_parentid[b])
        return False

    def full(self, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray | None = None) -> tuple:
        """Numeric MuJoCo ``(qpos, qvel, qacc)`` of one stance state."""
        rdd = np.zeros(self.nr) if rdd is None else rdd
        return tuple(np.array(v).ravel() for v in self.to_mujoco(r, rd, rdd))

    def reduce(self, qpos: np.ndarray) -> np.ndarray:
        """Stance coordinates of a MuJoCo ``qpos`` (theta1 from the foot pitch)."""
        m = self.model
        r = [float(qpos[m.jnt_qposadr[m.dof_jntid[d]]]) for d in self.joint_dofs]
        if self.rocking:
            data = mujoco.MjData(m)
            data.qpos[:] = qpos
            mujoco.mj_kinematics(m, data)
            r.insert(0, -pitch(data.body("foot").xmat))
        return np.array(r)
