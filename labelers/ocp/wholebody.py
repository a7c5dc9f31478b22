"""Whole-body biped (flat or segmented foot) as a BoB problem (paper "Constraints for Dynamic
Balance").

The decision coordinates are the stance coordinates of
:class:`~bobgym.labelers.model.stance.StanceModel` (joint angles, plus the foot angle theta1 for
the rocking segmented foot), so the
stance is kept by construction: the flat foot stays in mode 1, the segmented foot rolls on the
heel or the ball without slipping (the paper's arc constraints). Ground reaction, COP (Eq. 1-4)
and joint torques come from the stance model's Newton-Euler equations of the MJCF's bodies; the
reaction acts on the toe where the COP lies ahead of the ball (tanh blend).

Constraints: COP between the smooth surfaces of :mod:`bobgym.labelers.model.contact`
(Eq. 7-9; mode 1 for the flat foot), toe tip not below the ground, unilateral force and friction
cone (Eq. 6), joint ranges, actuator torque ranges, and the torso-hip coupling, written so that
forward trunk lean goes with hip flexion (docs/labeler.md).
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.model.contact import FootParams, cop_limit_surfaces, flat_limits, smooth_step
from bobgym.labelers.model.dynamics import actuated_limits
from bobgym.labelers.model.stance import StanceModel
from bobgym.labelers.ocp.ipopt_options import QUIET
from bobgym.labelers.ocp.transcription import JOINT_RANGE_MARGIN, BobProblem, Constraints
from bobgym.models import custom_numeric
from bobgym.models.posture import pitch

TOE_SHARE_DELTA = 0.002  # m, smoothness of the COP-on-toe switch
COP_TOL = 2e-3  # m, re-check tolerance on the COP limits
COUPLING_EPS = 5e-4  # rad^2, relaxation of q_torso q_hip >= 0 (a degenerate constraint at 0)


class WholeBodyProblem(BobProblem):
    """BoB problem of a whole-body biped MJCF; a jointed ``toe`` makes it the rocking
    (segmented) foot, else the foot is held flat (mode 1)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        cop_margin: float = 0.0,
        fz_min: float = 0.0,
        friction_margin: float = 0.0,
    ) -> None:
        if not (0.0 <= cop_margin < 0.05 and 0.0 <= fz_min < 1.0 and 0 <= friction_margin < 1):
            raise ValueError(
                "need 0 <= cop_margin < 0.05 m, 0 <= fz_min < 1 and 0 <= friction_margin < 1, "
                f"got {cop_margin}, {fz_min}, {friction_margin}"
            )
        self.model = model
        # robustness margins of replay plans (none for the BoB): the NLP keeps the COP this far
        # inside its limits, the normal force above fz_min m g and the friction force
        # friction_margin m g inside the cone
        self.cop_margin, self.fz_min, self.friction_margin = cop_margin, fz_min, friction_margin
        self.segmented = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "toe") >= 0
        self.stance = StanceModel(model, rocking=self.segmented)
        self.nv = self.stance.nr
        self.foot = FootParams.from_model(model)
        self.mg = self.stance.rb.total_mass * float(-model.opt.gravity[2])
        self.y_home = custom_numeric(model, "lip_y0")  # paper: home COM height lowered to 1.12
        self.limits = actuated_limits(model)
        self._build()

    def index(self, name: str) -> int:
        """Position of a stance coordinate (``theta1`` or a joint name) in ``r``."""
        return self.stance.names.index(name)

    def _build(self) -> None:
        st, m = self.stance, self.model
        rb = st.rb
        ball = st.of_q(rb.site("ball"))
        share = smooth_step((st.px - ball[0]) / TOE_SHARE_DELTA) if self.segmented else 0
        # joint torques indexed by MuJoCo dof (root rows zero: the ground reaction balances them)
        tau = ca.SX.zeros(m.nv)
        tau[st.joint_dofs] = ca.substitute(st.tau, st.toe_share, share)
        outputs = {
            "fx": st.fx,
            "fy": st.fz,
            "px": st.px,
            "t2": -pitch(st.of_q(rb.bodies[m.body("toe").id].rot)),
            "tau": tau,
            "tip": st.of_q(rb.site("toe_tip")),
            "com": st.com,
            "comv": st.com_vel,
            "trunk": pitch(st.of_q(rb.bodies[m.body("trunk").id].rot)),
        }
        #: (r, rd, rdd) -> ground reaction, COP, toe angle, joint torques, toe tip, COM, trunk pitch
        self.quantities = ca.Function(
            "wb", [st.r, st.rd, st.rdd], list(outputs.values()), ["r", "rd", "rdd"], list(outputs)
        )

    # ------------------------------------------------------------------ constraints
    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Constraints:
        o = self.quantities(r=q, rd=qd, rdd=qdd)
        c = Constraints()
        foot, mg = self.foot, self.mg
        fx, fy, px = o["fx"], o["fy"], o["px"]
        c.add("normal force", fy / mg, 0.0, np.inf, tol=5e-3, margin=self.fz_min)
        friction_margin = 4e-3 + self.friction_margin
        c.add("friction+", (fx - foot.mu * fy) / mg, -np.inf, 0.0, tol=5e-3, margin=friction_margin)
        c.add("friction-", (fx + foot.mu * fy) / mg, 0.0, np.inf, tol=5e-3, margin=friction_margin)
        if self.segmented:
            lo, hi = cop_limit_surfaces(q[self.index("theta1")], o["t2"], foot)
            c.add("toe tip z", o["tip"][2], 0.0, np.inf, tol=5e-4)
        else:
            lo, hi = flat_limits(foot)
        cop_margin = 0.75 * COP_TOL + self.cop_margin
        c.add("cop >= LL", px - lo, 0.0, np.inf, tol=COP_TOL, margin=cop_margin)
        c.add("cop <= UL", hi - px, 0.0, np.inf, tol=COP_TOL, margin=cop_margin)
        tau = o["tau"]
        for dof, (lo_t, hi_t) in sorted(self.limits.items()):
            name = self.model.joint(int(self.model.dof_jntid[dof])).name
            scale = max(abs(lo_t), abs(hi_t))
            # 1 % of the joint's strength, and no finer than the COP tolerance's moment m g 2 mm
            tol = max(1e-2, COP_TOL * mg / scale)
            c.add(f"torque {name}", tau[dof] / scale, lo_t / scale, hi_t / scale, tol, tol / 4)
        # torso-hip coupling: forward trunk lean (torso > 0) with hip flexion (hip > 0)
        coupling = q[self.index("torso")] * q[self.index("hip")]
        c.add("torso-hip coupling", coupling, -COUPLING_EPS, np.inf, tol=1e-3)
        return c

    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        o = self.quantities(r=q, rd=qd, rdd=qdd)
        c = Constraints()
        c.add("initial com x", o["com"][0] - par[0], 0.0, 0.0, tol=1e-5)
        c.add("initial com y", o["com"][2] - par[1], 0.0, 0.0, tol=1e-5)
        c.add("initial com yd", o["comv"][2], 0.0, 0.0, tol=1e-5)
        c.add("initial lean", par[2] * o["trunk"], 0.0, np.inf, tol=1e-4)
        if self.segmented:  # the push meets a standing biped: foot and toe flat and at rest
            for name in ("theta1", "toe"):
                c.add(f"initial {name}", q[self.index(name)], -1e-3, 1e-3, tol=1e-4)
                c.add(f"initial {name} rate", qd[self.index(name)], 0.0, 0.0, tol=1e-5)
        return c

    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Constraints:
        o = self.quantities(r=q, rd=qd, rdd=qdd)
        c = Constraints()
        c.add("final com x", o["com"][0] - self.home_x(), 0.0, 0.0, tol=1e-5)
        c.add("final com y", o["com"][2] - self.y_home, 0.0, 0.0, tol=1e-5)
        c.add("final velocity", qd, 0.0, 0.0, tol=1e-5)
        c.add("final acceleration", qdd, 0.0, 0.0, tol=1e-4)
        if self.segmented:  # foot flat, toe flat: contact mode 1
            c.add("final foot angle", q[self.index("theta1")], -1e-3, 1e-3, tol=1e-4)
            c.add("final toe angle", o["t2"], -1e-3, 1e-3, tol=1e-4)
        return c

    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        o = self.quantities(r=q, rd=qd, rdd=ca.SX.zeros(self.nv))
        return ca.vertcat(o["com"][0], o["com"][2], o["comv"][0], o["comv"][2])

    def q_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        m, st = self.model, self.stance
        lo, hi = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for k, d in enumerate(st.joint_dofs):
            j = int(m.dof_jntid[d])
            if m.jnt_limited[j]:
                lo[k + st.rocking], hi[k + st.rocking] = m.jnt_range[j]
        return lo, hi

    def pinned_bounds(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Segmented foot: first solve with the foot and toe held flat (the flat-foot problem)."""
        if not self.segmented:
            return None
        lo, hi = self.q_bounds()
        lo, hi = lo + JOINT_RANGE_MARGIN, hi - JOINT_RANGE_MARGIN
        lo[self.index("theta1")] = hi[self.index("theta1")] = 0.0
        lo[self.index("toe")] = hi[self.index("toe")] = JOINT_RANGE_MARGIN
        return lo, hi

    def guess(self, x: float, y: float, times: np.ndarray) -> np.ndarray:
        """A static posture with the COM at ``(x, y)`` easing into the home posture."""
        r_start = self.posture(x, y)
        r_home = self.posture(self.home_x(), self.y_home)
        s = np.asarray(times) / self.horizon
        # quintic smoothstep over the first half of the horizon, then rest
        u = np.clip(2 * s, 0.0, 1.0)
        rate = 2 / self.horizon
        shape = u**3 * (10 - 15 * u + 6 * u**2)
        dshape = 30 * u**2 * (1 - u) ** 2 * rate
        ddshape = 60 * u * (1 - u) * (1 - 2 * u) * rate**2
        d = r_home - r_start
        rs = r_start + np.outer(shape, d)
        return np.hstack([rs, np.outer(dshape, d), np.outer(ddshape, d)]).ravel()

    def posture(self, x: float, y: float) -> np.ndarray:
        """Foot-flat static posture with its COM nearest ``(x, y)``, then nearest a mild crouch.

        The trunk leans with the sign of ``x - x0`` (the lean rule) and the torso-hip coupling
        holds; solved as a small NLP (a guess only: where no posture reaches ``(x, y)`` it returns
        the closest one).
        """
        r = ca.SX.sym("r", self.nv)
        o = self.quantities(r=r, rd=ca.SX.zeros(self.nv), rdd=ca.SX.zeros(self.nv))
        nominal = np.zeros(self.nv)
        nominal[self.index("knee")] = 0.25
        nominal[self.index("ankle")] = -0.1
        g = ca.vertcat(
            self.lean_sign(x) * o["trunk"], r[self.index("torso")] * r[self.index("hip")]
        )
        lbx, ubx = self.q_bounds()
        if self.segmented:  # foot and toe flat
            for name in ("theta1", "toe"):
                lbx[self.index(name)] = ubx[self.index(name)] = 0.0
        miss = (o["com"][0] - x) ** 2 + (o["com"][2] - y) ** 2
        nlp = {"x": r, "f": 1e4 * miss + 1e-2 * ca.sumsqr(r - nominal), "g": g}
        solver = ca.nlpsol("posture", "ipopt", nlp, QUIET)
        sol = solver(x0=np.clip(nominal, lbx, ubx), lbx=lbx, ubx=ubx, lbg=0, ubg=np.inf)
        return np.array(sol["x"]).ravel()
