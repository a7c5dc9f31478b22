"""Boundary of Balance (paper Eq. 13): sweep of extreme initial COM x-velocities over x~.

For each sampled COM position ``(x~, y~)`` on a grid of spacing ``s`` through the home COM x, the
initial COM x-velocity is maximised and minimised (two NLPs, see
:mod:`bobgym.labelers.ocp.transcription`). Each direction is one job: a cold start at the home
position, then two legs (forward, backward) walking outward from it, every point warm-started
from its last converged neighbour (retried once on failure) and each leg stopping after
``stop_after`` consecutive points without a valid value: the x-extent of the BoB is where no
velocity is feasible. With ``extend``, each whole-body optimum is then pushed further by
velocity continuation (:func:`extend`). Jobs run in separate processes (CasADi's IPOPT must not
be run in threads).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from bobgym import catalogue
from bobgym.labelers import DEFAULT_SPACING
from bobgym.labelers import dataset as ds
from bobgym.labelers.ocp.lip_problem import LipProblem
from bobgym.labelers.ocp.transcription import BobProblem, Pair, PointResult, Transcription
from bobgym.labelers.ocp.wholebody import DEFAULT_INITIAL_MOMENTUM, WholeBodyProblem, initial_state
from bobgym.models import custom_numeric, load_model, model_hash
from bobgym.models.posture import home_com
from bobgym.models.stance import profile as contact_profile
from bobgym.models.strength import DEFAULT_TORQUE_MODEL, check_torque_model
from bobgym.parallel import check_workers, map_tasks

#: the BoB problem of each model family
PROBLEMS: dict[str, type[BobProblem]] = {
    catalogue.LIP: LipProblem,
    catalogue.WHOLE_BODY: WholeBodyProblem,
}
#: transcription of each model family (see docs/labeler.md): the LIP on a fine uniform mesh; the
#: whole body on a mesh packed towards t = 0 with path constraints also at two interior points
#: per interval, acceleration regularisation 1e-4, and IPOPT's exact Hessian with the constraint
#: Jacobian and Hessian assembled from compiled per-point blocks.
TRANSCRIPTION = {
    catalogue.LIP: {"n_intervals": 300},
    catalogue.WHOLE_BODY: {
        "n_intervals": 40,
        "interior_points": 2,
        "mesh_power": 2.0,
        "regularization": 1e-4,
        "tol": 1e-6,
        "max_iter": 400,  # successful solves take 3-600 iterations; beyond the BoB IPOPT wanders
        "expand": True,
        "block_derivatives": True,
    },
}
#: velocity continuation (:func:`extend`, ``BobConfig.extend``) per model family: (scale step,
#: bisections); None: never (the LIP's optimum is its analytic bound)
EXTENSION = {catalogue.LIP: None, catalogue.WHOLE_BODY: (0.05, 4)}
MAX_SCALE = 1.5  # the continuation stops here


def bob_model(name: str) -> catalogue.Model:
    """The catalogue entry of a model with a BoB problem (a ValueError naming them otherwise)."""
    names = catalogue.model_names(bob=True)
    if name not in names:
        raise ValueError(f"unknown BoB model {name!r}; choose {', '.join(names)}")
    return catalogue.model(name)


def default_y(model: str) -> float:
    """The BoB's COM height y~ (m) unless told otherwise: the model's ``lip_y0`` (the paper's
    home COM height, lowered to the LIP's)."""
    return custom_numeric(load_model(model), "lip_y0")


def transcription_options(model: str) -> dict:
    """Keyword arguments of :class:`Transcription` for ``model``'s BoB (by its family)."""
    return dict(TRANSCRIPTION[bob_model(model).family])


@dataclass(frozen=True)
class BobConfig:
    """Settings of one BoB sweep."""

    model: str
    spacing: float = DEFAULT_SPACING
    y: float | None = None  # COM height y~; None: the model's (:func:`default_y`)
    n_intervals: int | None = None  # default per model family
    x_range: tuple[float, float] | None = None  # search range for x~; default: the catalogue's
    stop_after: int = 2
    max_points: int | None = None  # cap per chain (small test BoBs)
    extend: bool = False  # velocity continuation of the whole-body optima (:func:`extend`)
    # the whole-body problem's options (see WholeBodyProblem; the LIP has none of them)
    torque_model: str = DEFAULT_TORQUE_MODEL
    initial_momentum: str = DEFAULT_INITIAL_MOMENTUM
    initial_foot: str | None = None  # None: the problem's default for the initial momentum
    profile: str = "paper"  # contact profile (bobgym.models.stance): the paper's reproduction

    def __post_init__(self) -> None:
        if not self.spacing > 0:
            raise ValueError(f"spacing must be > 0, got {self.spacing}")
        bob_model(self.model)
        check_torque_model(self.torque_model)
        contact_profile(self.profile)
        momentum, foot = initial_state(self.initial_momentum, self.initial_foot)
        object.__setattr__(self, "initial_foot", foot)
        if self.y is None:
            object.__setattr__(self, "y", default_y(self.model))

    @property
    def family(self) -> str:
        return catalogue.model(self.model).family

    def options(self) -> dict:
        """The :class:`Transcription` keyword arguments of this sweep."""
        options = transcription_options(self.model)
        return {**options, "n_intervals": self.n_intervals or options["n_intervals"]}

    def problem_options(self) -> dict:
        """Keyword arguments of the model's BoB problem (none for the LIP)."""
        if self.family != catalogue.WHOLE_BODY:
            return {}
        return {f: getattr(self, f) for f in PROBLEM_OPTIONS}

    @property
    def extension(self) -> tuple[float, int] | None:
        """``(step, bisections)`` of the velocity continuation; None: none."""
        return EXTENSION[self.family] if self.extend else None


#: the whole-body problem's options that a dataset row records
PROBLEM_OPTIONS = ("torque_model", "initial_momentum", "initial_foot", "profile")


def make_problem(name: str, **options: float | str) -> BobProblem:
    """The BoB problem of a named model, built from its MJCF by its family (``options``: whole
    body only, see :class:`~bobgym.labelers.ocp.wholebody.WholeBodyProblem`)."""
    return PROBLEMS[bob_model(name).family](load_model(name), **options)


def _options(cfg: BobConfig) -> dict:
    """Every :data:`PROBLEM_OPTIONS` field of a dataset row: the problem's, None for the LIP."""
    return {f: cfg.problem_options().get(f) for f in PROBLEM_OPTIONS}


def check_options(rows: list[dict], cfg: BobConfig, where: Path) -> None:
    """A one-line ValueError unless every row was solved with ``cfg``'s problem options."""
    want = cfg.problem_options()
    for r in rows:
        if row_options(r) != want:
            raise ValueError(
                f"{where}: rows solved with {row_options(r)}, not {want}; use another path or "
                "delete it"
            )


def row_options(row: dict) -> dict:
    """The problem options a dataset row was solved with (for rebuilding its problem)."""
    if catalogue.model(row["model"]).family != catalogue.WHOLE_BODY:
        return {}
    return {f: row[f] for f in PROBLEM_OPTIONS}


def home_x(model: str) -> float:
    """COM x of ``model``'s home posture (:func:`~bobgym.models.posture.home_com`): the BoB grid's
    anchor x0."""
    return float(home_com(load_model(model))[0])


def chains(cfg: BobConfig, home_x: float) -> list[tuple[str, list[list[float]]]]:
    """One job per direction: ``(direction, [forward x~..., backward x~...])``, both legs walking
    outward from the home position (the forward leg starts there)."""
    lo, hi = cfg.x_range or catalogue.model(cfg.model).bob_x_range
    s = cfg.spacing
    fwd = [round(home_x + k * s, 6) for k in range(int(np.floor((hi - home_x) / s)) + 1)]
    bwd = [round(home_x - k * s, 6) for k in range(1, int(np.floor((home_x - lo) / s)) + 1)]
    if cfg.max_points is not None:
        fwd, bwd = fwd[: cfg.max_points], bwd[: cfg.max_points]
    return [(d, [leg for leg in (fwd, bwd) if leg]) for d in ("max", "min")]


def _row(
    cfg: BobConfig,
    x: float,
    direction: str,
    res: PointResult,
    tr: Transcription,
    scale: float | None,
) -> dict:
    return {
        "model": cfg.model,
        "x": float(x),
        "y": float(cfg.y),
        "direction": direction,
        "value": res.value,
        "scale": scale,
        "status": res.status,
        "solve_s": float(res.solve_s),
        "iterations": int(res.iterations),
        "violation": float(res.violation),
        "worst_constraint": res.worst,
        "n_intervals": int(tr.n),
        "horizon": float(tr.problem.horizon),
        "mesh_power": float(tr.mesh_power),
        "model_hash": model_hash(cfg.model),
        "version": ds.package_version(),
        **_options(cfg),
    }


def run_chain(
    cfg: BobConfig, direction: str, legs: list[list[float]], out: str | None, done: dict
) -> list[dict]:
    """Solve one direction's legs in this process; write each finished point as a part file.

    The first leg starts cold at its first point (home); every leg warm-starts each point from its
    last converged neighbour, later legs from the first leg's first point.
    """
    problem = make_problem(cfg.model, **cfg.problem_options())
    tr = Transcription(problem, **cfg.options())
    extension = cfg.extension
    rows: list[dict] = []
    origin: tuple = (None, None)  # (w, multipliers) of the first point, when it converged
    for i, xs in enumerate(legs):
        w_prev, lam_prev = origin if i else (None, None)
        misses = 0
        for j, x in enumerate(xs):
            k = (cfg.model, round(x, 4), round(cfg.y, 4), direction)
            if k in done:  # resume: reuse the finished row (and its trajectory as warm start)
                row, w = done[k]
                res = None
            else:
                res = _solve_point(tr, x, cfg.y, direction, w_prev, lam_prev)
                best, scale = res, None
                if extension is not None and res.status == "ok":
                    best, scale = extend(tr, res, *extension)
                row = _row(cfg, x, direction, best, tr, scale)
                if out is not None:
                    traj = {f: row[f] for f in ("model", "x", "y", "direction")}
                    ds.write_part(Path(out), row, {**traj, "nv": problem.nv, "w": best.w.tolist()})
                w = res.w  # the neighbour's warm start is IPOPT's own optimum
            rows.append(row)
            if row["status"] == "ok" and w is not None:
                w_prev = np.asarray(w)
                lam_prev = res.multipliers if res is not None else None
                misses = 0
                if i == 0 and j == 0:
                    origin = (w_prev, lam_prev)
            else:
                misses += 1
                if misses >= cfg.stop_after:
                    break
    return rows


def _solve_point(
    tr: Transcription,
    x: float,
    y: float,
    direction: str,
    w_prev: np.ndarray | None,
    lam_prev: Pair | None,
) -> PointResult:
    """One BoB point, warm-started from a neighbour when there is one. A warm start that fails
    other than by IPOPT's local infeasibility is retried once (monotone barrier from the
    neighbour's multipliers, else cold): in the sweeps of docs/labeler.md retries rescued 5 of 10
    points after ``max_iter`` or a failed re-check and none of 12 after ``infeasible``."""
    res = tr.solve(x, y, direction, w_prev, lam_prev)
    if res.status in ("ok", "infeasible") or w_prev is None:
        return res
    if lam_prev is not None:
        retry = tr.solve(x, y, direction, w_prev, lam_prev, monotone=True)
    else:
        retry = tr.solve(x, y, direction, None)
    retry.solve_s += res.solve_s
    retry.iterations += res.iterations
    return retry


def _extends(cfg: BobConfig) -> bool:
    return cfg.extension is not None


def extend(
    tr: Transcription, res: PointResult, step: float, bisections: int
) -> tuple[PointResult, float]:
    """Velocity continuation of a solved point: ``(result, scale)``.

    IPOPT's optimum is local, and the acceleration regularisation in its objective trades initial
    velocity for smoothness, so the optimum's initial state still has room: its generalised
    velocities are scaled by ``s = 1 + step, 1 + 2 step, ...`` (the COM position, posture, lean
    and flat-foot conditions stay; the COM velocity scales with them) and a recovery from exactly
    that state is solved (:meth:`~bobgym.labelers.ocp.transcription.Transcription.solve_from`,
    re-checked like every value), until one fails or ``s`` reaches :data:`MAX_SCALE`; the last
    gap is then bisected ``bisections`` times. The result is the recovery from the largest scale
    found (``scale`` 1.0: the optimum itself); its time and iterations include every attempt.
    """
    nv = tr.problem.nv
    q0, qd0 = res.w[:nv], res.w[nv : 2 * nv]
    best, lo, hi = res, 1.0, None
    spent_s, spent_it = 0.0, 0

    def attempt(s: float) -> PointResult | None:
        nonlocal spent_s, spent_it
        trial = tr.solve_from(q0, s * qd0, best.w)
        spent_s, spent_it = spent_s + trial.solve_s, spent_it + trial.iterations
        return trial if trial.status == "ok" else None

    while hi is None and lo + step <= MAX_SCALE + 1e-9:
        trial = attempt(lo + step)
        if trial is None:
            hi = lo + step
        else:
            best, lo = trial, lo + step
    for _ in range(bisections if hi is not None else 0):
        mid = 0.5 * (lo + hi)
        trial = attempt(mid)
        if trial is None:
            hi = mid
        else:
            best, lo = trial, mid
    best.solve_s = res.solve_s + spent_s
    best.iterations = res.iterations + spent_it
    return best, lo


def _run_job(cfg: BobConfig, out: str | None, done: dict, job: tuple) -> list[dict]:
    direction, legs = job
    return run_chain(cfg, direction, legs, out, done)


def run_bob(
    cfg: BobConfig,
    out: Path | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> dict:
    """Run (or resume) a BoB sweep in ``workers`` processes; returns the summary of the issue's
    JSON output."""
    check_workers(workers)
    t0 = time.perf_counter()
    h = model_hash(cfg.model)
    done: dict = {}
    if out is not None:
        rows, trajs = ds.read_all(Path(out), cfg.model, h)
        check_options(rows, cfg, out)  # resuming with other options would mix two problems
        tmap = {ds.key(t): t["w"] for t in trajs}
        done = {ds.key(r): (r, tmap.get(ds.key(r))) for r in rows}
    # resumed rows only count if they belong to this mesh
    options = cfg.options()
    n, power = options["n_intervals"], options.get("mesh_power", 1.0)
    done = {
        k: v
        for k, v in done.items()
        if v[0]["n_intervals"] == n
        and v[0]["mesh_power"] == power
        and (v[0]["status"] != "ok" or (v[0]["scale"] is not None) == _extends(cfg))
    }
    # the grid runs through the home COM x (paper: x0 = 0.001 m for the whole body, 0 for the LIP)
    jobs = chains(cfg, round(home_x(cfg.model), 6))
    outs = str(out) if out is not None else None
    on_result = (lambda rs: progress(len(rs))) if progress else None
    chains_rows = map_tasks(partial(_run_job, cfg, outs, done), jobs, workers, on_result=on_result)
    all_rows = [row for rs in chains_rows for row in rs]
    if out is not None:
        ds.merge_parts(Path(out), cfg.model, h)
    return summarize(cfg, all_rows, time.perf_counter() - t0)


#: where the commands keep and look for BoB datasets: ``runs/<model>.parquet``
DATA_DIR = Path("runs")


def default_dataset(model: str, directory: Path = DATA_DIR) -> Path:
    """The dataset path of ``model``'s BoB in ``directory``: ``<directory>/<model>.parquet``."""
    return Path(directory) / f"{model}.parquet"


def ensure_dataset(
    model: str,
    path: Path,
    y: float | None = None,
    spacing: float = DEFAULT_SPACING,
    workers: int = 1,
    options: dict | None = None,
) -> list[dict]:
    """The rows of ``model``'s BoB dataset at ``path`` (model hash checked), solved there first
    (with ``y``, None: the model's, ``spacing``, ``workers`` and the problem ``options`` of
    :data:`PROBLEM_OPTIONS`, None: the defaults) if it does not exist. With ``options``, an
    existing dataset must have been solved with them."""
    check_workers(workers)
    path = Path(path)
    cfg = BobConfig(model=model, spacing=spacing, y=y, **(options or {}))
    if not path.exists():
        run_bob(cfg, out=path, workers=workers)
    rows = ds.load_dataset(path, model, model_hash(model)).to_pylist()
    if options is not None:
        check_options(rows, cfg, path)
    return rows


def summarize(cfg: BobConfig, rows: list[dict], wall_s: float) -> dict:
    """The ``bobgym bob --json`` object."""
    by_x: dict[float, dict] = {}
    for r in rows:
        p = by_x.setdefault(
            round(r["x"], 6),
            {
                "x": round(r["x"], 6),
                "v_min": None,
                "v_max": None,
                "status_min": None,
                "status_max": None,
            },
        )
        p[f"v_{r['direction']}"] = r["value"]
        p[f"status_{r['direction']}"] = r["status"]
    times = [r["solve_s"] for r in rows]
    return {
        "model": cfg.model,
        "model_hash": model_hash(cfg.model),
        "spacing": cfg.spacing,
        "extend": _extends(cfg),
        **_options(cfg),
        "y": cfg.y,
        "points": [by_x[k] for k in sorted(by_x)],
        "wall_s": wall_s,
        "solves": len(rows),
        "median_solve_s": float(np.median(times)) if times else None,
        "median_iterations": float(np.median([r["iterations"] for r in rows])) if rows else None,
    }
