"""Reproductions of the bLIPM paper's Fig. 5 with the reactive controller (``bobgym blipm``).

* :func:`scenario`: Fig. 5A, walking, stopping, a backward push while standing, restarting with
  a forward push;
* :func:`push_sweep`: Fig. 5B, the largest 100 ms push survived while standing and the largest
  steady walking speed, versus the swing torque limit tau_max;
* :func:`constant_force_limits`: Fig. 5C, the largest constant push and pull compensated while
  walking at 1.25 m/s;
* :func:`max_walking_push` and :func:`compare`: the largest 100 ms push survived while walking
  at 1.25 m/s, and the standing / walking push limits of several policies side by side.

The push experiments take a ``policy`` (:class:`bobgym.evaluation.blipm_agent.BLIPMPolicy`): the
reactive controller (the default, at the physics rate, ``frame_skip=1``, 1 kHz) or a trained
agent (deterministic actions at its training rate), with the same pushes, onsets and recovery
rules. Starting states are exact (noise-free), so every number is deterministic.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from bobgym.envs.base import ForcePulse
from bobgym.envs.blipm import BLIPMStandEnv, BLIPMWalkEnv
from bobgym.envs.blipm.controller import ReactiveBalanceController
from bobgym.evaluation.blipm_agent import BLIPMPolicy
from bobgym.evaluation.scoring import grid_then_bisect
from bobgym.parallel import map_tasks

CONTROLLER = BLIPMPolicy()
#: the walking push protocol (:func:`survives_walking_push`): v* m/s, push onset s, run length s
PUSH_DURATION = 0.1  # s, every push experiment's pulse
WALKING_PUSH_SPEED = 1.25
WALKING_PUSH_ONSET = 3.0
WALKING_PUSH_RUN = 10.0
MAX_TARGET_SPEED = BLIPMWalkEnv.MAX_TARGET_SPEED  # m/s, the walking experiments' largest v*

#: Fig. 5A: (time s, v* m/s) and (onset s, % body weight, duration s)
SCENARIO_SPEEDS = ((1.5, 0.0), (9.0, 1.5))
SCENARIO_PUSHES = ((4.5, -60.0, 0.35), (9.0, 160.0, 0.15))
SCENARIO_START_SPEED = 1.25
SCENARIO_DURATION = 15.0


@dataclass
class Trajectory:
    """A controlled run sampled at every env step."""

    time: np.ndarray
    x: np.ndarray
    v: np.ndarray
    target_speed: np.ndarray
    double_support: np.ndarray
    push_force: np.ndarray
    events: list[dict] = field(default_factory=list)
    fell: bool = False


def run_controlled(
    env: BLIPMWalkEnv,
    duration: float,
    options: dict | None = None,
    seed: int | None = 0,
    controller: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Trajectory:
    """Run ``env`` under ``controller`` (the reactive controller by default) for ``duration`` s
    of simulated time or until it falls."""
    controller = controller or ReactiveBalanceController(env.params)
    obs, info = env.reset(seed=seed, options=options)
    steps = int(round(duration / env.dt))
    rows = np.empty((steps + 1, 6))
    rows[0] = _row(info)
    events, fell, n = [], False, 0
    for n in range(1, steps + 1):
        obs, _, fell, _, info = env.step(controller(obs))
        rows[n] = _row(info)
        events.extend(info["events"])
        if fell:
            break
    rows = rows[: n + 1]
    return Trajectory(*(rows[:, i] for i in range(6)), events=events, fell=bool(fell))


def _row(info: dict) -> tuple:
    return (
        info["time"],
        info["x"],
        info["v"],
        info["target_speed"],
        float(info["phase"] == "double"),
        info["push_force"],
    )


def pulse_bw(params, percent_bw: float, duration: float, onset: float) -> ForcePulse:
    """A push of ``percent_bw`` % body weight (signed) as a :class:`ForcePulse`."""
    return ForcePulse(
        magnitude=abs(percent_bw) / 100.0 * params.weight,
        direction=1.0 if percent_bw >= 0 else -1.0,
        duration=duration,
        onset=onset,
    )


def uncontrolled_speed(traj: Trajectory, mass: float) -> np.ndarray:
    """Fig. 5A's green dashed line: v* plus the speed the latest push would add without control
    (its impulse so far over m), NaN before the first push."""
    out = np.full_like(traj.v, np.nan)
    onsets = np.flatnonzero(np.diff(np.r_[0.0, (traj.push_force != 0).astype(float)]) > 0)
    dt = np.diff(traj.time, prepend=traj.time[0])
    for k, start in enumerate(onsets):
        stop = onsets[k + 1] if k + 1 < len(onsets) else len(traj.v)
        gained = np.cumsum(traj.push_force[start:stop] * np.r_[dt[start + 1 : stop], 0.0])
        out[start:stop] = traj.target_speed[start:stop] + np.r_[0.0, gained[:-1]] / mass
    return out


def _double_support_intervals(traj: Trajectory) -> list[tuple[float, float]]:
    ds = traj.double_support > 0.5
    edges = np.flatnonzero(np.diff(ds.astype(int)))
    starts = ([0] if ds[0] else []) + [i + 1 for i in edges if not ds[i]]
    ends = [i for i in edges if ds[i]] + ([len(ds) - 1] if ds[-1] else [])
    return [(traj.time[a], traj.time[b]) for a, b in zip(starts, ends, strict=True)]


def _steps_until_standing(traj: Trajectory, start: float, stop: float) -> int | None:
    """Touch-downs after ``start`` until the double support that lasts through ``stop``; None if
    the model is not standing at ``stop``."""
    for a, b in _double_support_intervals(traj):
        if a <= stop and b >= min(stop, traj.time[-1]) - 1e-9:
            begin = max(a, start)
            return sum(
                1 for e in traj.events if e["type"] == "touchdown" and start < e["t"] <= begin
            )
    return None


def scenario(swing_torque_limit: float | None = None) -> dict:
    """Fig. 5A: walk at 1.25 m/s; v* = 0 at 1.5 s; a -60 % bw, 350 ms push at 4.5 s; v* = 1.5
    m/s and a +160 % bw, 150 ms push at 9 s; 15 s in all. Returns ``summary``, ``events`` and the
    ``trajectory`` (for :func:`plot_scenario`)."""
    env = BLIPMWalkEnv(frame_skip=1, swing_torque_limit=swing_torque_limit, random_pushes=False)
    p = env.params
    pushes = [pulse_bw(p, bw, duration, onset) for onset, bw, duration in SCENARIO_PUSHES]
    options = {
        "target_speed": SCENARIO_START_SPEED,
        "speed_schedule": SCENARIO_SPEEDS,
        "push": pushes,
        "initial_state": {
            "phase": "single",
            "x": 0.0,
            "v": SCENARIO_START_SPEED,
            "feet": (0.0, -p.x_max),
            "stance": "left",
        },
    }
    traj = run_controlled(env, SCENARIO_DURATION, options)
    env.close()
    (t_stop, _), (t_restart, _) = SCENARIO_SPEEDS
    t_push = SCENARIO_PUSHES[0][0]
    after_push = (traj.time >= t_push) & (traj.time < t_restart)
    last = traj.time >= traj.time[-1] - 2.0
    summary = {
        "fell": traj.fell,
        "steps_to_stop": _steps_until_standing(traj, t_stop, t_push),
        "max_backward_speed": float(traj.v[after_push].min()) if after_push.any() else None,
        "corrective_steps": _steps_until_standing(traj, t_push, t_restart),
        "final_speed_mean": float(traj.v[last].mean()),
    }
    events = [{"t": t, "type": "target_speed", "value": v} for t, v in SCENARIO_SPEEDS] + [
        {"t": onset, "type": "push", "percent_bw": bw, "duration": duration}
        for onset, bw, duration in SCENARIO_PUSHES
    ]
    events += [e for e in traj.events if e["type"] != "target_speed"]
    events.sort(key=lambda e: e["t"])
    return {"summary": summary, "events": events, "trajectory": traj, "mass": p.mass}


def plot_scenario(result: dict, path: str) -> None:
    """Fig. 5A-style plot: intended and achieved speed, the uncontrolled comparison and shaded
    double supports."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traj: Trajectory = result["trajectory"]
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for a, b in _double_support_intervals(traj):
        ax.axvspan(a, b, color="0.85", lw=0)
    ax.plot(
        traj.time,
        uncontrolled_speed(traj, result["mass"]),
        "--",
        color="tab:green",
        label="without controller",
    )
    ax.plot(traj.time, traj.target_speed, "--", color="tab:orange", label="target speed v*")
    ax.plot(traj.time, traj.v, color="tab:blue", label="COM speed")
    for onset, bw, duration in SCENARIO_PUSHES:
        ax.annotate(
            f"{bw:+.0f}% bw, {duration * 1000:.0f} ms",
            (onset, 0),
            fontsize=8,
            xytext=(onset + 0.1, -2.6),
        )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (m/s)")
    ax.set_xlim(0, traj.time[-1])
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("bLIPM reactive balance (Fig. 5A reproduction); shaded: double support")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --- Fig. 5B / 5C ---------------------------------------------------------------------------
def _run(env, policy: BLIPMPolicy | None, duration: float, options: dict) -> Trajectory:
    controller = None if policy is None or policy.is_controller else policy(env)
    return run_controlled(env, duration, options, controller=controller)


