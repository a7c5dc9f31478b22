"""Score an agent against the push-protocol boundary of its model (``bobgym evaluate``).

The protocol (docs/training.md has the full text and the reasons for each number):

1. **Points.** One per row of the push-protocol dataset (``bobgym bob --protocol push``): a
   canonical lean x~ (joint ``lean_joint`` of the boundary at its ``lean``, every other joint at
   0, foot flat, at rest) and a direction, with J* the largest impulse from which the labeler
   found a recovery. The lean is the row's, not solved again: the labeler's starting state.
2. **Trials.** At every point with a J* > 0, a force pulse of the boundary's ``duration`` on its
   ``body`` from t = 0 with the impulses ``J = f J*`` for each of the protocol's ``fractions``.
   A point the labeler did not solve (no J*) has no trials (``n_points_unsolved``); at J* = 0 every
   fraction is 0, so there are no trials either, only the search of step 4.
3. **Run.** The agent acts from t = 0 until upright rest (COM speed below ``rest.speed`` for
   ``rest.duration`` with the COM at least ``rest.height`` times its initial height,
   :class:`bobgym.envs.rest.RestRule`), the env terminates (a fall or a stance change, the env's
   own rules) or ``horizon`` s after the pulse. A pause in a crouch does not end the trial: the
   labeler's recoveries may pass through one. **Recovered** = in upright rest, never terminated.
4. **Search.** The agent's largest survivable impulse J_agent at each point: the trials' impulses
   scanned upward to the first failure, then bisection to ``impulse_tol`` (at J* = 0 the fractions
   of the direction's largest J*). It is at most the grid's top (``capped``: a lower bound).
5. **Scores.** ``coverage`` = recovered fraction of the trials with J <= J*; ``excess`` =
   recovered fraction of those with J > ``over`` J*, each recovered one listed (an excess trial
   means the labeler's optimum was only local); efficiency J_agent / J* per point and its median
   per direction. Secondary: the COM-plane Boundary of Balance (:class:`Region`) labels each
   trial's COM state (x, xdot) at the end of the pulse, ``bob_coverage`` / ``bob_excess`` the
   recovered fractions of the inside / outside ones.

The env and the agent come from factories, so a test can inject a scripted pair; the env must
push the boundary's body (:func:`env_factory`).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np

from bobgym import catalogue
from bobgym.envs.rest import RestRule, RestTracker
from bobgym.labelers.push_boundary import PushBoundary, PushPoint
from bobgym.parallel import check_workers, map_tasks

SCORE_KEYS = (
    "env", "agent", "coverage", "excess", "n_trials", "n_within", "n_beyond", "n_excess_trials",
    "median_efficiency_forward", "median_efficiency_backward", "max_impulse_forward_Ns",
    "max_impulse_backward_Ns", "n_points", "n_points_unsolved", "bob_coverage", "bob_excess",
    "n_bob_inside", "n_bob_outside", "n_bob_unlabeled", "points", "excess_trials",
)  # fmt: skip
#: keys of a ``points`` row and of an ``excess_trials`` row
POINT_KEYS = ("x", "lean", "direction", "J_star_Ns", "J_agent_Ns", "efficiency", "capped")
EXCESS_KEYS = ("x", "direction", "J_Ns", "J_star_Ns")
BOB_KEYS = ("bob_coverage", "bob_excess", "n_bob_inside", "n_bob_outside", "n_bob_unlabeled")


@dataclass(frozen=True)
class Protocol:
    """The numbers of the protocol (module docstring); ``duration`` None: the boundary's."""

    duration: float | None = None  # s, pulse length: must be the boundary's
    fractions: tuple[float, ...] = (0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5)  # J / J*
    over: float = 1.05  # excess trials: J > over J*
    horizon: float = 5.0  # s after the pulse
    rest: RestRule = RestRule()  # upright rest, the env's success criterion
    impulse_tol: float = 0.25  # N s, bisection tolerance

    def __post_init__(self) -> None:
        f = tuple(self.fractions)
        if not f or f[0] <= 0 or any(b <= a for a, b in zip(f, f[1:])):
            raise ValueError(f"fractions must be positive and ascending, got {f}")
        if f[-1] <= self.over:
            raise ValueError(f"fractions need one above over = {self.over}, got {f}")

    def for_boundary(self, boundary: PushBoundary) -> Protocol:
        """This protocol with the boundary's pulse duration (a ValueError if it names another)."""
        if self.duration is not None and not math.isclose(self.duration, boundary.duration):
            raise ValueError(
                f"protocol pulse duration {self.duration} s is not the boundary's "
                f"{boundary.duration} s (its J* hold for that pulse only)"
            )
        return replace(self, duration=float(boundary.duration))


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
    x_target: float  # m, x~ of the boundary point
    lean: float  # the lean joint's value
    direction: int  # +1 forward, -1 backward
    impulse: float  # N s, J
    target: float  # N s, J* of the point

    @property
    def ratio(self) -> float:
        """J / J* (NaN at J* = 0)."""
        return self.impulse / self.target if self.target > 0 else math.nan


