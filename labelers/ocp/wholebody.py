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
cone (Eq. 6), joint ranges, joint torques within the strength of :mod:`bobgym.models.strength`
(``torque_model``: angle- and speed-dependent, or the constant actuator ranges), and the
torso-hip coupling, written so that forward trunk lean goes with hip flexion (docs/labeler.md).

The initial state (beyond the sampled COM position, zero vertical COM velocity and the lean rule)
is set by two options:

* ``initial_momentum``: ``free`` (any joint velocities), ``zero`` (no centroidal angular momentum,
  H_z(0) = 0: a pure COM-velocity perturbation) or ``impulse`` (the velocities a horizontal impulse
  on the body ``impulse_body`` produces from rest, ``M qd0 = J^T lambda``, with the foot flat and
  held by the ground; the vertical COM velocity is then the one the push gives, not zero);
* ``initial_foot`` (segmented foot): ``flat`` (foot and toe flat and at rest), ``rest`` (any
  allowed contact mode, at rest) or ``free`` (any mode, any foot and toe rates); None: ``flat``
  with an impulse, else ``rest``.
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.model.contact import FootParams, cop_limit_surfaces, flat_limits, smooth_step
from bobgym.labelers.model.stance import StanceModel
from bobgym.labelers.ocp.ipopt_options import QUIET
from bobgym.labelers.ocp.transcription import JOINT_RANGE_MARGIN, BobProblem, Constraints
from bobgym.models import custom_numeric
from bobgym.models.posture import pitch
from bobgym.models.stance import FEASIBLE_MODES
from bobgym.models.stance import profile as contact_profile
from bobgym.models.strength import DEFAULT_TORQUE_MODEL, Strength

TOE_SHARE_DELTA = 0.002  # m, smoothness of the COP-on-toe switch
COP_TOL = 2e-3  # m, re-check tolerance on the COP limits
COUPLING_EPS = 5e-4  # rad^2, relaxation of q_torso q_hip >= 0 (a degenerate constraint at 0)
INITIAL_MOMENTUM = ("free", "zero", "impulse")
INITIAL_FOOT = ("flat", "rest", "free")
DEFAULT_INITIAL_MOMENTUM = "zero"
DEFAULT_INITIAL_FOOT = "rest"
REACH_TOL = 1e-3  # m, a foot-flat posture that misses the COM by more cannot start the cold start


def initial_state(initial_momentum: str, initial_foot: str | None) -> tuple[str, str]:
    """The checked ``(initial_momentum, initial_foot)``; ``initial_foot`` None: ``flat`` for an
    ``impulse`` (the ground holds the foot flat against it), else the default. A one-line
    ValueError for an unknown option or an impulse with another foot state."""
    if initial_foot is None:
        initial_foot = "flat" if initial_momentum == "impulse" else DEFAULT_INITIAL_FOOT
    for option, value, known in (
        ("initial_momentum", initial_momentum, INITIAL_MOMENTUM),
        ("initial_foot", initial_foot, INITIAL_FOOT),
    ):
        if value not in known:
            raise ValueError(f"unknown {option} {value!r}; choose {', '.join(known)}")
    if initial_momentum == "impulse" and initial_foot != "flat":
        raise ValueError(
            f"initial_momentum 'impulse' holds the foot flat and at rest; initial_foot "
            f"{initial_foot!r} contradicts it (use flat)"
        )
    return initial_momentum, initial_foot


