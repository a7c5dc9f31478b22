"""Score an agent against the Boundary of Balance of its model (``bobgym evaluate``).

The protocol (docs/training.md has the full text and the reasons for each number):

1. **Postures.** One per sampled COM position x~ of the BoB dataset (its whole grid, including
   the samples where no value was found, whose states are all outside). The canonical lean is an
   *ankle-strategy lean*: the body rotates rigidly about the ankle (all other joints at 0, foot
   flat), the ankle angle found by bisection so that the COM is at x~ (the LIP: its mass moved to
   x~). Positions the lean cannot reach are skipped. The model starts at rest.
2. **Push.** A trunk force pulse (env reset option ``push``) of ``duration`` = 100 ms from t = 0,
   forward or backward, with ``n_magnitudes`` magnitudes per direction evenly spaced up to the one
   whose nominal velocity change ``J / m`` is ``1 + beyond`` (130 %) times the BoB's largest
   velocity in that direction.
3. **Label.** The COM state (x, xdot) at the end of the pulse is inside the BoB if its x lies
   within the x-extent where both extremes were solved and ``v_min(x) <= xdot <= v_max(x)``
   (linear interpolation between samples); the signed margin is ``min(xdot - v_min, v_max -
   xdot)`` (none outside the x-extent).
4. **Run.** The agent acts from t = 0 until the model settles (COM speed below ``rest.speed`` for
   ``rest.duration``, :class:`bobgym.envs.rest.RestRule`), the env terminates (a fall or a stance
   change, the env's own rules) or ``horizon`` s after the pulse. **Recovered** = settled, never
   terminated, COM height at least ``rest.height`` times its initial height (upright rest).
5. **Scores.** ``coverage`` = recovered fraction of the inside states, ``excess`` = recovered
   fraction of the outside states; the largest survivable impulse each way at the home posture:
   scan the magnitude grid upward to its first failure, then bisect to ``impulse_tol``.

The env and the agent come from factories, so a test can inject a scripted pair.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path

import numpy as np

from bobgym import catalogue
from bobgym.envs.rest import RestRule, RestTracker
from bobgym.parallel import check_workers, map_tasks

SCORE_KEYS = ("env", "agent", "coverage", "excess", "n_inside", "n_outside", "n_unlabeled",
              "max_impulse_forward_Ns", "max_impulse_backward_Ns")  # fmt: skip


@dataclass(frozen=True)
class Protocol:
    """The numbers of the protocol (module docstring)."""

    duration: float = 0.1  # s, pulse length
    n_magnitudes: int = 20  # per direction
    beyond: float = 0.3  # the grid reaches (1 + beyond) x the BoB's velocity range
    horizon: float = 5.0  # s after the pulse
    rest: RestRule = RestRule()  # upright rest, the env's success criterion
    impulse_tol: float = 0.25  # N s, bisection tolerance


@dataclass(frozen=True)
class Region:
    """The BoB as a region of COM states: ``grid`` is every sampled x~; ``x``, ``v_min``,
    ``v_max`` the samples where both extremes are known (sorted).

    ``lower`` / ``upper`` are ``(x, v)`` of every sample where that extreme alone is known
    (default: the samples with both), and no state is balanced outside ``closed`` (default: the
    x-range of the samples with both; from a dataset, the nearest x~ where the labeler proved the
    NLP infeasible). A state that neither extreme nor ``closed`` decides, because the labeler
    failed there, is unlabelled: a solver failure is never a label.
    """

    grid: np.ndarray
    x: np.ndarray
    v_min: np.ndarray
    v_max: np.ndarray
    closed: tuple[float, float] | None = None
    lower: tuple[np.ndarray, np.ndarray] | None = None
    upper: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        if self.closed is None:
            object.__setattr__(self, "closed", (float(self.x[0]), float(self.x[-1])))
        if self.lower is None:
            object.__setattr__(self, "lower", (self.x, self.v_min))
        if self.upper is None:
            object.__setattr__(self, "upper", (self.x, self.v_max))

    @classmethod
    def from_boundary(cls, boundary, closed: tuple[float, float] | None = None) -> Region:
        """The region of a :class:`bobgym.labelers.analysis.indicators.Boundary`."""
        both = np.isfinite(boundary.v_min) & np.isfinite(boundary.v_max)
        if not both.any():
            raise ValueError("the BoB has no sample with both velocity extremes")
        lo, hi = np.isfinite(boundary.v_min), np.isfinite(boundary.v_max)
        return cls(
            boundary.x.copy(), boundary.x[both], boundary.v_min[both], boundary.v_max[both],
            closed, (boundary.x[lo], boundary.v_min[lo]), (boundary.x[hi], boundary.v_max[hi]),
        )  # fmt: skip

    def label(self, x: float, xdot: float) -> tuple[bool | None, float | None]:
        """``(inside, signed velocity margin)``: inside None where the BoB is unknown; the margin
        is None where it is undefined (outside ``closed``, or unknown)."""
        if not self.closed[0] <= x <= self.closed[1]:
            return False, None
        lo, hi = (_interp(x, *curve) for curve in (self.lower, self.upper))
        if hi is not None and xdot > hi:
            return False, float(hi - xdot)
        if lo is not None and xdot < lo:
            return False, float(xdot - lo)
        if lo is None or hi is None:
            return None, None
        return True, float(min(xdot - lo, hi - xdot))


def _interp(x: float, xs: np.ndarray, vs: np.ndarray) -> float | None:
    """``v(x)`` interpolated on the samples, None outside their range."""
    if len(xs) == 0 or not xs[0] <= x <= xs[-1]:
        return None
    return float(np.interp(x, xs, vs))


@dataclass(frozen=True)
class Trial:
    x_target: float  # m, the posture's COM x (None-like NaN: the home posture)
    lean: float | None  # lean coordinate value; None = home posture
    direction: int  # +1 forward, -1 backward
    magnitude: float  # N


@dataclass(frozen=True)
class Outcome:
    trial: Trial
    x: float  # COM state at the end of the pulse
    xdot: float
    recovered: bool
    termination: str | None
    seconds: float  # simulated time of the run


class Runner:
    """One env and one agent running trials (one per worker process)."""

    def __init__(
        self, make_env: Callable, make_agent: Callable, lean_joint: str, protocol: Protocol
    ):
        self.env = make_env()
        self.agent = make_agent(self.env)
        self.joint = lean_joint
        self.protocol = protocol
        self.dt = float(self.env.unwrapped.dt)

    def reset(self, options: dict):
        return self.env.reset(seed=0, options=options)

    def run(self, trial: Trial) -> Outcome:
        p = self.protocol
        push = {"magnitude": trial.magnitude, "direction": trial.direction,
                "duration": p.duration, "onset": 0.0}  # fmt: skip
        options = {"push": push}
        if trial.lean is not None:
            options["joints"] = {self.joint: trial.lean}
        obs, info = self.reset(options)
        rest = RestTracker(p.rest, self.dt, info["com"][1])
        pulse = round(p.duration / self.dt)
        termination, post = None, None
        for k in range(1, pulse + round(p.horizon / self.dt) + 1):
            obs, _, terminated, _, info = self.env.step(self.agent(obs))
            if terminated and termination is None:
                termination = info.get("termination") or "terminated"
            if k == pulse:
                post = (float(info["com"][0]), float(info["com_vel"][0]))
            if k >= pulse:
                if termination is not None:
                    break
                if rest.update(info["com"], info["com_vel"]):
                    break
        recovered = termination is None and rest.at_rest
        return Outcome(trial, *post, recovered, termination, k * self.dt)

    def com_x(self, lean: float) -> float:
        _, info = self.reset({"joints": {self.joint: lean}})
        return float(info["com"][0])

    def max_impulse(self, direction: int, magnitudes: tuple[float, ...]) -> float:
        """Largest survivable impulse (N s) at home: grid scan to the first failure, bisection."""

        def survives(force: float) -> bool:
            return self.run(Trial(math.nan, None, direction, force)).recovered

        tol = self.protocol.impulse_tol / self.protocol.duration
        return grid_then_bisect(survives, magnitudes, tol) * self.protocol.duration


def grid_then_bisect(
    survives: Callable[[float], bool], grid: Sequence[float], tol: float, low: float = 0.0
) -> float:
    """Largest value ``p`` such that ``survives`` holds at every point of the ascending ``grid``
    below ``p`` and at ``p`` itself: scan the grid upward to its first failing point, then bisect
    (to ``tol``) between it and the last surviving one (``low`` before the grid, not tried); the
    grid's top if no point fails. Unlike a bisection over the whole range this never reports a
    value above a failing grid point, which matters because survival is not monotone in the push
    size."""
    for point in grid:
        if not survives(point):
            high = point
            while high - low > tol:
                mid = 0.5 * (low + high)
                low, high = (mid, high) if survives(mid) else (low, mid)
            return low
        low = point
    return low


def solve_lean(com_x: Callable[[float], float], x_target: float, bracket: tuple[float, float],
               tol: float = 1e-5) -> float | None:  # fmt: skip
    """The lean with ``com_x(lean) = x_target`` by bisection in ``bracket`` (None: not reached)."""
    lo, hi = bracket
    f_lo, f_hi = com_x(lo) - x_target, com_x(hi) - x_target
    if f_lo * f_hi > 0:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = com_x(mid) - x_target
        if abs(f_mid) < tol:
            return mid
        lo, hi, f_lo = (mid, hi, f_mid) if f_mid * f_lo > 0 else (lo, mid, f_lo)
    return 0.5 * (lo + hi)


def magnitudes(
    region: Region, mass: float, protocol: Protocol, direction: int
) -> tuple[float, ...]:
    """The force grid (N) of one direction: up to ``(1 + beyond) m |v_extreme| / duration``."""
    extreme = region.v_max.max() if direction > 0 else -region.v_min.min()
    top = (1 + protocol.beyond) * mass * max(float(extreme), 0.0) / protocol.duration
    n = protocol.n_magnitudes
    return tuple(top * k / n for k in range(1, n + 1))


# --- worker processes -----------------------------------------------------------------------
def _worker(*args) -> Runner:
    import torch

    torch.set_num_threads(1)
    return Runner(*args)


def _task(runner: Runner, task: Trial | tuple[int, tuple[float, ...]]) -> Outcome | float:
    """A trial's outcome, or the largest survivable impulse of a ``(direction, grid)`` job."""
    return runner.run(task) if isinstance(task, Trial) else runner.max_impulse(*task)