@dataclass(frozen=True)
class Outcome:
    trial: Trial
    x: float  # COM state at the end of the pulse
    xdot: float
    recovered: bool
    termination: str | None
    seconds: float  # simulated time of the run


@dataclass(frozen=True)
class Search:
    """One boundary point's work: the ascending impulse ``grid`` of its J_agent scan, each also a
    scored trial if ``scored`` (the fractions of J*)."""

    point: PushPoint
    grid: tuple[float, ...]
    scored: bool


@dataclass(frozen=True)
class PointResult:
    """A point's scored trials, the agent's largest survivable impulse and the runs it took."""

    point: PushPoint
    outcomes: tuple[Outcome, ...]
    j_agent: float  # N s
    capped: bool  # J_agent is the grid's top: the agent survived it all (a lower bound)
    runs: int

    @property
    def efficiency(self) -> float | None:
        """J_agent / J* (None at J* = 0)."""
        return self.j_agent / self.point.impulse if self.point.impulse else None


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
        push = {"magnitude": trial.impulse / p.duration, "direction": trial.direction,
                "duration": p.duration, "onset": 0.0}  # fmt: skip
        obs, info = self.reset({"push": push, "joints": {self.joint: trial.lean}})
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
                rest.update(info["com"], info["com_vel"])
                if rest.at_rest:
                    break
        recovered = termination is None and rest.at_rest
        return Outcome(trial, *post, recovered, termination, k * self.dt)

    def search(self, task: Search) -> PointResult:
        """The scored trials of a point, then its J_agent (reusing their outcomes)."""
        p = task.point
        trial = partial(Trial, p.x, p.lean, p.direction, target=p.impulse)
        outcomes = tuple(self.run(trial(j)) for j in task.grid) if task.scored else ()
        known = {o.trial.impulse: o.recovered for o in outcomes}

        def survives(impulse: float) -> bool:
            if impulse not in known:
                known[impulse] = self.run(trial(impulse)).recovered
            return known[impulse]

        j_agent = grid_then_bisect(survives, task.grid, self.protocol.impulse_tol)
        top = task.grid[-1] if task.grid else 0.0
        return PointResult(p, outcomes, j_agent, j_agent >= top, len(known))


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


def searches(boundary: PushBoundary, protocol: Protocol) -> list[Search]:
    """The work of every solved point: trials at the fractions of J*; at J* = 0 no trials and a
    J_agent grid of the fractions of the direction's largest J* (none if that is 0 too)."""
    largest = {d: max((p.impulse for p in boundary.points if p.direction == d and p.impulse),
                      default=0.0) for d in (1, -1)}  # fmt: skip
    tasks = []
    for p in boundary.points:
        if p.impulse is None:
            continue
        scale = p.impulse if p.impulse > 0 else largest[p.direction]
        grid = tuple(f * scale for f in protocol.fractions) if scale > 0 else ()
        tasks.append(Search(p, grid, scored=p.impulse > 0))
    return tasks


# --- worker processes -----------------------------------------------------------------------
def _worker(*args) -> Runner:
    import torch

    torch.set_num_threads(1)
    return Runner(*args)


def _task(runner: Runner, task: Search) -> PointResult:
    return runner.search(task)


