"""The expert: the labeler's optimal recovery, planned on a push and tracked at the env's rate.

An agent like any other (``action = expert(obs)``; :class:`ExpertAgent` is built from the env,
``bobgym evaluate --agent expert``), but privileged: it reads the env's MuJoCo state and its
known pulses, and it is slow (a plan takes seconds). When a pulse starts, or when the body
drifts off its plan by more than :data:`DRIFT` (at most every :data:`REPLAN_AFTER_S`, at most
:data:`MAX_PLANS` times an episode), it plans a recovery to upright rest from the
current state (:meth:`~bobgym.labelers.state.StateLabeler.recover`: the env contact profile and
torque model, the pulse's remaining force), first without margins, then with the most robust of
the replay's margins that still plans (:func:`~bobgym.evaluation.push_replay.plan_recovery`);
between plans it tracks with :class:`~bobgym.evaluation.tracking.StanceTracker`. Each plan
starts IPOPT from the nearest earlier solve of its kind (:class:`WarmStarts`: the push
boundary's J* optima and the episode's own plans), cold where that fails. Without a
plan (none yet, or the labeler found no recovery) it acts as the env's baseline controller, so
that it fails as gracefully as the baseline does.

The env holds an action for ``frame_skip`` physics steps (10 ms), where the tracker was built to
act every step (2 ms), and holding its torque tips the foot at the pulse's end. The expert
therefore looks ahead in a copy of the physics: it runs the tracker every physics step of the
coming control step (the motion the tracker would make), then takes the one constant torque
whose own control step ends nearest that motion's end state (least squares on a
finite-difference linearisation, in the mass metric, within the tracker's torque limits): a
shooting step on MuJoCo itself, so the held torque is judged by the env's own physics.
"""

from __future__ import annotations

import time
from pathlib import Path

import mujoco
import numpy as np

from bobgym import catalogue
from bobgym.evaluation.push_replay import margin_planners, plan_recovery, stance_reference
from bobgym.evaluation.replay import reference
from bobgym.evaluation.tracking import StanceTracker
from bobgym.labelers.state import DEFAULT_PROFILE, Pulse, StateLabeler

# IPOPT CPU seconds of one solve, per model: a plan that needs more is no plan (flat plans take
# 2-10 s; segmented ones 6-14 s warm and 22-30 s cold, docs/training.md)
PLAN_MAX_S = {"flat": 10.0, "segmented": 40.0}
DRIFT = 0.15  # max |r - r*| + 0.1 s max |rd - rd*| (stance coordinates) that asks for a re-plan
REPLAN_AFTER_S = 0.2  # s of env time between re-plans on drift
MAX_PLANS = 6  # per episode: a state that keeps drifting is tracked along its last plan
FD_EPS = 1e-3  # torque step of the finite-difference linearisation, per N m of strength
IMPULSE_SCALE = 1000.0  # N s: an impulse 10 N s apart weighs as 0.01 rad (the posture first)