@dataclass
class Evaluation:
    """Scores (the ``--json`` object), every trial and the cost of the run."""

    scores: dict
    outcomes: list[Outcome]
    skipped: list[float]  # x~ the canonical lean cannot reach
    wall_s: float

    @property
    def trials_per_s(self) -> float:
        return len(self.outcomes) / self.wall_s if self.wall_s > 0 else math.nan


def evaluate(
    env_id: str,
    agent_name: str,
    region: Region,
    make_env: Callable,
    make_agent: Callable,
    lean: tuple[str, tuple[float, float]],
    protocol: Protocol = Protocol(),
    workers: int = 1,
) -> Evaluation:
    """Run the protocol; ``lean`` = (lean coordinate, bracket). Factories must be picklable for
    ``workers > 1`` (each worker builds its own env and agent)."""
    check_workers(workers)
    t0 = time.perf_counter()
    joint, bracket = lean
    runner = Runner(make_env, make_agent, joint, protocol)
    mass = float(runner.env.unwrapped.mass)
    grids = {d: magnitudes(region, mass, protocol, d) for d in (1, -1)}
    trials, skipped = [], []
    for x in region.grid:
        value = solve_lean(runner.com_x, float(x), bracket)
        if value is None:
            skipped.append(float(x))
            continue
        trials += [Trial(float(x), value, d, f) for d in (1, -1) for f in grids[d]]
    jobs = [(1, grids[1]), (-1, grids[-1])]
    if workers == 1:  # this process's runner does the work
        results = map_tasks(partial(_task, runner), jobs + trials)
    else:
        results = map_tasks(_task, jobs + trials, workers, _worker,
                            (make_env, make_agent, joint, protocol))  # fmt: skip
    runner.env.close()
    impulses, outcomes = results[: len(jobs)], results[len(jobs) :]
    scores = score(env_id, agent_name, region, outcomes, impulses)
    return Evaluation(scores, outcomes, skipped, time.perf_counter() - t0)