@dataclass
class Evaluation:
    """Scores (the ``--json`` object), every scored trial, every point and the cost of the run."""

    scores: dict
    outcomes: list[Outcome]
    points: list[PointResult]
    wall_s: float

    @property
    def runs(self) -> int:
        """Simulated runs: the scored trials and the searches' extra ones."""
        return sum(r.runs for r in self.points)

    @property
    def runs_per_s(self) -> float:
        return self.runs / self.wall_s if self.wall_s > 0 else math.nan


def evaluate(
    env_id: str,
    agent_name: str,
    boundary: PushBoundary,
    make_env: Callable,
    make_agent: Callable,
    protocol: Protocol = Protocol(),
    workers: int = 1,
    region: Region | None = None,
) -> Evaluation:
    """Run the protocol against ``boundary`` (and label the trials with the BoB ``region`` if
    given). ``make_env`` must build an env pushing ``boundary.body`` (:func:`env_factory`);
    factories must be picklable for ``workers > 1`` (each worker builds its own env and agent)."""
    check_workers(workers)
    t0 = time.perf_counter()
    protocol = protocol.for_boundary(boundary)
    tasks = searches(boundary, protocol)
    setup = (make_env, make_agent, boundary.lean_joint, protocol)
    if workers == 1:  # this process's runner does the work
        runner = Runner(*setup)
        results = map_tasks(runner.search, tasks)
        runner.env.close()
    else:
        results = map_tasks(_task, tasks, workers, _worker, setup)
    scores = score(env_id, agent_name, boundary, results, protocol, region)
    outcomes = [o for r in results for o in r.outcomes]
    return Evaluation(scores, outcomes, results, time.perf_counter() - t0)


def score(env_id: str, agent: str, boundary: PushBoundary, results: list[PointResult],
          protocol: Protocol, region: Region | None = None) -> dict:  # fmt: skip
    """The scores object (keys :data:`SCORE_KEYS`)."""
    outcomes = [o for r in results for o in r.outcomes]
    within = [o.recovered for o in outcomes if o.trial.impulse <= o.trial.target]
    beyond = [o for o in outcomes if o.trial.impulse > protocol.over * o.trial.target]
    excess = [o.trial for o in beyond if o.recovered]
    return {
        "env": env_id,
        "agent": agent,
        "coverage": _fraction(within),
        "excess": _fraction([o.recovered for o in beyond]),
        "n_trials": len(outcomes),
        "n_within": len(within),
        "n_beyond": len(beyond),
        "n_excess_trials": len(excess),
        "median_efficiency_forward": _median_efficiency(results, 1),
        "median_efficiency_backward": _median_efficiency(results, -1),
        "max_impulse_forward_Ns": _home_impulse(results, 1),
        "max_impulse_backward_Ns": _home_impulse(results, -1),
        "n_points": len(boundary.points),
        "n_points_unsolved": sum(p.impulse is None for p in boundary.points),
        **bob_scores(region, outcomes),
        "points": [point_row(r) for r in results],
        "excess_trials": [
            dict(zip(EXCESS_KEYS, (t.x_target, t.direction, t.impulse, t.target))) for t in excess
        ],
    }


def _fraction(hits: list[bool]) -> float | None:
    return sum(hits) / len(hits) if hits else None


def _median_efficiency(results: list[PointResult], direction: int) -> float | None:
    values = [r.efficiency for r in results if r.point.direction == direction]
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def _home_impulse(results: list[PointResult], direction: int) -> float | None:
    """J_agent at the point of ``direction`` whose lean is nearest 0 (the home posture)."""
    same = [r for r in results if r.point.direction == direction]
    return min(same, key=lambda r: abs(r.point.lean)).j_agent if same else None


def point_row(result: PointResult) -> dict:
    """One ``points`` row (keys :data:`POINT_KEYS`)."""
    p = result.point
    return dict(zip(POINT_KEYS, (p.x, p.lean, p.direction, p.impulse, result.j_agent,
                                 result.efficiency, result.capped)))  # fmt: skip


