"""Whole-body biped (flat or segmented foot) as a BoB problem (paper "Constraints for Dynamic
Balance").

All quantities come from :class:`~bobgym.labelers.dynamics.RigidBodyModel` of the MJCF:
resultant ground reaction and COP from the centroidal dynamics (Eq. 1-4), joint torques from the
floating-base inverse dynamics minus the generalized force of that resultant applied at the COP.

Contact (no stance change, no sliding):
* flat foot: the foot is fixed (heel and ball sites at home), COP in mode 1 [-hl, fl - hl];
* segmented foot: the foot rocks on the heel (paper theta1 > 0) or on the ball (theta1 < 0) without
  slipping -- the paper's arc constraints, written as one smooth pose law of theta1 (heel position
  ``(-hl + b L (1 - cos theta1), -b L sin theta1)``, ``b = (1 - tanh(theta1 / ROCK_DELTA)) / 2``,
  ``L = hl + al``), which leaves at most ~0.2 mm of heel or ball penetration next to theta1 = 0;
  toe tip not below the ground; COP between the smooth surfaces of
  :mod:`bobgym.labelers.contact` (Eq. 7-9); the toe joint torque includes the moment of the
  resultant when the COP lies ahead of the ball (on the toe), blended with the same tanh step.
Both: unilateral force and friction cone (Eq. 6), joint ranges, actuator torque ranges, and the
torso-hip coupling written so that forward trunk lean goes with hip flexion (see docs/labeler.md).
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.contact import FootParams, cop_limit_surfaces, flat_limits
from bobgym.labelers.dynamics import RigidBodyModel, actuated_limits
from bobgym.labelers.transcription import BobProblem, Constraints
from bobgym.models import custom_numeric

ROCK_DELTA = 0.003  # rad, smoothness of the heel/ball pivot switch
TOE_SHARE_DELTA = 0.002  # m, smoothness of the COP-on-toe switch


def _pitch(rot: ca.SX) -> ca.SX:
    return ca.atan2(rot[0, 2], rot[0, 0])


def _step(z: ca.SX) -> ca.SX:
    return 0.5 * (1 + ca.tanh(z))


class WholeBodyProblem(BobProblem):
    """BoB problem of the whole-body biped MJCF (``segmented`` selects the rocking foot)."""

    def __init__(self, model: mujoco.MjModel, segmented: bool) -> None:
        self.model = model
        self.segmented = segmented
        self.name = "segmented" if segmented else "flat"
        if segmented and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "toe") < 0:
            raise ValueError("segmented-foot problem needs a 'toe' joint in the model")
        self.rb = RigidBodyModel(model)
        self.nv = model.nv
        self.foot = FootParams.from_model(model)
        self.mg = self.rb.total_mass * float(-model.opt.gravity[2])
        self.y_home = custom_numeric(model, "lip_y0")  # paper: home COM height lowered to 1.12
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        self._home_x = float(data.subtree_com[model.body("thigh").id][0])
        self.limits = actuated_limits(model)
        self._build()

    def _dof(self, name: str) -> int:
        return int(self.model.joint(name).dofadr[0])

    def _build(self) -> None:
        rb, m = self.rb, self.model
        q, qd, qdd = rb.q, rb.qd, rb.qdd
        fx, fy, px = rb.planar_cop()
        foot_b = m.body("foot").id
        theta1 = -_pitch(rb.bodies[foot_b].rot)
        theta2 = -_pitch(rb.bodies[m.body("toe").id].rot) if self.segmented else theta1
        # generalized force of the resultant (fx, 0, fy) applied at (px, 0, 0) on a body
        force = ca.vertcat(fx, 0, fy)
        cop = ca.vertcat(px, 0, 0)

        def gen_force(body: int) -> ca.SX:
            r = ca.SX.sym("r", 3)
            bk = rb.bodies[body]
            jac = ca.jacobian(bk.pos + bk.rot @ r, q)
            local = bk.rot.T @ (cop - bk.pos)
            return ca.substitute(jac.T @ force, r, local)

        q_foot = gen_force(foot_b)
        tau = rb.required_force - q_foot
        ball = rb.site("ball")
        if self.segmented:
            toe_dof = self._dof("toe")
            q_toe = gen_force(m.body("toe").id)
            share = _step((px - ball[0]) / TOE_SHARE_DELTA)
            tau_toe = rb.required_force[toe_dof] - share * q_toe[toe_dof]
        sig = dict(q=q, qd=qd, qdd=qdd)
        self._f = ca.Function(
            "wb",
            [q, qd, qdd],
            [
                fx,
                fy,
                px,
                theta1,
                theta2,
                tau,
                rb.site("heel"),
                ball,
                rb.site("toe_tip"),
                tau_toe if self.segmented else ca.SX(0),
                rb.com,
                rb.com_vel,
                _pitch(rb.bodies[m.body("trunk").id].rot),
            ],
            list(sig),
            [
                "fx",
                "fy",
                "px",
                "t1",
                "t2",
                "tau",
                "heel",
                "ball",
                "tip",
                "tau_toe",
                "com",
                "comv",
                "trunk",
            ],
        )

    # ------------------------------------------------------------------ constraints
    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Constraints:
        o = self._f(q=q, qd=qd, qdd=qdd)
        c = Constraints()
        foot, mg = self.foot, self.mg
        fx, fy, px = o["fx"], o["fy"], o["px"]
        c.add("normal force", fy / mg, 0.0, np.inf, tol=5e-3)
        c.add("friction+", (fx - foot.mu * fy) / mg, -np.inf, 0.0, tol=5e-3)
        c.add("friction-", (fx + foot.mu * fy) / mg, 0.0, np.inf, tol=5e-3)
        if self.segmented:
            lo, hi = cop_limit_surfaces(o["t1"], o["t2"], foot)
            length = foot.hl + foot.al
            t1 = o["t1"]
            b = _step(-t1 / ROCK_DELTA)
            c.add("heel x", o["heel"][0] - (-foot.hl + b * length * (1 - ca.cos(t1))), 0, 0, 5e-4)
            c.add("heel z", o["heel"][2] - (-b * length * ca.sin(t1)), 0.0, 0.0, tol=5e-4)
            c.add("toe tip z", o["tip"][2], 0.0, np.inf, tol=5e-4)
            c.add("ball z", o["ball"][2], -3e-4, np.inf, tol=5e-4)
            c.add("heel z >= 0", o["heel"][2], -3e-4, np.inf, tol=5e-4)
        else:
            lo, hi = flat_limits(foot)
            c.add("heel x", o["heel"][0] + foot.hl, 0.0, 0.0, tol=5e-4)
            c.add("heel z", o["heel"][2], 0.0, 0.0, tol=5e-4)
            c.add("ball z", o["ball"][2], 0.0, 0.0, tol=5e-4)
        c.add("cop >= LL", px - lo, 0.0, np.inf, tol=2e-3)
        c.add("cop <= UL", hi - px, 0.0, np.inf, tol=2e-3)
        tau = o["tau"]
        for dof, (lo_t, hi_t) in sorted(self.limits.items()):
            name = self.model.joint(int(self.model.dof_jntid[dof])).name
            scale = max(abs(lo_t), abs(hi_t))
            val = o["tau_toe"] if (self.segmented and name == "toe") else tau[dof]
            c.add(f"torque {name}", val / scale, lo_t / scale, hi_t / scale, tol=1e-2)
        # torso-hip coupling: forward trunk lean (torso > 0) with hip flexion (hip > 0)
        c.add(
            "torso-hip coupling", q[self._dof("torso")] * q[self._dof("hip")], 0.0, np.inf, tol=1e-3
        )
        return c

    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        o = self._f(q=q, qd=qd, qdd=qdd)
        c = Constraints()
        c.add("initial com x", o["com"][0] - par[0], 0.0, 0.0, tol=1e-5)
        c.add("initial com y", o["com"][2] - par[1], 0.0, 0.0, tol=1e-5)
        c.add("initial com yd", o["comv"][2], 0.0, 0.0, tol=1e-5)
        c.add("initial lean", par[2] * o["trunk"], 0.0, np.inf, tol=1e-4)
        return c

    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Constraints:
        o = self._f(q=q, qd=qd, qdd=qdd)
        c = Constraints()
        c.add("final com x", o["com"][0] - self._home_x, 0.0, 0.0, tol=1e-5)
        c.add("final com y", o["com"][2] - self.y_home, 0.0, 0.0, tol=1e-5)
        c.add("final velocity", qd, 0.0, 0.0, tol=1e-5)
        c.add("final acceleration", qdd, 0.0, 0.0, tol=1e-4)
        if self.segmented:  # foot flat, toe flat: contact mode 1
            c.add("final foot angle", o["t1"], -1e-3, 1e-3, tol=1e-4)
            c.add("final toe angle", o["t2"], -1e-3, 1e-3, tol=1e-4)
        return c

    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        o = self._f(q=q, qd=qd, qdd=ca.SX.zeros(self.nv))
        return ca.vertcat(o["com"][0], o["com"][2], o["comv"][0], o["comv"][2])

    def q_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.model
        lo, hi = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for j in range(m.njnt):
            if m.jnt_limited[j]:
                lo[m.jnt_dofadr[j]], hi[m.jnt_dofadr[j]] = m.jnt_range[j]
        return lo, hi

    def guess(self, x: float, y: float, n: int) -> np.ndarray:
        """Home posture at rest (the foot flat at home) at every knot."""
        from bobgym.models.posture import stand

        data = mujoco.MjData(self.model)
        stand(self.model, data, {"knee": 0.15, "ankle": -0.05, "hip": 0.05, "torso": 0.02})
        q0 = np.array(data.qpos)
        knot = np.concatenate([q0, np.zeros(self.nv), np.zeros(self.nv)])
        return np.tile(knot, n + 1)

    def home_x(self) -> float:
        return self._home_x