def score(env_id: str, agent: str, region: Region, outcomes: list[Outcome],
          impulses: list[float]) -> dict:  # fmt: skip
    """The scores object (keys :data:`SCORE_KEYS`)."""
    labels = [region.label(o.x, o.xdot)[0] for o in outcomes]
    inside = [o.recovered for o, a in zip(outcomes, labels) if a is True]
    outside = [o.recovered for o, a in zip(outcomes, labels) if a is False]
    frac = lambda hits: sum(hits) / len(hits) if hits else None  # noqa: E731
    return {
        "env": env_id,
        "agent": agent,
        "coverage": frac(inside),
        "excess": frac(outside),
        "n_inside": len(inside),
        "n_outside": len(outside),
        "n_unlabeled": len(outcomes) - len(inside) - len(outside),
        "max_impulse_forward_Ns": impulses[0],
        "max_impulse_backward_Ns": impulses[1],
    }


def trial_rows(region: Region, outcomes: list[Outcome]) -> list[dict]:
    """One flat dict per trial, with its BoB label (for files and plots)."""
    rows = []
    for o in outcomes:
        inside, margin = region.label(o.x, o.xdot)
        rows.append({**asdict(o.trial), "x": o.x, "xdot": o.xdot, "inside": inside,
                     "margin": margin, "recovered": o.recovered, "termination": o.termination,
                     "seconds": o.seconds})  # fmt: skip
    return rows


