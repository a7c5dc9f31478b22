"""Replay of the push-protocol boundary in MuJoCo: is the labeler's J* reachable in the env?

For a boundary point (lean x~, direction, J*) and a fraction f, the model's benchmark env is
reset exactly as ``bobgym evaluate`` resets it (the canonical lean at rest, a pulse of impulse
f J* on the boundary's body from t = 0), and driven by the re-plan-and-track machinery of
:mod:`bobgym.evaluation.replay`:

1. **Plan.** A recovery from that state under the known pulse
   (:meth:`~bobgym.labelers.state.StateLabeler.recover`, the env contact profile, warm-started
   from the J* optimum): first without margins (none there: the replay fails, "no plan"), then
   with the most robust of :data:`~bobgym.evaluation.replay.MARGINS` that still plans.
2. **Track.** :class:`~bobgym.evaluation.tracking.StanceTracker` every physics step, told the
   pulse's force, while the env applies the pulse through its own ``push_force``; the env's
   ``measure`` and ``termination`` judge the state at the end of every control step (as in an
   episode), and upright rest at the end is :class:`bobgym.envs.rest.RestRule`'s.

At f = 0.95 a replay shows J* reachable; at f = 1.05 a recovered replay would mean the labeler's
J* is only a local optimum.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from bobgym import catalogue
from bobgym.envs.rest import RestRule, RestTracker
from bobgym.evaluation.replay import HOLD_S, MARGINS, PRELOAD, SUBSTEPS, reference
from bobgym.evaluation.tracking import StanceTracker
from bobgym.labelers.model.stance import ROOT
from bobgym.labelers.ocp.transcription import spline
from bobgym.labelers.push_boundary import PushBoundary, PushPoint
from bobgym.labelers.state import Pulse, StateLabeler
from bobgym.parallel import check_workers, map_tasks

PLAN_MAX_ITER = 300  # IPOPT iterations of a plan (warm-started; a failing one stops early)


def margin_planners(model: str, profile: str, body: str, **kwargs) -> list[StateLabeler]:
    """One recovery planner per robustness margin of :data:`MARGINS` (most robust first, the
    plain problem last), each at :data:`PLAN_MAX_ITER`; ``kwargs`` go to every
    :class:`StateLabeler` (``torque_model``, ``max_solve_s``)."""
    planners = [StateLabeler(model, profile, body=body, margins=m, **kwargs) for m in MARGINS]
    for planner in planners:
        planner.options["max_iter"] = PLAN_MAX_ITER
    return planners


def plan_recovery(planners: list[StateLabeler], qpos, qvel, pulse, w0=None):
    """``(planner, result)`` of the most robust plan from the state: the plain problem first
    (from ``w0``; where it has no recovery no margin has one), then each margin, most robust
    first, warm-started from the plain plan; ``(None, plain result)`` where none plans."""
    plain = planners[-1].recover(qpos, qvel, pulse, w0=w0)
    if plain.status != "ok":
        return None, plain
    for planner in planners[:-1]:
        res = planner.recover(qpos, qvel, pulse, w0=plain.w)
        if res.status == "ok":
            return planner, res
    return planners[-1], plain


def stance_reference(planner: StateLabeler, duration: float, w) -> tuple[np.ndarray, list]:
    """A recovery's decision vector ``w`` (its pulse ``duration`` s) as the tracker's reference:
    sample times and the stance coordinates' ``(r, rd, rdd)`` there."""
    tr = planner.transcription("scale", duration)
    t_ref, *ref = spline(tr.t, w, tr.problem.nv, SUBSTEPS)
    return t_ref, [a[:, : tr.problem.nb] for a in ref]


@dataclass(frozen=True)
class PushOutcome:
    """One replay: ``reason`` None when it recovered; ``margins`` of the plan tracked."""

    x: float
    direction: int
    fraction: float
    impulse: float  # N s
    reason: str | None
    margins: tuple[float, float, float] | None
    post_state: tuple[np.ndarray, np.ndarray] | None = None  # (qpos, qvel) at the pulse's end

    @property
    def recovered(self) -> bool:
        return self.reason is None