def survives_standing_push(
    percent_bw: float,
    swing_torque_limit: float | None,
    duration: float = PUSH_DURATION,
    onset: float = 0.5,
    horizon: float = 5.0,
    stance_length: float = 0.9,
    policy: BLIPMPolicy | None = None,
) -> bool:
    """True if the standing model (v* = 0, mass at mid-stance at rest) recovers from the push:
    no fall for ``horizon`` s after it and standing in double support through the last 1 s (no
    lift-off or touch-down event in it, and every sample in double support). Swaying in double
    support counts as standing (Sec. II); a model that is still stepping, or runs away at ~4 m/s
    without falling, does not. ``policy``: the reactive controller by default."""
    policy = policy or CONTROLLER
    env = BLIPMStandEnv(
        frame_skip=policy.frame_skip,
        swing_torque_limit=swing_torque_limit,
        stance_length=stance_length,
    )
    half = stance_length / 2
    options = {
        "push": [pulse_bw(env.params, percent_bw, duration, onset)],
        "initial_state": {"phase": "double", "x": 0.0, "v": 0.0, "feet": (-half, half)},
    }
    traj = _run(env, policy, onset + duration + horizon, options)
    env.close()
    start = traj.time[-1] - 1.0
    last = traj.time >= start
    stepped = any(e["type"] in ("liftoff", "touchdown") and e["t"] >= start for e in traj.events)
    return not traj.fell and not stepped and bool(traj.double_support[last].all())