def benchmark(env_id: str) -> tuple[str, tuple[float, float]]:
    """``(BoB model, lean bracket)`` of ``env_id`` (:mod:`bobgym.catalogue`), or a ValueError."""
    spec = catalogue.env(env_id)
    if spec.lean_bracket is None:
        raise ValueError(
            f"{env_id!r} has no Boundary of Balance to score against; evaluate one of "
            f"{', '.join(catalogue.env_ids(scored=True))}"
        )
    return spec.model, spec.lean_bracket


def load_region(env_id: str, path: Path | None = None) -> Region:
    """The BoB of ``env_id``'s model from ``path`` (default ``runs/<model>.parquet``)."""
    from bobgym.labelers import dataset as ds
    from bobgym.labelers.analysis.indicators import Boundary
    from bobgym.labelers.bob import default_dataset
    from bobgym.models import model_hash

    model = benchmark(env_id)[0]
    path = Path(path) if path is not None else default_dataset(model)
    if not path.exists():
        raise ValueError(
            f"no BoB dataset at {path}: compute it with `bobgym bob --model {model} --out {path}` "
            "or pass --bob PATH"
        )
    rows = ds.load_dataset(path, model, model_hash(model)).to_pylist()
    heights = sorted({round(r["y"], 4) for r in rows})
    if len(heights) != 1:
        raise ValueError(f"{path}: BoB rows at several COM heights {heights}; need one")
    return Region.from_boundary(Boundary.from_rows(rows, heights[0]), closed_range(rows))


def closed_range(rows: list[dict]) -> tuple[float, float]:
    """The nearest x~ beyond the BoB's valid samples, on either side, where the labeler found
    the NLP infeasible (no velocity is balanced there); +-inf where the sweep ended in failures."""
    ok = [r["x"] for r in rows if r["status"] == "ok"]
    infeasible = [r["x"] for r in rows if r["status"] == "infeasible"]
    below = [x for x in infeasible if x < min(ok)]
    above = [x for x in infeasible if x > max(ok)]
    return (max(below) if below else -np.inf, min(above) if above else np.inf)