class PushReplayer:
    """Plans and tracks the protocol's recoveries of one whole-body model in its env."""

    def __init__(
        self,
        boundary: PushBoundary,
        trajectories: dict | None = None,
        torque_model: str | None = None,
    ) -> None:
        """``trajectories``: the boundary's optimal decision vectors by (x~, direction)
        (:func:`~bobgym.labelers.push_boundary.load_push_trajectories`), the plans' warm
        starts."""
        model = boundary.model
        if catalogue.model(model).family != catalogue.WHOLE_BODY:
            raise ValueError(f"push replay needs a whole-body model, not {model!r}")
        kwargs = {"torque_model": torque_model} if torque_model else {}
        self.boundary = boundary
        self.trajectories = trajectories or {}
        self.env = gym.make(
            f"bobgym:{catalogue.benchmark_env(model)}",
            reset_noise_scale=0.0,
            random_pushes=False,
            push_body=boundary.body,
            **kwargs,
        )
        self.sim = self.env.unwrapped
        self.planners = margin_planners(model, boundary.profile, boundary.body, **kwargs)
        self.tracker = StanceTracker(self.planners[-1].base, self.sim.model)
        self._root_z = int(self.sim.model.joint(ROOT[1]).qposadr[0])

    def replay(self, point: PushPoint, fraction: float) -> PushOutcome:
        """Replay ``point`` at ``fraction`` of its J*."""
        b = self.boundary
        impulse = fraction * point.impulse
        force = impulse / b.duration
        sim, m, d = self.sim, self.sim.model, self.sim.data
        push = {"magnitude": force, "direction": point.direction, "duration": b.duration,
                "onset": 0.0}  # fmt: skip
        sim.reset(seed=0, options={"joints": {b.lean_joint: point.lean}, "push": push})
        qpos, qvel = d.qpos.copy(), d.qvel.copy()

        post: list = []

        def outcome(reason: str | None, margins=None) -> PushOutcome:
            state = post[0] if post else None
            return PushOutcome(point.x, point.direction, fraction, impulse, reason, margins, state)

        pulse = Pulse(point.direction * force, b.duration, b.body)
        w0 = self.trajectories.get((round(point.x, 4), point.direction))
        w0 = None if w0 is None else np.asarray(w0)
        planner, res = plan_recovery(self.planners, qpos, qvel, pulse, w0)
        margins = None if planner is None else planner.margins
        if planner is None and w0 is None:
            return outcome(f"no plan at any margin ({res.status})")
        if planner is None:  # the state at the pulse's end along the J* optimum (cross-check)
            t_ref, ref = stance_reference(self.planners[-1], b.duration, w0)
            steps = int(round(b.duration / m.opt.timestep))
        else:
            t_ref, ref = stance_reference(planner, b.duration, res.w)
            steps = int(round((t_ref[-1] + HOLD_S) / m.opt.timestep))
        d.qpos[self._root_z] -= PRELOAD
        mujoco.mj_forward(m, d)
        dt = m.opt.timestep
        rest = RestTracker(RestRule(), dt, sim.measure()["com"][1])
        pulse_steps = int(round(b.duration / dt))
        for k in range(steps):
            t = k * dt
            f = sim.push_force(t)
            d.ctrl[:] = self.tracker.control(d, reference(t_ref, ref, t), f)
            d.xfrc_applied[sim._push_body, 0] = f
            mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)
            if k + 1 == pulse_steps:
                post.append((d.qpos.copy(), d.qvel.copy()))
            state = sim.measure()
            # the env judges its state once per control step (frame_skip physics steps): a
            # one-step contact chatter between two is no stance change to it either
            judged = (k + 1) % sim.frame_skip == 0
            termination = sim.termination(state) if judged else None
            if planner is None and (post or termination is not None):
                during = f"; along the J* optimum: {termination}" if termination else ""
                return outcome(f"no plan at any margin ({res.status}){during}")
            if termination is not None:
                return outcome(f"{termination} at t={(k + 1) * dt:.3f}", margins)
            rest.update(state["com"], state["com_vel"])
        if not rest.at_rest:
            return outcome(
                f"not in upright rest: COM speed {rest.speed:.3f} m/s, height "
                f"{rest.height / rest.z0:.2f} of its start",
                margins,
            )
        return outcome(None, margins)


def _job(replayer: PushReplayer, job: tuple[PushPoint, float]) -> PushOutcome:
    return replayer.replay(*job)


def replay_boundary(
    boundary: PushBoundary,
    trajectories: dict | None = None,
    fractions: tuple[float, ...] = (0.95, 1.05),
    workers: int = 1,
) -> dict:
    """Replay every solved point of ``boundary`` at each fraction of its J*; a JSON summary."""
    check_workers(workers)
    points = [p for p in boundary.points if p.impulse is not None and p.impulse > 0]
    jobs = [(p, f) for f in fractions for p in points]
    outcomes = map_tasks(_job, jobs, workers, PushReplayer, (boundary, trajectories))
    out = {"model": boundary.model, "profile": boundary.profile, "points": len(points)}
    for f in fractions:
        mine = [o for o in outcomes if o.fraction == f]
        out[f"{f:g}"] = {
            "recovered": sum(o.recovered for o in mine),
            "recovered_fraction": sum(o.recovered for o in mine) / len(mine) if mine else None,
            "planned": sum(o.margins is not None for o in mine),
            "outcomes": [
                {"x": o.x, "direction": o.direction, "impulse_Ns": o.impulse, "reason": o.reason}
                for o in mine
            ],
        }
    return out