def walks_steadily(
    target_speed: float,
    swing_torque_limit: float | None,
    duration: float = 10.0,
    tolerance: float = 0.05,
    constant_force: float = 0.0,
    pushes: Sequence[ForcePulse] = (),
    policy: BLIPMPolicy | None = None,
) -> bool:
    """True if, started upright at ``target_speed``, the model walks ``duration`` s without a
    fall and its mean speed over the last 4 s is within ``tolerance`` (relative) of v*.
    ``policy``: the reactive controller by default."""
    speed = walking_speed(
        target_speed, swing_torque_limit, duration, constant_force, pushes, policy
    )
    return speed is not None and abs(speed - target_speed) <= tolerance * abs(target_speed)


def walking_speed(
    target_speed: float,
    swing_torque_limit: float | None,
    duration: float = 10.0,
    constant_force: float = 0.0,
    pushes: Sequence[ForcePulse] = (),
    policy: BLIPMPolicy | None = None,
) -> float | None:
    """Mean speed (m/s) over the last 4 s of a ``duration`` s walk started upright at
    ``target_speed`` (None if the model falls)."""
    policy = policy or CONTROLLER
    env = BLIPMWalkEnv(
        frame_skip=policy.frame_skip,
        swing_torque_limit=swing_torque_limit,
        random_pushes=False,
        max_target_speed=max(10.0, abs(target_speed)),
    )
    options = {
        "target_speed": target_speed,
        "push": list(pushes),
        "constant_force": constant_force,
        "initial_state": {
            "phase": "single",
            "x": 0.0,
            "v": target_speed,
            "feet": (0.0, -math.copysign(env.params.x_max, target_speed)),
            "stance": "left",
        },
    }
    traj = _run(env, policy, duration, options)
    env.close()
    if traj.fell:
        return None
    window = traj.time >= traj.time[-1] - 4.0
    return float(
        (traj.x[window][-1] - traj.x[window][0]) / (traj.time[window][-1] - traj.time[window][0])
    )


def survives_walking_push(
    percent_bw: float,
    swing_torque_limit: float | None,
    target_speed: float = WALKING_PUSH_SPEED,
    duration: float = PUSH_DURATION,
    onset: float = WALKING_PUSH_ONSET,
    run: float = WALKING_PUSH_RUN,
    tolerance: float = 0.20,
    policy: BLIPMPolicy | None = None,
) -> bool:
    """True if, walking at ``target_speed`` (started upright, as :func:`walks_steadily`), the
    model recovers from a ``duration`` s push of ``percent_bw`` % bw (+ forward) at ``onset``:
    no fall in the ``run`` s and the mean speed of the last 4 s within ``tolerance`` (20 %,
    the constant-force criterion; our choice, the paper gives none) of v*."""
    env = BLIPMWalkEnv(frame_skip=1, random_pushes=False)
    push = pulse_bw(env.params, percent_bw, duration, onset)
    env.close()
    return walks_steadily(
        target_speed, swing_torque_limit, run, tolerance, pushes=[push], policy=policy
    )