class WarmStarts:
    """Decision vectors of earlier solves to start a plan from: fixed ones (the push boundary's
    J* optima) and the episode's own plans (:meth:`forget` drops those). :meth:`nearest` picks,
    among those of the same pulse duration and force direction, the one whose start is nearest:
    DRIFT's metric on the stance state plus the impulse difference over :data:`IMPULSE_SCALE`."""

    def __init__(self) -> None:
        self._fixed: list[tuple] = []
        self._own: list[tuple] = []

    def add(self, pulse_s: float, force: float, r0, rd0, w, fixed: bool = False) -> None:
        entry = (round(pulse_s, 6), np.sign(force), force * pulse_s, np.array(r0, dtype=float),
                 np.array(rd0, dtype=float), np.asarray(w, dtype=float))  # fmt: skip
        (self._fixed if fixed else self._own).append(entry)

    def __len__(self) -> int:
        return len(self._fixed) + len(self._own)

    def forget(self) -> None:
        """Drop the plans added without ``fixed``."""
        self._own.clear()

    def nearest(self, pulse_s: float, force: float, r0, rd0, size: int) -> np.ndarray | None:
        """The nearest entry's decision vector (of ``size`` values), or None if none fits."""
        key, sign, impulse = round(pulse_s, 6), np.sign(force), force * pulse_s
        best, best_d = None, np.inf
        for k, s, j, r, rd, w in (*self._fixed, *self._own):
            if k != key or s != sign or len(w) != size:
                continue
            d = (
                np.max(np.abs(r - r0))
                + 0.1 * np.max(np.abs(rd - rd0))
                + abs(j - impulse) / IMPULSE_SCALE
            )
            if d < best_d:
                best, best_d = w, d
        return best

    @classmethod
    def from_boundary(cls, path: Path, planner: StateLabeler) -> WarmStarts:
        """The J* optima of the push-protocol boundary at ``path`` (its ``.traj.parquet``), each
        at the stance state of its lean at rest."""
        from bobgym.labelers.push_boundary import load_push_boundary, load_push_trajectories
        from bobgym.models.posture import stand

        boundary = load_push_boundary(path, planner.name)
        if boundary.body != planner.body:
            raise ValueError(f"{path}: pulses on {boundary.body!r}, the env's on {planner.body!r}")
        trajectories = load_push_trajectories(path, planner.name)
        out, data = cls(), mujoco.MjData(planner.mjmodel)
        zero = np.zeros(planner.mjmodel.nv)
        for p in boundary.points:
            w = trajectories.get((round(p.x, 4), p.direction))
            if p.impulse is None or w is None:
                continue
            stand(planner.mjmodel, data, {boundary.lean_joint: p.lean})
            r0, rd0 = planner.stance_state(data.qpos.copy(), zero)
            force = p.direction * p.impulse / boundary.duration
            out.add(boundary.duration, force, r0, rd0, w, fixed=True)
        return out


