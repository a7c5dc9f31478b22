"""Planar two-legged biped, its stance foot held flat: coordinates and per-foot Newton-Euler forces.

The stepping models (``human_step``, ``darwin``) are pelvis-rooted trees with two flat feet. The
stance foot ``foot_<s>`` stays flat at its home pose in every stepping problem (single or double
support), so the floating base follows from the joint angles: its pitch from the pitch chain of
the stance foot, its position from the stance ankle's home position. The coordinates ``r`` are the
hinge angles in MuJoCo's dof order.

Forces, from the planar Newton-Euler equations of the MjModel's bodies (as
:mod:`bobgym.labelers.model.stance`, whose helpers this reuses):

* the ground reaction ``F = sum_i m_i (a_i - g) - push`` and its moment about the origin; the
  resultant's COP ``px = -M / F_z``;
* its split over the two feet (Peng, Mummolo & Kim 2020, Eq. 16-18, with the *other* foot's
  wrench parametrised linearly, so that single support is ``split = 0``): for
  ``split = (load, friction, cop)`` the other foot carries the normal force ``load F_z``, the
  friction force ``friction mu F_z`` and the moment ``(lo load + cop (hi - lo)) F_z`` about the
  origin (its sole from ``lo`` to ``hi``), so its friction cone and COP limits are the linear
  rows ``|friction| <= load`` and ``0 <= cop <= load`` (the paper's ``beta``, ``gamma`` shares
  times ``load``: no direction of the split loses its effect as the load goes to 0); the stance
  foot carries the rest. Its moment is carried as ``M_s = p_s F_z,s`` (no division: in single
  support the other foot's share vanishes);
* joint torque: Euler's equation of the joint's subtree about its anchor minus the moment of each
  foot's reaction that acts on that subtree (and of the push, where its body is in it), plus the
  armature and damping terms.

``tests/labelers/test_two_feet.py`` holds these equal to MuJoCo's ``mj_inverse``.
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.model.dynamics import RigidBodyModel, _quat_to_mat
from bobgym.labelers.model.stance import BodyTerms
from bobgym.models import custom_numeric
from bobgym.models.posture import pitch, pitch_coefficients

ROOT = ("rootx", "rootz", "rooty")  # the stepping models' floating base (the pelvis)
SIDES = ("r", "l")


def other(side: str) -> str:
    """The other leg's suffix."""
    if side not in SIDES:
        raise ValueError(f"unknown side {side!r}; choose r or l")
    return "l" if side == "r" else "r"