def _grid(step: float, high: float) -> list[float]:
    """``step, 2 step, ...`` up to ``high``: the push grid of :func:`grid_then_bisect`."""
    return [float(p) for p in np.arange(step, high + 0.5 * step, step)]


def max_standing_push(
    swing_torque_limit: float | None,
    direction: float,
    high: float = 400.0,
    step: float = 20.0,
    tol: float = 1.0,
    policy: BLIPMPolicy | None = None,
) -> float:
    """Largest 100 ms standing push (% bw) survived in ``direction`` (+1/-1) with every smaller
    grid push (``step`` % bw) survived too (:func:`grid_then_bisect`)."""
    return grid_then_bisect(
        lambda bw: survives_standing_push(direction * bw, swing_torque_limit, policy=policy),
        _grid(step, high),
        tol,
    )


def max_walking_push(
    swing_torque_limit: float | None,
    direction: float,
    target_speed: float = WALKING_PUSH_SPEED,
    high: float = 400.0,
    step: float = 20.0,
    tol: float = 1.0,
    policy: BLIPMPolicy | None = None,
) -> float:
    """Largest 100 ms push (% bw) in ``direction`` (+1 forward / -1 backward) survived while
    walking at ``target_speed`` (:func:`survives_walking_push`), grid scan then bisection; 0 if
    the model does not even walk unpushed."""
    if not survives_walking_push(0.0, swing_torque_limit, target_speed, policy=policy):
        return 0.0
    return grid_then_bisect(
        lambda bw: survives_walking_push(
            direction * bw, swing_torque_limit, target_speed, policy=policy
        ),
        _grid(step, high),
        tol,
    )


def max_steady_speed(
    swing_torque_limit: float | None,
    high: float = 4.0,
    tol: float = 0.02,
    policy: BLIPMPolicy | None = None,
) -> float:
    """Largest target speed (m/s) walked steadily (see :func:`walks_steadily`), by bisection."""
    return grid_then_bisect(
        lambda v: walks_steadily(v, swing_torque_limit, policy=policy), [high], tol, low=0.05
    )


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not value > 0:
            raise ValueError(f"{name} must be positive, got {value}")


def _check_speed(target_speed: float) -> None:
    if not 0 < target_speed <= MAX_TARGET_SPEED:
        raise ValueError(
            f"target_speed must lie in (0, {MAX_TARGET_SPEED}] m/s, got {target_speed}"
        )


def _sweep_row(args: tuple) -> dict:
    tau, push_step, push_tol, speed_tol, policy = args
    return {
        "tau_max": tau,
        "max_push_forward_bw": max_standing_push(
            tau, +1.0, step=push_step, tol=push_tol, policy=policy
        ),
        "max_push_backward_bw": max_standing_push(
            tau, -1.0, step=push_step, tol=push_tol, policy=policy
        ),
        "max_steady_speed": max_steady_speed(tau, tol=speed_tol, policy=policy),
    }


def push_sweep(
    torque_limits: Iterable[float],
    push_step: float = 20.0,
    push_tol: float = 1.0,
    speed_tol: float = 0.02,
    workers: int = 1,
    progress: bool = False,
    policy: BLIPMPolicy | None = None,
) -> list[dict]:
    """Fig. 5B: for each swing torque limit (N m), the largest 100 ms standing push survived in
    both directions (% bw; grid scan in ``push_step`` then bisection to ``push_tol``) and the
    largest steady walking speed (m/s, bisection to ``speed_tol``), under ``policy`` (the
    reactive controller by default)."""
    items = [(float(t), push_step, push_tol, speed_tol, policy) for t in torque_limits]
    for tau, *_ in items:
        if not math.isfinite(tau) or tau <= 0:
            raise ValueError(f"torque_limits must be positive, got {tau}")
    _check_positive(push_step=push_step, push_tol=push_tol, speed_tol=speed_tol)
    return map_tasks(_sweep_row, items, workers, progress="push sweep" if progress else None)


def _compare_item(args: tuple) -> float | None:
    kind, policy, tau, direction, target_speed, push_step, push_tol = args
    if kind == "stand":
        return max_standing_push(tau, direction, step=push_step, tol=push_tol, policy=policy)
    if kind == "walk":
        return max_walking_push(
            tau, direction, target_speed, step=push_step, tol=push_tol, policy=policy
        )
    return walking_speed(target_speed, tau, WALKING_PUSH_RUN, policy=policy)