class ExpertAgent:
    """The expert of one whole-body standing env (module docstring); ``push``: the
    push-protocol boundary (a dataset path) whose J* optima start its plans."""

    def __init__(self, env, push: Path | str | None = None) -> None:
        sim = env.unwrapped
        self.sim, self.name = sim, sim.MODEL
        if catalogue.model(self.name).family != catalogue.WHOLE_BODY:
            raise ValueError(f"the expert needs a whole-body model, not {self.name!r}")
        self.body = sim.model.body(sim._push_body).name
        self.planners = margin_planners(self.name, DEFAULT_PROFILE, self.body,
                                        torque_model=sim._torque_model,
                                        max_solve_s=PLAN_MAX_S[self.name])  # fmt: skip
        self.warm = (WarmStarts.from_boundary(Path(push), self.planners[-1])
                     if push is not None else WarmStarts())  # fmt: skip
        self.tracker = StanceTracker(self.planners[-1].base, sim.model)
        env_id = env.spec.id if env.spec is not None else catalogue.benchmark_env(self.name)
        self.fallback = catalogue.load_baseline(env_id, env)
        self._scratch = mujoco.MjData(sim.model)
        self._mass = np.zeros((sim.model.nv, sim.model.nv))
        self._t_last = np.inf
        self._reset()

    def _reset(self) -> None:
        self._ref = None  # (plan start time, reference times, reference samples)
        self._pulses: set = set()  # the pulses planned for
        self.plans, self.plan_s = 0, 0.0  # the episode's plans and their wall time
        self.warm_plans = 0  # of those, the ones started from a warm start that planned
        self.margins = None  # of the plan tracked
        self._planned_at = -np.inf
        self.warm.forget()

    # ----------------------------------------------------------------- planning
    def _plan(self) -> None:
        """A recovery from the current state under the rest of the current pulse (if any)."""
        sim, d = self.sim, self.sim.data
        t0 = float(d.time)
        self._planned_at = t0
        pulse = None
        live = [p for p in sim.pulses if p.onset <= t0 + 1e-9 < p.end]
        if live:
            pulse = Pulse(sim.push_force(t0), live[0].end - t0, self.body)
        tic = time.perf_counter()
        self.plans += 1
        plain = self.planners[-1]
        try:
            r0, rd0 = plain.stance_state(d.qpos, d.qvel)
        except ValueError:  # the state is outside the stance the labeler plans in
            self.plan_s += time.perf_counter() - tic
            return  # keep the plan tracked (or the fallback)
        pulse_s, force = (pulse.duration, pulse.force) if pulse else (0.0, 0.0)
        size = len(plain.transcription("scale", pulse_s).lbw)
        w0 = self.warm.nearest(pulse_s, force, r0, rd0, size)
        planner, res = plan_recovery(self.planners, d.qpos, d.qvel, pulse, w0)
        if planner is not None and w0 is not None:
            self.warm_plans += 1
        elif w0 is not None and res.status != "infeasible":
            planner, res = plan_recovery(self.planners, d.qpos, d.qvel, pulse)  # cold
        self.plan_s += time.perf_counter() - tic
        if planner is None:
            return  # keep the plan tracked (or the fallback)
        self.warm.add(pulse_s, force, r0, rd0, res.w)
        self._ref = (t0, *stance_reference(planner, pulse_s, res.w))
        self.margins = planner.margins

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The plan's ``(r*, rd*, rdd*)`` at env time ``t`` (its last sample after its end)."""
        t0, t_ref, ref = self._ref
        return reference(t_ref, ref, t - t0)

    def drift(self) -> float:
        """How far the state is off the plan (:data:`DRIFT`'s units)."""
        t = float(self.sim.data.time)
        ref = self.sample(t)
        r, rd = self.tracker.state(self.sim.data, ref)
        return float(np.max(np.abs(r - ref[0])) + 0.1 * np.max(np.abs(rd - ref[1])))

    # ----------------------------------------------------------------- control
    def __call__(self, obs: np.ndarray) -> np.ndarray:
        sim = self.sim
        t = float(sim.data.time)
        if t <= self._t_last:  # a new episode (time went back, or stood still: a reset)
            self._reset()
        self._t_last = t
        new = [p for p in sim.pulses if p.onset <= t + 1e-9 < p.end and p not in self._pulses]
        if new:
            self._pulses.update(new)
            self._plan()
        elif (
            self._ref is not None
            and self.plans < MAX_PLANS
            and t >= self._planned_at + REPLAN_AFTER_S
            and self.drift() > DRIFT
        ):
            self._plan()
        if self._ref is None:
            return self.fallback(obs)
        return sim.action_of(self._torque())

    def _torque(self) -> np.ndarray:
        """The constant torque whose control step ends nearest the tracker's (module docstring)."""
        sim, m, s = self.sim, self.sim.model, self._scratch
        d = sim.data
        steps = sim.frame_skip
        _copy(m, d, s)
        taus = []
        for _ in range(steps):  # the tracker every physics step, in the copy
            t = float(s.time)
            taus.append(self.tracker.control(s, self.sample(t), sim.push_force(t)))
            self._step(s, taus[-1])
        target = np.concatenate([s.qpos, s.qvel])
        u0 = np.mean(taus, axis=0)
        lo, hi = self.tracker.torque_limits(d)
        x0 = self._rollout(d, u0, steps)
        jac = np.empty((len(target), m.nu))
        for i in range(m.nu):
            du = FD_EPS * max(1.0, abs(hi[i]))
            u = u0.copy()
            u[i] += du
            jac[:, i] = (self._rollout(d, u, steps) - x0) / du
        # the metric: positions by M / h^2, velocities by M (M = L L^T; nq == nv here)
        mujoco.mj_fullM(m, d, self._mass)
        root, h = np.linalg.cholesky(self._mass).T, steps * m.opt.timestep

        def weigh(v: np.ndarray) -> np.ndarray:
            return np.concatenate([root @ v[: m.nq] / h, root @ v[m.nq :]])

        du, *_ = np.linalg.lstsq(weigh(jac), weigh(target - x0), rcond=None)
        return np.clip(u0 + du, lo, hi)

    def _step(self, s: mujoco.MjData, tau: np.ndarray) -> None:
        sim = self.sim
        s.ctrl[:] = tau
        s.xfrc_applied[:] = 0.0
        s.xfrc_applied[sim._push_body, 0] = sim.push_force(float(s.time))
        mujoco.mj_step(sim.model, s)

    def _rollout(self, d: mujoco.MjData, tau: np.ndarray, steps: int) -> np.ndarray:
        s = self._scratch
        _copy(self.sim.model, d, s)
        for _ in range(steps):
            self._step(s, tau)
        return np.concatenate([s.qpos, s.qvel])


def _copy(m: mujoco.MjModel, src: mujoco.MjData, dst: mujoco.MjData) -> None:
    dst.time = src.time
    dst.qpos[:], dst.qvel[:], dst.act[:] = src.qpos, src.qvel, src.act
    dst.qacc_warmstart[:] = src.qacc_warmstart
    mujoco.mj_forward(m, dst)