class TwoFootModel:
    """Coordinates, kinematics and per-foot forces of a pelvis-rooted planar biped whose
    ``stance`` foot (``r`` or ``l``) is flat at its home pose.

    Symbols: ``r``, ``rd``, ``rdd`` (hinge angles, rates, accelerations), ``split``
    (``load, friction, cop`` of the other foot's reaction) and ``push`` (N on ``push_body``).
    Outputs (CasADi expressions of those symbols): ``fx, fz, px`` (resultant), ``stance_force``
    ``(fx, fz, M)`` and ``other_force`` ``(fx, fz, M)`` with ``M`` = COP x times normal force,
    ``tau`` (hinge torques), ``com``, ``com_vel``, ``h_z`` and the other foot's ``swing`` sites.
    """

    def __init__(self, model: mujoco.MjModel, stance: str = "r", push_body: str = "trunk") -> None:
        m = model
        self.model, self.stance, self.swing = m, stance, other(stance)
        for name in (push_body, f"foot_{stance}", f"foot_{self.swing}"):
            if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) < 0:
                raise ValueError(f"body {name!r} is not in the model")
        if [m.joint(n).axis.tolist() for n in ROOT] != [[1, 0, 0], [0, 0, 1], [0, 1, 0]]:
            raise ValueError("a two-foot model needs a planar root: rootx, rootz, rooty")
        self.push_body = push_body
        self.rb = RigidBodyModel(m)
        self.root_dofs = [int(m.joint(n).dofadr[0]) for n in ROOT]
        self.joint_dofs = [d for d in range(m.nv) if d not in self.root_dofs]
        for d in self.joint_dofs:
            j = int(m.dof_jntid[d])
            if int(m.jnt_type[j]) != int(mujoco.mjtJoint.mjJNT_HINGE) or abs(m.jnt_axis[j][1]) != 1:
                raise ValueError(f"joint {m.joint(j).name!r} is not a hinge about y")
        self.names = [m.joint(int(m.dof_jntid[d])).name for d in self.joint_dofs]
        self.nr = len(self.names)
        self.r = ca.SX.sym("r", self.nr)
        self.rd = ca.SX.sym("rd", self.nr)
        self.rdd = ca.SX.sym("rdd", self.nr)
        self.split = ca.SX.sym("split", 3)
        self.push = ca.SX.sym("push")
        self.mu = custom_numeric(m, "friction_mu")
        data = mujoco.MjData(m)
        mujoco.mj_kinematics(m, data)
        #: the stance sole's COP range (world x, heel to toe tip), the foot flat at home
        self.stance_sole = (
            float(data.site(f"heel_{stance}").xpos[0]),
            float(data.site(f"toe_tip_{stance}").xpos[0]),
        )
        self._map(data)
        self._newton_euler()

    def _map(self, data: mujoco.MjData) -> None:
        m, rb, r = self.model, self.rb, self.r
        foot = m.body(f"foot_{self.stance}").id
        coeff = pitch_coefficients(m, foot)
        q = ca.SX.zeros(m.nv)
        for k, d in enumerate(self.joint_dofs):
            q[d] = r[k]
        rooty = self.root_dofs[2]
        q[rooty] = -sum(coeff[d] * q[d] for d in self.joint_dofs) / coeff[rooty]
        home = data.site(f"ankle_{self.stance}").xpos.copy()
        ankle = ca.substitute(rb.site(f"ankle_{self.stance}"), rb.q, q)
        q[self.root_dofs[0]] = home[0] - ankle[0]
        q[self.root_dofs[1]] = home[2] - ankle[2]
        jac = ca.jacobian(q, r)
        self.q = q
        self.qd = jac @ self.rd
        self.qdd = jac @ self.rdd + ca.jacobian(self.qd, r) @ self.rd
        #: (r, rd, rdd) -> MuJoCo (qpos, qvel, qacc)
        self.to_mujoco = ca.Function("two_feet", [r, self.rd, self.rdd], [q, self.qd, self.qdd])

    def of_q(self, expr: ca.SX) -> ca.SX:
        """A kinematic expression of the full ``q`` rewritten in the coordinates ``r``."""
        return ca.substitute(expr, self.rb.q, self.q)

    def rates(self, expr: ca.SX) -> tuple[ca.SX, ca.SX]:
        """First and second time derivatives of an expression of ``r``."""
        d1 = ca.jacobian(expr, self.r) @ self.rd
        d2 = ca.jacobian(expr, self.r) @ self.rdd + ca.jacobian(d1, self.r) @ self.rd
        return d1, d2

    def _newton_euler(self) -> None:
        m, rb = self.model, self.rb
        terms = BodyTerms(rb, self.of_q, self.r, self.rd, self.rdd, self.qd, self.qdd)
        com, moment = terms.com, terms.moment
        self.com = terms.total
        self.com_vel = ca.jacobian(self.com, self.r) @ self.rd
        self.h_z = terms.h_z()
        pushed = m.body(self.push_body).id
        fx, fz = terms.force(self.push)

        def push_moment(point: ca.SX) -> ca.SX:
            return terms.push_moment(pushed, self.push, point)

        origin = ca.SX.zeros(3)
        total = moment(list(com), origin) - push_moment(origin)  # = -px fz
        self.fx, self.fz, self.px = fx, fz, -total / fz
        load, friction, cop = ca.vertsplit(self.split)
        # the other sole's COP range where that foot is (flat on the ground when it bears load)
        lo, hi = self.site(f"heel_{self.swing}")[0], self.site(f"toe_tip_{self.swing}")[0]
        fz_w = load * fz
        fx_w = friction * self.mu * fz
        m_w = (lo * load + cop * (hi - lo)) * fz
        self.other_force = ca.vertcat(fx_w, fz_w, m_w)
        self.stance_force = ca.vertcat(fx - fx_w, fz - fz_w, -total - m_w)
        feet = {
            m.body(f"foot_{self.stance}").id: self.stance_force,
            m.body(f"foot_{self.swing}").id: self.other_force,
        }
        tau = []
        for d in self.joint_dofs:
            j = int(m.dof_jntid[d])
            body = int(m.jnt_bodyid[j])
            subtree = [b for b in com if self._descends(b, body)]
            anchor = self.of_q(rb.bodies[body].pos + rb.bodies[body].rot @ ca.DM(m.jnt_pos[j]))
            t = moment(subtree, anchor)
            for foot, (f_x, f_z, m_z) in ((k, ca.vertsplit(v)) for k, v in feet.items()):
                if foot in subtree:  # the reaction (f_x, f_z) at (m_z / f_z, 0) about the anchor
                    t -= -anchor[2] * f_x - m_z + anchor[0] * f_z
            if pushed in subtree:
                t -= push_moment(anchor)
            t = float(np.sign(m.jnt_axis[j][1])) * t
            t += m.dof_armature[d] * self.qdd[d] + m.dof_damping[d] * self.qd[d]
            tau.append(t)
        self.tau = ca.vertcat(*tau)

    def site(self, name: str) -> ca.SX:
        """World position of a site, in the coordinates ``r``."""
        return self.of_q(self.rb.site(name))

    def foot_pitch(self, side: str) -> ca.SX:
        """MuJoCo pitch of ``foot_<side>`` (0: flat)."""
        return pitch(self.of_q(self.rb.bodies[self.model.body(f"foot_{side}").id].rot))

    def floor_clearance(self) -> dict[str, ca.SX]:
        """Per geom but the feet's that can touch the floor (the stepping envs' other fall), the
        heights above it of its lowest candidate points: a sphere's bottom, a capsule's two end
        caps' bottoms, a box's four corners in the sagittal plane (its y axis the world's)."""
        m = self.model
        floor = m.geom("floor").id
        feet = {m.body(f"foot_{s}").id for s in SIDES}
        heights = {}
        for g in range(m.ngeom):
            touches = (m.geom_contype[g] & m.geom_conaffinity[floor]) or (
                m.geom_contype[floor] & m.geom_conaffinity[g]
            )
            body = int(m.geom_bodyid[g])
            if g == floor or body in feet or not touches:
                continue
            rot, centre, size = _quat_to_mat(m.geom_quat[g]), m.geom_pos[g], m.geom_size[g]
            kind = int(m.geom_type[g])
            if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
                points, radius = [centre], size[0]
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                ends = rot[:, 2] * size[1]
                points, radius = [centre + ends, centre - ends], size[0]
            elif kind == mujoco.mjtGeom.mjGEOM_BOX and abs(abs(rot[1, 1]) - 1) < 1e-9:
                points = [centre + rot @ np.array([a * size[0], 0, c * size[2]])
                          for a in (-1, 1) for c in (-1, 1)]  # fmt: skip
                radius = 0.0
            else:
                raise ValueError(f"geom {m.geom(g).name!r}: only spheres, capsules and boxes "
                                 "turned in the sagittal plane")  # fmt: skip
            low = [self.of_q(self.rb.point(body, p))[2] - radius for p in points]
            heights[m.geom(g).name or f"geom {g}"] = ca.vertcat(*low)
        return heights

    def _descends(self, b: int, ancestor: int) -> bool:
        while b > 0:
            if b == ancestor:
                return True
            b = int(self.model.body_parentid[b])
        return False

    def index(self, name: str) -> int:
        """Position of a hinge in ``r``."""
        return self.names.index(name)

    def full(self, r: np.ndarray, rd: np.ndarray, rdd: np.ndarray | None = None) -> tuple:
        """Numeric MuJoCo ``(qpos, qvel, qacc)`` of one state."""
        rdd = np.zeros(self.nr) if rdd is None else rdd
        return tuple(np.array(v).ravel() for v in self.to_mujoco(r, rd, rdd))

    def reduce(self, qpos: np.ndarray) -> np.ndarray:
        """The hinge angles of a MuJoCo ``qpos``."""
        m = self.model
        return np.array([float(qpos[m.jnt_qposadr[m.dof_jntid[d]]]) for d in self.joint_dofs])