def compare(
    policies: Sequence[BLIPMPolicy],
    swing_torque_limit: float | None = None,
    target_speed: float = WALKING_PUSH_SPEED,
    push_step: float = 20.0,
    push_tol: float = 1.0,
    workers: int = 1,
    progress: bool = False,
) -> list[dict]:
    """For each policy, on the same pushes: the largest 100 ms standing push survived forward
    and backward (:func:`max_standing_push`), the largest 100 ms push survived forward and
    backward while walking at ``target_speed`` (:func:`max_walking_push`), both in % bw and N s,
    and the mean speed of an unpushed 10 s walk (last 4 s; None after a fall)."""
    _check_speed(target_speed)
    _check_positive(push_step=push_step, push_tol=push_tol)
    env = BLIPMWalkEnv(frame_skip=1, random_pushes=False, swing_torque_limit=swing_torque_limit)
    weight, tau = env.params.weight, env.params.swing_torque_limit
    env.close()
    jobs = [
        ("stand", +1.0, "max_standing_push_forward"),
        ("stand", -1.0, "max_standing_push_backward"),
        ("walk", +1.0, "max_walking_push_forward"),
        ("walk", -1.0, "max_walking_push_backward"),
        ("speed", 0.0, "walking_speed"),
    ]
    items = [
        (kind, policy, swing_torque_limit, direction, target_speed, push_step, push_tol)
        for policy in policies
        for kind, direction, _ in jobs
    ]
    values = map_tasks(
        _compare_item, items, workers, progress="push comparison" if progress else None
    )
    rows = []
    for k, policy in enumerate(policies):
        row = {"agent": policy.label, "frame_skip": policy.frame_skip, "tau_max": tau}
        for (kind, _, name), value in zip(jobs, values[k * len(jobs) :], strict=False):
            if kind == "speed":
                row[name] = value
            else:
                row[f"{name}_bw"] = value
                row[f"{name}_Ns"] = round(value / 100.0 * weight * PUSH_DURATION, 4)
        rows.append(row)
    return rows


def survives_constant_force(
    percent_bw: float,
    target_speed: float = 1.25,
    duration: float = 10.0,
    swing_torque_limit: float | None = None,
) -> bool:
    """True if walking at ``target_speed`` under a constant force (% bw, + pushes forward) the
    model keeps walking for ``duration`` s without a fall, its mean speed over the last 4 s
    within 20 % of v* (the force is compensated; our criterion, the paper gives none)."""
    env = BLIPMWalkEnv(frame_skip=1, random_pushes=False, swing_torque_limit=swing_torque_limit)
    force = percent_bw / 100.0 * env.params.weight
    env.close()
    return walks_steadily(
        target_speed, swing_torque_limit, duration, tolerance=0.20, constant_force=force
    )


def _force_limit(args: tuple[float, float, float]) -> float:
    direction, target_speed, tol = args
    return direction * grid_then_bisect(
        lambda bw: survives_constant_force(direction * bw, target_speed), [100.0], tol
    )


def constant_force_limits(
    target_speed: float = 1.25, tol: float = 0.25, workers: int = 1, progress: bool = False
) -> dict:
    """Fig. 5C: the largest constant push (+) and pull (-), % bw, compensated while walking at
    ``target_speed``."""
    _check_speed(target_speed)
    _check_positive(tol=tol)
    push, pull = map_tasks(
        _force_limit,
        [(1.0, target_speed, tol), (-1.0, target_speed, tol)],
        workers,
        progress="constant force" if progress else None,
    )
    return {"target_speed": target_speed, "max_push_bw": push, "max_pull_bw": pull}


def plot_push_sweep(rows: list[dict], path: str) -> None:
    """Fig. 5B-style plot: max standing push (circles) and max steady speed (squares) vs tau_max."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tau = [r["tau_max"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(tau, [r["max_push_forward_bw"] for r in rows], "o-", label="max push, forward")
    ax.plot(
        tau,
        [r["max_push_backward_bw"] for r in rows],
        "o--",
        mfc="none",
        label="max push, backward",
    )
    ax.set_xlabel("max swing torque tau_max (N m)")
    ax.set_ylabel("max 100 ms push (% bw)")
    twin = ax.twinx()
    twin.plot(
        tau, [r["max_steady_speed"] for r in rows], "s-", color="tab:red", label="max steady speed"
    )
    twin.set_ylabel("max steady speed (m/s)")
    fig.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
