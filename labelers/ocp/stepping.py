"""Stepping problems of the two-legged models (Peng, Mummolo & Kim 2020, "the paper"), on the
BoB's transcription.

Four kinds, each an extreme initial COM x-velocity at a sampled COM position ``(x, y)``:

* ``ss``: the single-support balance stability boundary (BSB): the stance foot flat, the other
  foot above the ground (paper Eq. 6) from its sampled position, rest at the end;
* ``ds``: the double-support BSB: both feet flat, the front one's ankle ``step_length`` ahead,
  each foot with its own reaction (COP, friction, normal force: Eq. 1, 3, 4, 17-18), rest;
* ``sub``: the paper's steppable unbalanced boundary: single support until the swing ankle is at
  least ``step_length`` away and ahead (Eq. 7-8) at the free final time ``t_step`` (at most
  ``max_horizon``, the paper's T = 4 s); nothing is asked after the step;
* ``cb1``: bobgym's one-step capture boundary (the ``steppable`` label): single support until the
  swing foot touches down flat and at rest (no impact) at ``step_length``, at a free time of at
  least ``min_swing_time``, then double support to rest.

Time is normalised: the spline runs over tau in [0, 1] and the horizon ``T`` is a coordinate held
constant (fixed for ``ss``/``ds``, free for ``sub``/``cb1``), so physical rates are ``qd / T`` and
``qdd / T^2``. The step length is a constant coordinate too, so one transcription serves every
step length. ``cb1``'s touch-down is at tau = :data:`TOUCHDOWN` through the transcription's
per-point schedule (the pulse shape: 1 in single support, 0 after). The double-support split of
the reaction is three extra spline coordinates ``load, friction, cop``, the other foot's wrench
linear in them (:class:`~bobgym.labelers.model.two_feet.TwoFootModel`).

The remaining constraints are the standing BoB's: joint ranges and strengths (the model's torque
model), joint speed limits where the model has them (the servos' no-load speed), the torso-hip
coupling on the stance hip where there is a lumbar joint, the initial COM at ``(x, y)`` with zero
vertical velocity and zero centroidal angular momentum, and the lean rule (not in untied
``ds``: :meth:`StepProblem.lean_sign`). ``lock`` holds joints
at 0 (the paper's constrained arms); ``trunk_pitch`` (rad) bounds the trunk's world pitch at
every time either way, the upright-trunk variant of the state labeler.
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.model.two_feet import TwoFootModel
from bobgym.labelers.ocp.from_state import check_trunk_pitch
from bobgym.labelers.ocp.ipopt_options import QUIET
from bobgym.labelers.ocp.transcription import BobProblem, Constraints
from bobgym.labelers.ocp.wholebody import COP_TOL, COUPLING_EPS
from bobgym.models.posture import home_com, pitch
from bobgym.models.stance import STEP_FALL_FRACTION
from bobgym.models.strength import Strength, default_torque_model

KINDS = ("ss", "ds", "sub", "cb1")
# cb1: touch-down at this fraction of the free horizon; the rest of it (9 swing times) is the
# double support to rest, long enough not to cost velocity (the LIP check: under 1e-4 m/s)
TOUCHDOWN = 0.1
HORIZON = 3.0  # s, ss and ds (the standing BoB's)
MAX_HORIZON = 4.0  # s, sub: t_step at most the paper's T; cb1: swings up to 0.4 s
# s, cb1 and sub: the swing lasts at least this long; a modelling choice (the paper has none) that
# binds almost every optimum and sets DARwIn's CB1 and the human's SUB (docs/stepping.md)
MIN_SWING_TIME = 0.2
PIN_TOL = 1e-3  # m, rad: the pinned foot's pose between the knots
PIN_SLACK = 10.0  # cb1: the touch-down pins' bounds (m, rad) before the touch-down
REST_DROP = 0.01  # m, the sampled COM height: the reference posture's lowered by 1 cm
# the DS reach's NLPs start from this many postures, COM x across the support (the human's rear
# end at 0.55 m from 5, 9, 17, 33: 0.166, 0.131, 0.126, 0.126 m)
REACH_STARTS = 17
START_KNEE = 0.25  # rad, the knees' flexion the guesses' start postures keep near (the standing's)
# m, every non-foot geom above the floor at the knots and interior points: at 1 mm the human's
# hands, brought down to the floor by the forward SS end, dipped 2 mm between them
CLEARANCE = 4e-3
#: the double support's coordinates of the other foot's wrench: normal force, friction, COP
SPLIT = ("load", "friction", "cop")
# the standing BoB's NLP margins (WholeBodyProblem): friction (of m g), COP (m)
FRICTION_MARGIN, COP_MARGIN = 4e-3, 0.75 * COP_TOL


class StepProblem(BobProblem):
    """One stepping problem (``kind`` in :data:`KINDS`) of a two-legged model, ``stance`` foot
    ``r`` or ``l`` at x = 0 (its ankle), the other foot starting at ``swing`` = (dx, dz) from
    the stance ankle (``ss``, ``sub``, ``cb1``) or at ``(step_length, 0)`` (``ds``).

    Parameters ``par = [x, y, lean_sign, swing_dx, swing_dz, step_length]``.
    """

    horizon = 1.0
    n_par = 6

    def __init__(
        self,
        model: mujoco.MjModel,
        kind: str,
        stance: str = "r",
        lock: tuple[str, ...] = (),
        torque_model: str | None = None,
        symmetric: bool = False,
        final_com: str = "rest",
        min_swing_time: float = MIN_SWING_TIME,
        max_horizon: float = MAX_HORIZON,
        fixed_horizon: float = HORIZON,
        trunk_pitch: float | None = None,
    ) -> None:
        if kind not in KINDS:
            raise ValueError(f"unknown stepping problem {kind!r}; choose {', '.join(KINDS)}")
        if symmetric and kind != "ds":
            raise ValueError("symmetric legs stand side by side: only the ds problem (step 0)")
        if final_com not in ("rest", "home"):
            raise ValueError(f"final_com must be rest or home, not {final_com!r}")
        if not 0 < min_swing_time < TOUCHDOWN * max_horizon:
            raise ValueError(
                f"need 0 < min_swing_time < {TOUCHDOWN * max_horizon} s, got {min_swing_time}"
            )
        self.model, self.kind = model, kind
        self.feet = TwoFootModel(model, stance)
        st = self.feet
        unknown = [j for j in lock if j not in st.names]
        if unknown:
            raise ValueError(f"cannot lock unknown joint(s) {unknown}; joints: {st.names}")
        self.lock, self.symmetric, self.final_com = tuple(lock), symmetric, final_com
        self.min_swing_time, self.max_horizon = min_swing_time, max_horizon
        self.fixed_horizon = fixed_horizon
        self.trunk_pitch = check_trunk_pitch(trunk_pitch, True)
        self.strength = Strength(model, torque_model or default_torque_model(model))
        self.double = kind in ("ds", "cb1")  # a phase with load on the other foot
        nj = st.nr
        self.n_joints = nj
        names = list(st.names) + (list(SPLIT) if self.double else []) + ["T", "sl"]
        self._names = names
        self.nv = len(names)
        self.i_T, self.i_sl = self.nv - 2, self.nv - 1
        self.mg = st.rb.total_mass * float(-model.opt.gravity[2])
        self.home = home_com(model)
        self.fall_height = STEP_FALL_FRACTION * float(self.home[1])
        self.has_torso = "torso" in st.names
        self._build()

    # ------------------------------------------------------------------ model quantities
    @property
    def coordinate_names(self) -> list[str]:
        return list(self._names)

    def index(self, name: str) -> int:
        return self._names.index(name)

    def _build(self) -> None:
        st, m = self.feet, self.model
        w = st.swing
        sites = {k: st.site(f"{k}_{w}") for k in ("heel", "toe_tip", "ankle")}
        outputs = {
            "stance": st.stance_force,
            "other": st.other_force,
            "fz": st.fz,
            "tau": st.tau,
            "com": st.com,
            "comv": st.com_vel,
            "h_z": st.h_z,
            "trunk": pitch(st.of_q(st.rb.bodies[m.body("trunk").id].rot)),
            "heel_w": sites["heel"],
            "toe_w": sites["toe_tip"],
            "ankle_w": sites["ankle"],
            "pin": ca.vertcat(sites["ankle"][0], sites["ankle"][2], st.foot_pitch(w)),
            "clearance": ca.vertcat(*st.floor_clearance().values()),
        }  # fmt: skip
        args = [st.r, st.rd, st.rdd, st.split, st.push]
        self.quantities = ca.Function(
            "step", args, list(outputs.values()), ["r", "rd", "rdd", "split", "push"], list(outputs)
        )
        data = mujoco.MjData(m)
        mujoco.mj_kinematics(m, data)
        self.ankle0 = data.site(f"ankle_{st.stance}").xpos[[0, 2]].copy()

    def _physical(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        """Joint angles and physical rates, and the split (zeros in single support)."""
        nj, T = self.n_joints, q[self.i_T]
        split = q[nj : nj + 3] if self.double else ca.DM.zeros(3)
        return q[:nj], qd[:nj] / T, qdd[:nj] / T**2, split

    # ------------------------------------------------------------------ constraints
    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, shape: ca.SX | float = 0.0) -> Constraints:
        """Constraints at every time; ``shape`` is the schedule (1: single support, ``cb1``)."""
        single = {"ss": 1.0, "sub": 1.0, "ds": 0.0, "cb1": shape}[self.kind]
        r, rd, rdd, split = self._physical(q, qd, qdd)
        c = Constraints()
        if self.double:  # the other foot's share of the load in [0, 1], its friction and COP
            # within its cone and sole as linear rows of the split (path constraints: their
            # splines are re-checked with the stance foot's force and COP tolerances, in these
            # units), kept inside by the stance foot's friction and COP margins as fractions of
            # the load; no load on the other foot in single support
            load, friction, cop = ca.vertsplit(split)
            lo, hi = self.feet.stance_sole
            mu, sole = self.feet.mu, hi - lo
            f_in, c_in = 1 - FRICTION_MARGIN / mu, COP_MARGIN / sole
            f_tol, c_tol = 5e-3 / mu, COP_TOL / sole
            c.add("load in [0, 1]", load, 0.0, 1.0, tol=5e-3, margin=1e-4)
            c.add("other friction+", f_in * load - friction, 0.0, np.inf, tol=f_tol)
            c.add("other friction-", f_in * load + friction, 0.0, np.inf, tol=f_tol)
            c.add("other cop >= heel", cop - c_in * load, 0.0, np.inf, tol=c_tol)
            c.add("other cop <= toe", (1 - c_in) * load - cop, 0.0, np.inf, tol=c_tol)
            split = split * (1 - single)
        o = self.quantities(r=r, rd=rd, rdd=rdd, split=split, push=0.0)
        mg, mu = self.mg, self.feet.mu
        fx, fz, mz = ca.vertsplit(o["stance"])
        c.add("normal force", o["fz"] / mg, 0.0, np.inf, tol=5e-3)
        c.add("friction+", (fx - mu * fz) / mg, -np.inf, 0.0, 5e-3, FRICTION_MARGIN)
        c.add("friction-", (fx + mu * fz) / mg, 0.0, np.inf, 5e-3, FRICTION_MARGIN)
        lo, hi = self.feet.stance_sole
        # COP within the stance sole, in moment form (x_cop f_z): valid at any load
        c.add("cop >= heel", (mz - lo * fz) / mg, 0.0, np.inf, COP_TOL, COP_MARGIN)
        c.add("cop <= toe", (hi * fz - mz) / mg, 0.0, np.inf, COP_TOL, COP_MARGIN)
        for name in ("heel_w", "toe_w"):  # the other sole never below the ground (Eq. 6)
            c.add(f"{name} z", o[name][2], 0.0, np.inf, tol=5e-4)
        # the stepping envs' fall (bobgym's, not the paper's): without it an optimum may end
        # lying on the floor, "at rest" (docs/stepping.md)
        c.add("com above the fall height", o["com"][2] - self.fall_height, 0.0, np.inf, tol=1e-4)
        # and the other (the envs': a floor contact of any geom but the feet's): CLEARANCE at the
        # points, so that the spline between them stays above the floor (re-checked to 1 mm)
        c.add("non-foot geoms above the floor", o["clearance"], 0.0, np.inf, 1e-3, CLEARANCE)
        if self.trunk_pitch is not None:  # the upright-trunk variant (no env has the rule)
            c.add("trunk pitch", o["trunk"], -self.trunk_pitch, self.trunk_pitch, tol=1e-3)
        if self.double and not self.symmetric:  # touched down: the other foot flat, at rest, at
            # the step length (symmetric legs put it on the stance foot: the pins would repeat it)
            target = ca.vertcat(q[self.i_sl] + self.ankle0[0], self.ankle0[1], 0.0)
            # the pose at the knots (rates too would over-determine the spline), an equality once
            # down, inactive while the schedule says single support (cb1); re-checked between
            # the knots to PIN_TOL
            relax = PIN_SLACK if self.kind == "cb1" else 0.0
            c.add("touch-down pin", o["pin"] - target, 0.0, 0.0, PIN_TOL, relax=relax,
                  knots_only=True)  # fmt: skip
        self._torques(c, r, rd, o["tau"])
        if self.has_torso:  # torso-hip coupling of the stance hip (the standing BoB's rule)
            c.add("torso-hip coupling", self._coupling(r), -COUPLING_EPS, np.inf, tol=1e-3)
        if self.symmetric:
            for name in self.feet.names:
                if name in self.lock:  # held at 0 on both sides already
                    continue
                if name.endswith("_r") and name[:-2] + "_l" in self.feet.names:
                    diff = r[self.feet.index(name)] - r[self.feet.index(name[:-2] + "_l")]
                    c.add(f"symmetric {name[:-2]}", diff, 0.0, 0.0, tol=1e-5)
        return c

    def _coupling(self, r: ca.SX) -> ca.SX:
        """The torso-hip coupling's product: the torso's angle times the stance hip's."""
        return r[self.feet.index("torso")] * r[self.feet.index(f"hip_{self.feet.stance}")]

    def _torques(self, c: Constraints, r: ca.SX, rd: ca.SX, tau: ca.SX) -> None:
        """Joint torques within the strength, joint speeds within the speed limits."""
        mg = self.mg
        for s in self.strength.joints:
            k = self.feet.joint_dofs.index(s.dof)
            scale = max(abs(s.lo), abs(s.hi))
            tol = max(1e-2, COP_TOL * mg / scale)
            lo_t, hi_t = s.limits(r[k], rd[k], self.strength.torque_model, ca)
            c.add(f"torque {s.joint} >= limit", (tau[k] - lo_t) / scale, 0.0, np.inf, tol, tol / 4)
            c.add(f"torque {s.joint} <= limit", (hi_t - tau[k]) / scale, 0.0, np.inf, tol, tol / 4)
            top = getattr(s, "max_speed", np.inf)
            if np.isfinite(top):
                c.add(f"speed {s.joint}", rd[k] / top, -1.0, 1.0, tol=1e-3)

    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        r, rd, rdd, split = self._physical(q, qd, qdd)
        o = self.quantities(r=r, rd=rd, rdd=rdd, split=split, push=0.0)
        c = Constraints()
        c.add("initial com x", o["com"][0] - par[0], 0.0, 0.0, tol=1e-5)
        c.add("initial com y", o["com"][2] - par[1], 0.0, 0.0, tol=1e-5)
        c.add("initial com yd", o["comv"][2], 0.0, 0.0, tol=1e-5)
        c.add("initial lean", par[2] * o["trunk"], 0.0, np.inf, tol=1e-4)
        mass = self.feet.rb.total_mass
        c.add("initial momentum", o["h_z"] / (mass * self.home[1]), 0.0, 0.0, tol=1e-5)
        c.add("step length", q[self.i_sl] - par[5], 0.0, 0.0, tol=1e-6)
        if self.kind != "ds":  # the other foot starts where it was sampled
            rel = o["ankle_w"][[0, 2]] - ca.DM(self.ankle0)
            c.add("initial swing", rel - par[3:5], 0.0, 0.0, tol=1e-5)
        if self.kind in ("ss", "ds"):
            c.add("horizon", q[self.i_T] - self.fixed_horizon, 0.0, 0.0, tol=1e-6)
        for name in self.lock:
            c.add(f"locked {name}", q[self.index(name)], 0.0, 0.0, tol=1e-6)
        return c

    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        r, rd, rdd, split = self._physical(q, qd, qdd)
        o = self.quantities(r=r, rd=rd, rdd=rdd, split=split, push=0.0)
        c = Constraints()
        if self.kind == "sub":  # Eq. 8: the swing ankle at least the step length away, ahead
            rel = o["ankle_w"][[0, 2]] - ca.DM(self.ankle0)
            c.add("step reached", ca.sumsqr(rel) - q[self.i_sl] ** 2, 0.0, np.inf, tol=1e-5)
            c.add("step ahead", rel[0], 0.0, np.inf, tol=1e-5)
            return c
        nj = self.n_joints
        c.add("final velocity", qd[:nj], 0.0, 0.0, tol=1e-5)
        c.add("final acceleration", qdd[:nj], 0.0, 0.0, tol=1e-4)
        if self.final_com == "home":  # the standing BoB's: back over the support's middle
            mid = self.home[0] + (q[self.i_sl] / 2 if self.double else 0.0)
            c.add("final com x", o["com"][0] - mid, 0.0, 0.0, tol=1e-5)
            c.add("final com y", o["com"][2] - par[1], 0.0, 0.0, tol=1e-5)
        return c

    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        r, rd = q[: self.n_joints], qd[: self.n_joints] / q[self.i_T]
        nj = self.n_joints
        o = self.quantities(r=r, rd=rd, rdd=ca.SX.zeros(nj), split=ca.DM.zeros(3), push=0.0)
        return ca.vertcat(o["com"][0], o["com"][2], o["comv"][0], o["comv"][2])

    def constant_coordinates(self) -> list[int]:
        return [self.i_T, self.i_sl] + [self.index(n) for n in self.lock]

    def q_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        m, st = self.model, self.feet
        lo, hi = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for k, d in enumerate(st.joint_dofs):
            j = int(m.dof_jntid[d])
            if m.jnt_limited[j]:
                lo[k], hi[k] = m.jnt_range[j]
        for name in self.lock:  # held at 0 by the initial constraints (0 may be a range's end)
            lo[self.index(name)], hi[self.index(name)] = -np.inf, np.inf
        if self.kind in ("ss", "ds"):
            lo[self.i_T], hi[self.i_T] = 0.5 * self.fixed_horizon, 2 * self.fixed_horizon
        else:  # cb1: the swing lasts TOUCHDOWN T >= min_swing_time
            low = self.min_swing_time / (TOUCHDOWN if self.kind == "cb1" else 1.0)
            lo[self.i_T], hi[self.i_T] = low, self.max_horizon
        return lo, hi

    # ------------------------------------------------------------------ guesses
    def parameters(
        self, x: float, swing: tuple[float, float] = (0.0, 0.0), step_length: float = 0.0,
        y: float | None = None,
    ) -> np.ndarray:  # fmt: skip
        """``par`` of a sample: ``y`` defaults to :meth:`reference_height`."""
        if y is None:
            y = self.reference_height(swing, step_length)
        return np.array([x, y, self.lean_sign(x), swing[0], swing[1], step_length])

    def lean_sign(self, x: float) -> float:
        """The standing BoB's lean rule about the home COM x; off (0) for untied ``ds``, which
        the paper states without one: with the torso-hip coupling on the rear hip it left no
        state at all for some x of a long step (the human at 0.55 m: none with the trunk
        forward behind home + 0.321 m, none back ahead of home + 0.344; docs/stepping.md)."""
        if self.kind == "ds" and not self.symmetric:
            return 0.0
        return super().lean_sign(x)

    def reference_height(self, swing: tuple[float, float], step_length: float) -> float:
        """The sampled COM height: that of the posture nearest upright (COM over the support's
        middle, trunk upright) for this swing foot or step length, lowered by REST_DROP (for
        feet side by side: the standing models' 1.12 m)."""
        mid = self.home[0] + (step_length / 2 if self.kind == "ds" else 0.0)
        r, _ = self.posture(mid, None, swing, step_length)
        o = self.quantities(r=r, rd=np.zeros(self.n_joints), rdd=np.zeros(self.n_joints),
                            split=np.zeros(3), push=0.0)  # fmt: skip
        return float(o["com"][2]) - REST_DROP

    def _static(self, margin: float) -> tuple[ca.SX, dict, ca.SX, tuple[np.ndarray, np.ndarray]]:
        """A symbolic static posture: the joint angles ``r``, its quantities, the other ankle's
        ``(x, z)`` from the stance ankle's home, and the joints' bounds ``margin`` inside their
        ranges (locked joints at 0), for the posture NLPs."""
        nj = self.n_joints
        r, z = ca.SX.sym("r", nj), ca.SX.zeros(nj)
        o = self.quantities(r=r, rd=z, rdd=z, split=ca.DM.zeros(3), push=0.0)
        lbx, ubx = self.q_bounds()
        lbx, ubx = lbx[:nj] + margin, ubx[:nj] - margin
        for name in self.lock:
            lbx[self.index(name)] = ubx[self.index(name)] = 0.0
        return r, o, o["ankle_w"][[0, 2]] - ca.DM(self.ankle0), (lbx, ubx)

    def _posture_rows(
        self, r: ca.SX, o: dict, rel: ca.SX, target: tuple[float, float], on_ground: bool,
        coupling: bool,
    ) -> Constraints:  # fmt: skip
        """A static posture's rows (:meth:`_static`'s ``r, o, rel``): the other ankle at
        ``target``, its foot flat where ``on_ground``, and with ``coupling`` the torso-hip
        coupling where there is a torso (relaxed as on the path: the product is degenerate at
        0)."""
        c = Constraints()
        c.add("other ankle", rel - ca.DM(target), 0.0, 0.0)
        if on_ground:
            c.add("other foot flat", o["pin"][2], 0.0, 0.0)
        if coupling and self.has_torso:
            c.add("torso-hip coupling", self._coupling(r), -COUPLING_EPS, np.inf)
        return c

    def posture(
        self, x: float, y: float | None, swing: tuple[float, float], step_length: float,
        on_ground: bool | None = None, lean: float | None = None,
    ) -> tuple[np.ndarray, float]:  # fmt: skip
        """A static posture (joint angles) with its COM nearest ``(x, y)`` (``y`` None: x only),
        the other foot at ``swing`` from the stance ankle, or flat on the ground at
        ``step_length`` (``on_ground``; default: ``ds``), locked joints at 0: ``(r, miss m)``.
        With a ``lean`` sign (a guess's start posture) it keeps the initial rules too, the lean
        rule and the torso-hip coupling, and keeps the knees near START_KNEE."""
        nj = self.n_joints
        on_ground = self.kind == "ds" if on_ground is None else on_ground
        r, o, rel, (lbx, ubx) = self._static(margin=1e-3)
        target = (step_length, 0.0) if on_ground else swing
        c = self._posture_rows(r, o, rel, target, on_ground, coupling=lean is not None)
        nominal = np.zeros(nj)
        if lean is not None:  # a start posture: the initial rules, and the knees bent where
            # they can (with both straight a DS posture is a rigid triangle, its hips cannot
            # move to first order, and IPOPT stopped DARwIn's direct DS start there at v =
            # 0.0004 m/s)
            if lean:
                c.add("initial lean", lean * o["trunk"], 0.0, np.inf)
            knees = [k for k, n in enumerate(self.feet.names) if n.startswith("knee")]
            nominal[knees] = START_KNEE
        nominal = np.clip(nominal, lbx, ubx)
        f = 1e-2 * ca.sumsqr(r - nominal) + 1e-1 * o["trunk"] ** 2
        com = o["com"][[0, 2]] - ca.DM([x, 0.0 if y is None else y])
        # the closest posture in x, then (given a y) from it the COM where asked exactly, or
        # else the closest in (x, y): from the joints' zero a penalty on the miss stalled 6 mm
        # short of the human's DS middle at 0.55 m, and 13 cm short of its home COM x
        out = _static_nlp(r, 1e4 * com[0] ** 2 + f, c, (lbx, ubx), nominal)
        if y is not None:
            exact = _static_nlp(r, f, c, (lbx, ubx), out, exact=com)
            if exact is None:
                exact = _static_nlp(r, 1e4 * ca.sumsqr(com) + f, c, (lbx, ubx), out)
            out = exact
        com = np.array(self.quantities(r=out, rd=np.zeros(nj), rdd=np.zeros(nj),
                                       split=np.zeros(3), push=0.0)["com"]).ravel()  # fmt: skip
        return out, float(np.hypot(com[0] - x, 0.0 if y is None else com[2] - y))

    def largest_step(self) -> float:
        """m: the longest step the model can stand in with both feet flat on the ground (the
        other ankle that far ahead of the stance ankle, level with it), within the joint ranges
        alone: the ``ds`` and ``cb1`` problems have no solution at a longer ``step_length``.
        IPOPT on the problem's own kinematics from the home posture (the human's is the closed
        form 2 L sin 20 deg: both knees straight, the rear ankle at its 20 deg of dorsiflexion,
        L the hip-ankle length; docs/stepping.md)."""
        r, o, rel, (lbx, ubx) = self._static(margin=0.0)
        nlp = {"x": r, "f": -rel[0], "g": ca.vertcat(rel[1], o["pin"][2])}
        solver = ca.nlpsol("largest_step", "ipopt", nlp, QUIET)
        x0 = np.clip(np.zeros(self.n_joints), lbx + 1e-3, ubx - 1e-3)
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
        if not solver.stats()["success"]:
            raise RuntimeError(f"the largest step's NLP failed: {solver.stats()['return_status']}")
        return -float(sol["f"])

    def ds_reach(self, y: float, step_length: float) -> tuple[float, float]:
        """m: the COM x extent of the double-support states at COM height ``y``: the least and
        the greatest COM x of a posture with both feet flat ``step_length`` apart, within the
        joint ranges and the torso-hip coupling (the rules on a posture alone), by IPOPT from
        postures across the support. No DS state, whatever its velocity, lies outside it (the
        human at 0.55 m: 0.126 .. 0.496 m; docs/stepping.md)."""
        r, o, rel, (lbx, ubx) = self._static(margin=0.0)
        c = self._posture_rows(r, o, rel, (step_length, 0.0), on_ground=True, coupling=True)
        c.add("com height", o["com"][2] - y, 0.0, 0.0)
        g = c.stacked()
        heel, toe = self.feet.stance_sole
        starts = [self.posture(x, None, (0.0, 0.0), step_length, on_ground=True)[0]
                  for x in np.linspace(heel, toe + step_length, REACH_STARTS)]  # fmt: skip
        ends = []
        for sign in (-1.0, 1.0):
            solver = ca.nlpsol("ds_reach", "ipopt", {"x": r, "f": -sign * o["com"][0], "g": g},
                               QUIET)  # fmt: skip
            found = []  # the COM x of each converged posture
            for r0 in starts:
                sol = solver(x0=np.clip(r0, lbx, ubx), lbx=lbx, ubx=ubx, lbg=c.lb, ubg=c.ub)
                if solver.stats()["success"]:
                    found.append(-sign * float(sol["f"]))
            if not found:
                raise RuntimeError(f"no DS posture at COM height {y:.4f} m, step {step_length} m")
            ends.append(max(found) if sign > 0 else min(found))
        return ends[0], ends[1]

    def guess(
        self, x: float, y: float, times: np.ndarray, par: np.ndarray | None = None
    ) -> np.ndarray:
        """A static posture with the COM at ``(x, y)`` easing into a rest posture (``ss``,
        ``ds``) or into the stepped posture (``sub``, ``cb1``) by the touch-down."""
        par = self.parameters(x, y=y) if par is None else np.asarray(par, dtype=float)
        swing, sl = (par[3], par[4]), par[5]
        start, _ = self.posture(x, y, swing, sl, lean=par[2])
        if self.kind in ("ss", "ds"):
            end, T, t_end = self.posture(self._rest_x(sl), y, swing, sl)[0], self.fixed_horizon, 0.5
        else:
            end = self.posture(self.home[0] + sl / 2, None, swing, sl, on_ground=True)[0]
            T, t_end = 1.0, TOUCHDOWN if self.kind == "cb1" else 1.0
        u = np.clip(np.asarray(times) / t_end, 0.0, 1.0)
        shape = u**3 * (10 - 15 * u + 6 * u**2)
        dshape = 30 * u**2 * (1 - u) ** 2 / t_end
        ddshape = 60 * u * (1 - u) * (1 - 2 * u) / t_end**2
        d = end - start
        qs = start + np.outer(shape, d)
        extra = ([0.5, 0.0, 0.25] if self.double else []) + [T, sl]  # half the load, mid-sole
        n = len(times)
        qs = np.hstack([qs, np.tile(extra, (n, 1))])
        vs = np.hstack([np.outer(dshape, d), np.zeros((n, len(extra)))])
        acc = np.hstack([np.outer(ddshape, d), np.zeros((n, len(extra)))])
        return np.hstack([qs, vs, acc]).ravel()

    def _rest_x(self, step_length: float) -> float:
        return self.home[0] + (step_length / 2 if self.double else 0.0)

    def home_x(self) -> float:
        return float(self.home[0])


def _static_nlp(
    r: ca.SX, f: ca.SX, c: Constraints, bounds: tuple[np.ndarray, np.ndarray], x0: np.ndarray,
    exact: ca.SX | None = None,
) -> np.ndarray | None:  # fmt: skip
    """IPOPT on a static-posture NLP (objective ``f``, rows ``c``, joint ``bounds``) from ``x0``:
    its solution; with ``exact`` rows held at 0 too, None where IPOPT fails."""
    g, lbg, ubg = c.stacked(), list(c.lb), list(c.ub)
    if exact is not None:
        g = ca.vertcat(g, exact)
        lbg, ubg = lbg + [0.0] * exact.shape[0], ubg + [0.0] * exact.shape[0]
    solver = ca.nlpsol("step_posture", "ipopt", {"x": r, "f": f, "g": g}, QUIET)
    sol = solver(x0=np.clip(x0, *bounds), lbx=bounds[0], ubx=bounds[1], lbg=lbg, ubg=ubg)
    if exact is not None and not solver.stats()["success"]:
        return None
    return np.array(sol["x"]).ravel()