def bob_scores(region: Region | None, outcomes: list[Outcome]) -> dict:
    """The secondary COM-plane scores (keys :data:`BOB_KEYS`; all None without a BoB)."""
    if region is None:
        return dict.fromkeys(BOB_KEYS)
    labels = [region.label(o.x, o.xdot)[0] for o in outcomes]
    inside = [o.recovered for o, a in zip(outcomes, labels) if a is True]
    outside = [o.recovered for o, a in zip(outcomes, labels) if a is False]
    counts = (len(inside), len(outside), len(outcomes) - len(inside) - len(outside))
    return dict(zip(BOB_KEYS, (_fraction(inside), _fraction(outside), *counts)))


def trial_rows(outcomes: list[Outcome], region: Region | None = None) -> list[dict]:
    """One flat dict per scored trial, with its J / J* and its BoB label (for files and plots)."""
    rows = []
    for o in outcomes:
        t = o.trial
        inside, margin = region.label(o.x, o.xdot) if region is not None else (None, None)
        rows.append({"x_target": t.x_target, "lean": t.lean, "direction": t.direction,
                     "J_Ns": t.impulse, "J_star_Ns": t.target, "ratio": t.ratio, "x": o.x,
                     "xdot": o.xdot, "bob_inside": inside, "bob_margin": margin,
                     "recovered": o.recovered, "termination": o.termination,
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


def env_factory(env_id: str, boundary: PushBoundary) -> Callable:
    """A picklable factory of ``env_id`` for the protocol: no random pushes, no reset noise, the
    pulse on the boundary's body."""
    from bobgym.training.train import make_env

    kwargs = {"random_pushes": False, "reset_noise_scale": 0.0, "push_body": boundary.body}
    return partial(make_env, env_id, kwargs)


def push_path(env_id: str, path: Path | None = None) -> Path:
    """``path``, or where the commands keep the push-protocol boundary of ``env_id``'s model."""
    from bobgym.labelers.push_boundary import default_push_dataset

    return Path(path) if path is not None else default_push_dataset(benchmark(env_id)[0])


def load_push(env_id: str, path: Path | None = None) -> PushBoundary:
    """The push-protocol boundary of ``env_id``'s model from ``path`` (default
    ``runs/<model>.push.parquet``)."""
    from bobgym.labelers.push_boundary import load_push_boundary

    model = benchmark(env_id)[0]
    path = push_path(env_id, path)
    if not path.exists():
        raise ValueError(
            f"no push-protocol boundary at {path}: compute it with `bobgym bob --model {model} "
            f"--protocol push --out {path}` or pass --push PATH"
        )
    return load_push_boundary(path, model)


def find_region(env_id: str, path: Path | None = None) -> Region | None:
    """The BoB of ``env_id`` from ``path`` (:func:`load_region`); without ``path``, from the
    default dataset if there is one (None otherwise: the BoB scores are secondary)."""
    from bobgym.labelers.bob import default_dataset

    if path is None and not default_dataset(benchmark(env_id)[0]).exists():
        return None
    return load_region(env_id, path)


def load_region(env_id: str, path: Path | None = None) -> Region:
    """The BoB of ``env_id``'s model from ``path`` (default ``runs/<model>.parquet``)."""
    from bobgym.labelers import dataset as ds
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
    try:
        return region_of_rows(rows)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def region_of_rows(rows: list[dict]) -> Region:
    """The :class:`Region` of a BoB dataset's rows (one COM height)."""
    from bobgym.labelers.analysis.indicators import Boundary

    heights = sorted({round(r["y"], 4) for r in rows})
    if len(heights) != 1:
        raise ValueError(f"BoB rows at several COM heights {heights}; need one")
    return Region.from_boundary(Boundary.from_rows(rows, heights[0]), closed_range(rows))


def closed_range(rows: list[dict]) -> tuple[float, float]:
    """The nearest x~ beyond the BoB's valid samples, on either side, where the labeler found
    the NLP infeasible (no velocity is balanced there); +-inf where the sweep ended in failures."""
    ok = [r["x"] for r in rows if r["status"] == "ok"]
    infeasible = [r["x"] for r in rows if r["status"] == "infeasible"]
    below = [x for x in infeasible if x < min(ok)]
    above = [x for x in infeasible if x > max(ok)]
    return (max(below) if below else -np.inf, min(above) if above else np.inf)