class WholeBodyProblem(BobProblem):
    """BoB problem of a whole-body biped MJCF; a jointed ``toe`` makes it the rocking
    (segmented) foot, else the foot is held flat (mode 1)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        cop_margin: float = 0.0,
        fz_min: float = 0.0,
        friction_margin: float = 0.0,
        torque_model: str = DEFAULT_TORQUE_MODEL,
        initial_momentum: str = DEFAULT_INITIAL_MOMENTUM,
        initial_foot: str | None = None,
        impulse_body: str = "trunk",
        profile: str = "paper",
    ) -> None:
        if not (0.0 <= cop_margin < 0.05 and 0.0 <= fz_min < 1.0 and 0 <= friction_margin < 1):
            raise ValueError(
                "need 0 <= cop_margin < 0.05 m, 0 <= fz_min < 1 and 0 <= friction_margin < 1, "
                f"got {cop_margin}, {fz_min}, {friction_margin}"
            )
        initial_momentum, initial_foot = initial_state(initial_momentum, initial_foot)
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, impulse_body) < 0:
            raise ValueError(f"impulse_body {impulse_body!r} is not a body of the model")
        self.strength = Strength(model, torque_model)
        self.segmented = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "toe") >= 0
        #: the stance rules (``bobgym.models.stance``): ``paper`` reproduces the paper, ``env`` is
        #: what the MuJoCo env realises; the flat foot keeps mode 1
        self.profile = contact_profile(profile).with_modes(
            FEASIBLE_MODES if self.segmented else (1,)
        )
        self.initial_momentum, self.initial_foot = initial_momentum, initial_foot
        self.impulse_body = impulse_body
        self._postures: dict[tuple[float, float, bool, bool], tuple[np.ndarray, float]] = {}
        self.model = model
        # robustness margins of replay plans (none for the BoB): the NLP keeps the COP this far
        # inside its limits, the normal force above fz_min m g and the friction force
        # friction_margin m g inside the cone
        self.cop_margin, self.fz_min, self.friction_margin = cop_margin, fz_min, friction_margin
        self.stance = StanceModel(model, rocking=self.segmented, push_body=impulse_body)
        self.nv = self.stance.nr
        self.foot = FootParams.from_model(model)
        self.mg = self.stance.rb.total_mass * float(-model.opt.gravity[2])
        self.y_home = custom_numeric(model, "lip_y0")  # paper: home COM height lowered to 1.12
        self._build()

    @property
    def coordinate_names(self) -> list[str]:
        """Names of the stance coordinates, in ``r`` order."""
        return list(self.stance.names)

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
            "h_z": st.h_z,
            "momentum": st.momentum,
            "push_jx": ca.jacobian(st.body_com[m.body(self.impulse_body).id][0], st.r).T,
        }
        #: (r, rd, rdd) -> ground reaction, COP, toe angle, joint torques, toe tip, COM, trunk pitch
        self.quantities = ca.Function(
            "wb",
            [st.r, st.rd, st.rdd, st.push],
            list(outputs.values()),
            ["r", "rd", "rdd", "push"],
            list(outputs),
        )

    # ------------------------------------------------------------------ constraints
    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, shape: ca.SX | float = 0.0) -> Constraints:
        return self.stance_constraints(q, qd, qdd, 0.0)

    def stance_constraints(
        self, q: ca.SX, qd: ca.SX, qdd: ca.SX, push: ca.SX | float
    ) -> Constraints:
        """The path constraints with a horizontal force ``push`` (N) on ``impulse_body``."""
        o = self.quantities(r=q, rd=qd, rdd=qdd, push=push)
        c = Constraints()
        foot, mg = self.foot, self.mg
        fx, fy, px = o["fx"], o["fy"], o["px"]
        c.add("normal force", fy / mg, 0.0, np.inf, tol=5e-3, margin=self.fz_min)
        friction_margin = 4e-3 + self.friction_margin
        c.add("friction+", (fx - foot.mu * fy) / mg, -np.inf, 0.0, tol=5e-3, margin=friction_margin)
        c.add("friction-", (fx + foot.mu * fy) / mg, 0.0, np.inf, tol=5e-3, margin=friction_margin)
        if self.segmented:
            lo, hi = cop_limit_surfaces(q[self.index("theta1")], o["t2"], foot, self.profile)
            c.add("toe tip z", o["tip"][2], 0.0, np.inf, tol=5e-4)
        else:
            lo, hi = flat_limits(foot)
        cop_margin = 0.75 * COP_TOL + self.cop_margin
        c.add("cop >= LL", px - lo, 0.0, np.inf, tol=COP_TOL, margin=cop_margin)
        c.add("cop <= UL", hi - px, 0.0, np.inf, tol=COP_TOL, margin=cop_margin)
        tau = o["tau"]
        for s in self.strength.joints:
            scale = max(abs(s.lo), abs(s.hi))
            # 1 % of the joint's strength, and no finer than the COP tolerance's moment m g 2 mm
            tol = max(1e-2, COP_TOL * mg / scale)
            t = tau[s.dof] / scale
            if self.strength.torque_model == "constant":
                c.add(f"torque {s.joint}", t, s.lo / scale, s.hi / scale, tol, tol / 4)
                continue
            k = self.index(s.joint)
            lo_t, hi_t = s.limits(q[k], qd[k], self.strength.torque_model, ca)
            c.add(f"torque {s.joint} >= limit", t - lo_t / scale, 0.0, np.inf, tol, tol / 4)
            c.add(f"torque {s.joint} <= limit", hi_t / scale - t, 0.0, np.inf, tol, tol / 4)
        # torso-hip coupling: forward trunk lean (torso > 0) with hip flexion (hip > 0)
        coupling = q[self.index("torso")] * q[self.index("hip")]
        c.add("torso-hip coupling", coupling, -COUPLING_EPS, np.inf, tol=1e-3)
        return c

    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        o = self.quantities(r=q, rd=qd, rdd=qdd)
        c = Constraints()
        c.add("initial com x", o["com"][0] - par[0], 0.0, 0.0, tol=1e-5)
        c.add("initial com y", o["com"][2] - par[1], 0.0, 0.0, tol=1e-5)
        if self.initial_momentum != "impulse":  # a horizontal push sets the vertical velocity
            c.add("initial com yd", o["comv"][2], 0.0, 0.0, tol=1e-5)
        c.add("initial lean", par[2] * o["trunk"], 0.0, np.inf, tol=1e-4)
        if self.segmented and self.initial_foot != "free":  # foot and toe at rest, flat if told
            for name in ("theta1", "toe"):
                if self.initial_foot == "flat":
                    c.add(f"initial {name}", q[self.index(name)], -1e-3, 1e-3, tol=1e-4)
                c.add(f"initial {name} rate", qd[self.index(name)], 0.0, 0.0, tol=1e-5)
        # momenta in velocity units: H_z / (m y0), and M qd / (m * 1 m)
        mass = self.stance.rb.total_mass
        if self.initial_momentum == "zero":
            c.add("initial momentum", o["h_z"] / (mass * self.y_home), 0.0, 0.0, tol=1e-5)
        elif self.initial_momentum == "impulse":
            # M qd0 = jx lambda for one lambda: with b the ankle (whose column of jx, the push
            # point's height above it, never vanishes), jx_b p_i - jx_i p_b = 0 for every other
            # joint i; the foot and toe are held by the ground (rates 0 above)
            p, jx, b = o["momentum"], o["push_jx"], self.index("ankle")
            for name in self.stance.names:
                if name in ("theta1", "toe", "ankle"):
                    continue
                i = self.index(name)
                c.add(f"initial impulse {name}", (jx[b] * p[i] - jx[i] * p[b]) / mass, 0, 0, 1e-5)
        return c

    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        o = self.quantities(r=q, rd=qd, rdd=qdd)
        c = Constraints()
        c.add("final com x", o["com"][0] - self.home_x(), 0.0, 0.0, tol=1e-5)
        c.add("final com y", o["com"][2] - self.y_home, 0.0, 0.0, tol=1e-5)
        for name, expr, lb, ub, tol in self.rest(q, qd, qdd):
            c.add(name, expr, lb, ub, tol)
        return c

    def rest(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> list[tuple]:
        """Rest at the end, wherever the COM is: ``(name, expr, lb, ub, tol)`` rows."""
        o = self.quantities(r=q, rd=qd, rdd=qdd)
        rows = [
            ("final velocity", qd, 0.0, 0.0, 1e-5),
            ("final acceleration", qdd, 0.0, 0.0, 1e-4),
        ]
        if self.segmented:  # foot flat, toe flat: contact mode 1
            rows.append(("final foot angle", q[self.index("theta1")], -1e-3, 1e-3, 1e-4))
            rows.append(("final toe angle", o["t2"], -1e-3, 1e-3, 1e-4))
        return rows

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

    def pinned_bounds(self, x: float, y: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Segmented foot: first solve with the foot and toe held flat (the flat-foot problem),
        where a foot-flat posture reaches the COM ``(x, y)`` (else None: one stage from the
        free-foot guess)."""
        if not self.segmented:
            return None
        if self._foot_free() and self._posture(x, y, flat=True)[1] > REACH_TOL:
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
        """Static posture with its COM nearest ``(x, y)``, then nearest a mild crouch: foot flat,
        or, for a segmented foot whose initial foot is not held flat and where no flat posture
        reaches, the better of the foot rocked onto the ball (toe flat) and onto the heel (toe in
        line with the foot)."""
        r, miss = self._posture(x, y, flat=True)
        if self._foot_free() and miss > REACH_TOL:
            rocked = (self._posture(x, y, flat=False, heel=h) for h in (False, True))
            r = min(rocked, key=lambda pair: pair[1])[0]
        return r

    def _foot_free(self) -> bool:
        """Whether the initial foot angle is free (segmented foot, not held flat)."""
        return self.segmented and self.initial_foot != "flat"

    def _posture(
        self, x: float, y: float, flat: bool, heel: bool = False
    ) -> tuple[np.ndarray, float]:
        """One static-posture NLP (see :meth:`posture`): ``(r, COM miss in m)``.

        The trunk leans with the sign of ``x - x0`` (the lean rule) and the torso-hip coupling
        holds (a guess only: where no posture reaches ``(x, y)`` it returns the closest one).
        """
        key = (round(x, 6), round(y, 6), flat, heel)
        if key in self._postures:
            return self._postures[key]
        r = ca.SX.sym("r", self.nv)
        o = self.quantities(r=r, rd=ca.SX.zeros(self.nv), rdd=ca.SX.zeros(self.nv))
        nominal = np.zeros(self.nv)
        nominal[self.index("knee")] = 0.25
        nominal[self.index("ankle")] = -0.1
        g = [self.lean_sign(x) * o["trunk"], r[self.index("torso")] * r[self.index("hip")]]
        lbx, ubx = self.q_bounds()
        if self.segmented and flat:  # foot and toe flat
            for name in ("theta1", "toe"):
                lbx[self.index(name)] = ubx[self.index(name)] = 0.0
        elif self.segmented:
            t1 = self.index("theta1")
            if heel:  # on the heel (mode 4), the toe in line with the foot
                lbx[t1], ubx[t1] = 0.0, 0.5
                lbx[self.index("toe")] = ubx[self.index("toe")] = 0.0
            else:  # on the ball, heel raised, toe flat on the ground (mode 2)
                lbx[t1], ubx[t1] = -0.8, 0.0
                g.append(o["t2"])
        miss = (o["com"][0] - x) ** 2 + (o["com"][2] - y) ** 2
        nlp = {"x": r, "f": 1e4 * miss + 1e-2 * ca.sumsqr(r - nominal), "g": ca.vertcat(*g)}
        solver = ca.nlpsol("posture", "ipopt", nlp, QUIET)
        ubg = [np.inf, np.inf] + ([0.0] if len(g) > 2 else [])
        sol = solver(x0=np.clip(nominal, lbx, ubx), lbx=lbx, ubx=ubx, lbg=0, ubg=ubg)
        out = np.array(sol["x"]).ravel()
        com = np.array(self.quantities(r=out, rd=np.zeros(self.nv), rdd=np.zeros(self.nv))["com"])
        self._postures[key] = (out, float(np.hypot(com[0, 0] - x, com[2, 0] - y)))
        return self._postures[key]
