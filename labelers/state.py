"""Ground truth for a given state of an env's model (issue 15): a recovery from it, its margin
along its own velocity ray, and the push-protocol boundary's points.

A state is MuJoCo's ``(qpos, qvel)`` of the model (as an env's ``data`` holds it), with the
contact mode it is in, and optionally a known pulse still to act on it (a force on a named body
for the first ``duration`` s). :class:`StateLabeler` turns it into the stance coordinates of the
model's problem under a contact profile (``env`` by default: the rules the env itself applies),
refusing a state that is not on the stance, and solves :class:`~bobgym.labelers.ocp.from_state.
StateProblem` NLPs (one compiled transcription per value kind and pulse length, reused):

* :meth:`StateLabeler.recover`: is there a recovery to upright rest without a stance change?
  (``ok``; any other status is the solver's, never a label);
* :meth:`StateLabeler.margin`: the interval ``[s_min, s_max]`` of velocity scales ``s`` for which
  ``(q, s qd)`` recovers (two solves, the second warm-started from the first); balanced iff
  ``s_min <= 1 <= s_max``. A state at rest is balanced iff it recovers as it is;
* :meth:`StateLabeler.push_point`: the largest impulse J* of a pulse from t = 0 on a state at rest;
* :meth:`StateLabeler.motion`: a solve's optimal motion, to draw and judge (stick figures).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from bobgym import catalogue
from bobgym.labelers.bob import bob_model, transcription_options
from bobgym.labelers.ocp import ipopt_options
from bobgym.labelers.ocp.from_state import UPRIGHT_MARGIN, StateProblem, check_trunk_pitch
from bobgym.labelers.ocp.lip_problem import LipProblem
from bobgym.labelers.ocp.transcription import (
    POLISH,
    PointResult,
    Transcription,
)
from bobgym.labelers.ocp.wholebody import WholeBodyProblem
from bobgym.labelers.trajectory import Recovery, motion
from bobgym.models import load_model
from bobgym.models.posture import ROOT_JOINTS, foot_angles, pitch_coefficients
from bobgym.models.stance import FALL_HEIGHTS
from bobgym.models.stance import profile as contact_profile
from bobgym.models.strength import DEFAULT_TORQUE_MODEL

FINAL = ("ok", "infeasible", "max_time")  # solve outcomes that are not retried
STANCE_TOL = 5e-3  # m: the given foot may sit this far from where the stance law puts it
STANCE_RATE_TOL = 0.05  # m/s: and move this fast against it (soft contacts creep)
# rad beyond a joint range still accepted (and clipped): MuJoCo's joint limits are soft, and a
# joint pressed into its stop sits a few mrad past it (the flat baseline's knee: 2.8 mrad)
RANGE_TOL = 0.01
# An optimum that fails the re-check between knots (the COP at a foot edge, mostly) is polished
# (POLISH): a recovery from POLISH times its impulse (a ray's end: 1 % of its scale inwards),
# whose impulse or scale is then the label
# m: a replay's plan (any margin) ends this far above the rest rule's least COM height: the
# tracked posture settles a few mm off the plan's, and the optimum rides the rule's edge
REPLAY_UPRIGHT_MARGIN = 0.01
DEFAULT_PROFILE = "env"
#: the transcription of a state problem, over the BoB's (``bobgym.labelers.bob.TRANSCRIPTION``):
#: the whole body on 60 intervals (40 leave the segmented foot's roll from ball to heel between
#: knots, where the re-check finds the COP 30 tolerances out) and up to 2000 iterations (the
#: segmented forward push from home converges in 1642 cold, measured)
STATE_TRANSCRIPTION = {catalogue.WHOLE_BODY: {"n_intervals": 60, "max_iter": 2000}}


@dataclass(frozen=True)
class Pulse:
    """A known horizontal force ``force`` (N, + forward) on ``body`` for the first ``duration`` s
    of the recovery."""

    force: float
    duration: float
    body: str = "trunk"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.force) and math.isfinite(self.duration)):
            raise ValueError(f"pulse force and duration must be finite, got {self}")
        if self.duration < 0:
            raise ValueError(f"pulse duration must be >= 0 s, got {self.duration}")


@dataclass(frozen=True)
class Margin:
    """The recovery margin of a state along its velocity ray (module docstring).

    ``s_min``/``s_max`` are None where that solve did not succeed (its ``status`` says why);
    ``com_velocity`` is the state's COM x-velocity (m/s), so the ends in COM-velocity units are
    ``s com_velocity``. ``balanced`` is None when a needed solve failed.
    """

    s_min: float | None
    s_max: float | None
    status_min: str
    status_max: str
    com_velocity: float
    at_rest: bool
    solve_s: float

    @property
    def balanced(self) -> bool | None:
        if self.at_rest:
            return {"ok": True, "infeasible": False}.get(self.status_max)
        if self.status_max == "infeasible" or self.status_min == "infeasible":
            return False  # no scale on that side recovers, 1 included
        if self.s_min is None or self.s_max is None:
            return None
        return self.s_min <= 1.0 <= self.s_max

    @property
    def margin(self) -> float | None:
        """Distance of s = 1 to the nearer end (negative outside), in scale units."""
        if self.s_min is None or self.s_max is None:
            return None
        return min(1.0 - self.s_min, self.s_max - 1.0)

    @property
    def velocity_margin(self) -> float | None:
        """:attr:`margin` in COM-velocity units (m/s)."""
        m = self.margin
        return None if m is None else m * abs(self.com_velocity)


@dataclass(frozen=True)
class RayResults:
    """The two solves of a ray margin (:meth:`StateLabeler.ray`)."""

    lo: PointResult
    hi: PointResult


class StateLabeler:
    """Labels states of one model (module docstring)."""

    def __init__(
        self,
        model: str,
        profile: str = DEFAULT_PROFILE,
        torque_model: str = DEFAULT_TORQUE_MODEL,
        body: str | None = None,
        margins: tuple[float, float, float] = (0.0, 0.0, 0.0),
        max_solve_s: float | None = None,
        trunk_pitch: float | None = None,
    ) -> None:
        """``margins``: robustness margins of a replay's plans (COP m, normal force and friction
        as fractions of m g, :class:`~bobgym.labelers.ocp.wholebody.WholeBodyProblem`); none
        for ground truth. ``max_solve_s``: IPOPT's CPU-time budget per solve (None: none); a
        solve that spends it ends ``max_time`` and is not retried (a failure, never a label).
        ``trunk_pitch``: a bound on the trunk's world pitch (rad, either way; None: none, as the
        envs, :class:`~bobgym.labelers.ocp.from_state.StateProblem`)."""
        spec = bob_model(model)
        self.name, self.family, self.margins = model, spec.family, tuple(margins)
        self.trunk_pitch = check_trunk_pitch(trunk_pitch, self.family == catalogue.WHOLE_BODY)
        self.mjmodel = load_model(model)
        self.profile_name = contact_profile(profile).name
        self.body = body or ("com" if self.family == catalogue.LIP else "trunk")
        if mujoco.mj_name2id(self.mjmodel, mujoco.mjtObj.mjOBJ_BODY, self.body) < 0:
            raise ValueError(f"unknown body {self.body!r} for the pulse on model {model!r}")
        if self.family == catalogue.LIP:
            self.base = LipProblem(self.mjmodel)
        else:
            cop, fz, mu = margins
            self.base = WholeBodyProblem(
                self.mjmodel, cop, fz, mu, torque_model, impulse_body=self.body, profile=profile
            )
        self.profile = getattr(self.base, "profile", contact_profile(profile))
        self.options = ipopt_options.with_cpu_budget(
            {**transcription_options(model), **STATE_TRANSCRIPTION.get(self.family, {})},
            max_solve_s,
        )
        self._transcriptions: dict[tuple[str, float], Transcription] = {}

    # ------------------------------------------------------------------ states
    def stance_state(
        self, qpos: np.ndarray, qvel: np.ndarray, mode: int | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The stance coordinates ``(r, rd)`` of a MuJoCo state, or a one-line ValueError: wrong
        size, not finite, a contact mode outside the profile's, a joint out of range, or a foot
        that is not where (or moving as) the stance law puts it."""
        m = self.mjmodel
        qpos, qvel = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
        if qpos.shape != (m.nq,) or qvel.shape != (m.nv,):
            raise ValueError(
                f"a {self.name} state needs qpos of {m.nq} and qvel of {m.nv} values, got "
                f"{qpos.shape} and {qvel.shape}"
            )
        if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
            raise ValueError("the state has non-finite values")
        if mode is not None and mode not in self.profile.modes:
            raise ValueError(
                f"the state is outside the stance: contact mode {mode} not in {self.profile.modes}"
            )
        if self.family == catalogue.LIP:
            return qpos.copy(), qvel.copy()
        st = self.base.stance
        if mode is None:
            verdict = self.verdict(qpos)
            if verdict is not None:
                raise ValueError(f"the state is outside the stance: {verdict}")
        r = st.reduce(qpos)
        rd = qvel[st.joint_dofs].copy()
        if st.rocking:
            rd = np.insert(rd, 0, -float(pitch_coefficients(m, "foot") @ qvel))
        lo, hi = self.base.q_bounds()
        beyond = np.maximum(lo - r, r - hi)
        if np.any(beyond > RANGE_TOL):
            k = int(np.argmax(beyond))
            raise ValueError(
                f"the state is outside the stance: {self.base.coordinate_names[k]} = {r[k]:.4f} "
                f"is beyond its range [{lo[k]:.4f}, {hi[k]:.4f}]"
            )
        r = np.clip(r, lo, hi)
        q_law, qd_law, _ = st.full(r, rd)
        root = [int(m.joint(n).qposadr[0]) for n in ROOT_JOINTS[:2]]
        offset = np.abs(qpos[root] - q_law[root]).max()
        drift = np.abs(qvel[root] - qd_law[root]).max()
        if offset > STANCE_TOL or drift > STANCE_RATE_TOL:
            raise ValueError(
                f"the state is outside the stance: the foot is {offset * 1e3:.1f} mm from and "
                f"moves {drift:.3f} m/s against its rolling contact (tolerances "
                f"{STANCE_TOL * 1e3:.0f} mm, {STANCE_RATE_TOL} m/s)"
            )
        return r, rd

    def verdict(self, qpos: np.ndarray) -> str | None:
        """The stance rule (:meth:`bobgym.models.stance.ContactProfile.verdict`) on a posture:
        its contact mode from the foot and toe angles of the rigid model (at rest, the ground
        carries the weight without friction)."""
        data = mujoco.MjData(self.mjmodel)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(self.mjmodel, data)
        toe_link = bool(getattr(self.base, "segmented", False))
        mode = self.profile.mode(*foot_angles(self.mjmodel, data), toe_link=toe_link)
        return self.profile.verdict(mode, 1.0, 0.0, self.base.foot.mu)

    # ------------------------------------------------------------------ solves
    def transcription(self, value: str, pulse_s: float) -> Transcription:
        """The (cached) transcription of a :class:`StateProblem` with a pulse of ``pulse_s``."""
        key = (value, round(pulse_s, 6))
        if key not in self._transcriptions:
            fall = FALL_HEIGHTS[self.family] if self.family == catalogue.WHOLE_BODY else None
            upright = REPLAY_UPRIGHT_MARGIN if any(self.margins) else UPRIGHT_MARGIN
            problem = StateProblem(self.base, value, pulse_s, fall, upright, self.trunk_pitch)
            pulse = pulse_s if pulse_s > 0 else None
            self._transcriptions[key] = Transcription(problem, pulse=pulse, **self.options)
        return self._transcriptions[key]

    def check_pulse(self, pulse: Pulse | None) -> Pulse | None:
        """The pulse a solve uses (None: none), or a one-line ValueError for this labeler."""
        if pulse is None or pulse.duration == 0:
            return None
        if pulse.body != self.body:
            raise ValueError(f"this labeler's pulse acts on {self.body!r}, not {pulse.body!r}")
        if pulse.duration >= self.base.horizon / 2:
            raise ValueError(f"a pulse must end before {self.base.horizon / 2} s")
        return pulse

    def _solve(
        self,
        tr: Transcription,
        r0: np.ndarray,
        rd0: np.ndarray,
        sign: float,
        scale: tuple[float, float],
        force: tuple[float, float],
        w0: np.ndarray | None,
        multipliers=None,
        monotone: bool = False,
    ) -> PointResult:
        """One solve from ``(r0, rd0)`` with the constants within ``scale`` and ``force``,
        cold from :meth:`StateProblem.state_guess` unless ``w0``; a failure other than
        infeasibility is retried once, warm from where it stopped with the monotone barrier.

        Unlike the BoB's, a cold start has no first stage with the segmented foot held flat:
        the given state fixes knot 0, and from a flat foot at rest that stage (held within the
        toe's range margin) was no faster than one stage (docs/ground_truth.md)."""
        prob: StateProblem = tr.problem
        nb, nv = prob.nb, prob.nv
        com = tr.com(np.append(r0, [1.0, 0.0]), np.append(rd0, [0.0, 0.0]))
        lo, hi = np.full(3 * nv, -np.inf), np.full(3 * nv, np.inf)
        lo[:nb] = hi[:nb] = r0
        (lo[nb], hi[nb]), (lo[nb + 1], hi[nb + 1]) = scale, force
        if w0 is None:
            s0 = float(np.clip(1.0, *scale))
            f0 = float(np.clip(0.0, *force)) if np.isfinite(force).any() else 0.0
            w0 = prob.state_guess(r0, s0 * rd0, tr.t, s0, f0)
        par = np.append(rd0, com[1])
        knot0 = (lo, hi)
        res = tr.solve_state(par, sign, knot0, w0, multipliers, monotone)
        if res.status in FINAL:
            return res
        return tr.solve_state(par, sign, knot0, res.w, res.multipliers, monotone=True).after(res)

    def recover(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        pulse: Pulse | None = None,
        mode: int | None = None,
        w0: np.ndarray | None = None,
    ) -> PointResult:
        """A recovery to upright rest from the state (under ``pulse``), if the solver finds one
        (``status`` ok); ``value`` is 1 (the state's own velocity scale)."""
        r0, rd0 = self.stance_state(qpos, qvel, mode)
        pulse = self.check_pulse(pulse)
        tr = self.transcription("scale", pulse.duration if pulse else 0.0)
        f = pulse.force if pulse else 0.0
        return self._solve(tr, r0, rd0, 0.0, (1.0, 1.0), (f, f), w0)

    def margin(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        pulse: Pulse | None = None,
        mode: int | None = None,
        warm: RayResults | None = None,
    ) -> Margin:
        """The state's margin along its velocity ray (module docstring); ``warm``: the solves of a
        neighbouring state (:meth:`ray`) to start from."""
        return self.ray(qpos, qvel, pulse, mode, warm)[0]

    def ray(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        pulse: Pulse | None = None,
        mode: int | None = None,
        warm: RayResults | None = None,
    ) -> tuple[Margin, RayResults | None]:
        """:meth:`margin` and its two solves (None for a state at rest), which warm-start the
        next state of a chain of neighbours (a rollout); a warm solve that fails other than
        infeasible is solved again cold."""
        r0, rd0 = self.stance_state(qpos, qvel, mode)
        pulse = self.check_pulse(pulse)
        f = pulse.force if pulse else 0.0
        tr = self.transcription("scale", pulse.duration if pulse else 0.0)
        v_com = float(tr.com(np.append(r0, [1.0, f]), np.append(rd0, [0.0, 0.0]))[2])
        if not np.any(rd0):
            res = self._solve(tr, r0, rd0, 0.0, (1.0, 1.0), (f, f), None)
            s = 1.0 if res.status == "ok" else None
            return Margin(s, s, res.status, res.status, 0.0, True, res.solve_s), None
        free = (-np.inf, np.inf)

        def solve(sign: float, start: PointResult | None) -> PointResult:
            if start is None or start.status != "ok":
                res = self._solve(tr, r0, rd0, sign, free, (f, f), None)
            else:
                res = self._solve(tr, r0, rd0, sign, free, (f, f), start.w, start.multipliers)
                if res.status not in FINAL:
                    res = self._solve(tr, r0, rd0, sign, free, (f, f), None).after(res)
            if res.status != "failed_check":
                return res
            s = res.objective_velocity - sign * (1.0 - POLISH) * abs(res.objective_velocity)
            return self._polish(tr, r0, rd0, res, (s, s), (f, f))

        hi = solve(1.0, warm.hi if warm else None)
        lo = solve(-1.0, warm.lo if warm and warm.lo.status == "ok" else hi)
        margin = Margin(
            lo.value, hi.value, lo.status, hi.status, v_com, False, hi.solve_s + lo.solve_s
        )
        return margin, RayResults(lo, hi)

    def push_point(
        self,
        qpos: np.ndarray,
        direction: int,
        duration: float,
        warm: PointResult | None = None,
    ) -> PointResult:
        """The largest impulse (N s, signed with ``direction`` +1 forward or -1 backward) of a
        pulse of ``duration`` s on the labeler's body from t = 0, from the posture ``qpos`` at
        rest, after which a recovery exists; warm-started from a neighbour's result."""
        if direction not in (1, -1):
            raise ValueError(f"direction must be +1 or -1, got {direction}")
        if not 0 < duration < self.base.horizon / 2:
            raise ValueError(f"pulse duration must be in (0, {self.base.horizon / 2}) s")
        r0, rd0 = self.stance_state(qpos, np.zeros(self.mjmodel.nv))
        tr = self.transcription("impulse", duration)
        force = (0.0, np.inf) if direction > 0 else (-np.inf, 0.0)
        w0 = warm.w if warm is not None else None
        lam = warm.multipliers if warm is not None else None
        res = self._solve(tr, r0, rd0, float(direction), (1.0, 1.0), force, w0, lam)
        if res.status not in FINAL and warm is not None:
            res = self._solve(tr, r0, rd0, float(direction), (1.0, 1.0), force, None).after(res)
        if res.status == "failed_check":
            f = POLISH * res.objective_velocity / duration
            res = self._polish(tr, r0, rd0, res, (1.0, 1.0), (f, f))
        return res

    def motion(self, res: PointResult, direction: str) -> Recovery:
        """The optimal motion of an ``ok`` solve of a state without a pulse (a :meth:`ray` end,
        ``direction`` ``max`` or ``min``; :meth:`recover`'s: either), on the re-check grid: stick
        figures, COM and COP (:func:`bobgym.labelers.trajectory.motion`)."""
        if self.family != catalogue.WHOLE_BODY:
            raise ValueError(f"{self.name}: motions are drawn for whole-body models only")
        if res.status != "ok":
            raise ValueError(f"a motion needs an ok solve, got {res.status!r}")
        tr = self.transcription("scale", 0.0)
        t, q, qd, qdd = tr.spline(res.w, tr.substeps)
        nb = tr.problem.nb
        row = {"model": self.name, "x": 0.0, "direction": direction, "value": 0.0}
        rec = motion(self.base, row, t, q[:, :nb], qd[:, :nb], qdd[:, :nb])
        return replace(rec, x=float(rec.com[0, 0]), value=float(rec.com_vel[0, 0]))

    def _polish(self, tr, r0, rd0, res: PointResult, scale, force) -> PointResult:
        """An optimum ``res`` that failed the re-check, polished (POLISH): a recovery with the
        scale and force fixed a little inside it, smoothness alone, warm from it."""
        return self._solve(tr, r0, rd0, 0.0, scale, force, res.w).after(res)
