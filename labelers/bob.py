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

import multiprocessing as mp
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bobgym.labelers import dataset as ds
from bobgym.labelers.ocp.transcription import BobProblem, Transcription
from bobgym.models import load_model, model_hash


@dataclass(frozen=True)
class BobConfig:
    """Settings of one BoB sweep."""

    model: str
    spacing: float = 0.02
    y: float = 1.12
    n_intervals: int | None = None  # default per model
    x_range: tuple[float, float] | None = None  # search range for x~; default per model
    stop_after: int = 2
    max_points: int | None = None  # cap per chain (small test BoBs)
    extend: bool = False  # velocity continuation of the whole-body optima (:func:`extend`)

    def __post_init__(self) -> None:
        if not self.spacing > 0:
            raise ValueError(f"spacing must be > 0, got {self.spacing}")
        if self.model not in ("lip", "flat", "segmented"):
            raise ValueError(f"unknown model {self.model!r}; choose lip, flat or segmented")


#: transcription of each model (see docs/labeler.md): the LIP on a fine uniform mesh; the whole
#: body on a mesh packed towards t = 0 with path constraints also at two interior points per
#: interval, acceleration regularisation 1e-4, and IPOPT's exact Hessian with the constraint
#: Jacobian and Hessian assembled from compiled per-point blocks.
_WHOLE_BODY = {
    "n_intervals": 40,
    "interior_points": 2,
    "mesh_power": 2.0,
    "regularization": 1e-4,
    "tol": 1e-6,
    "max_iter": 400,  # successful solves take 3-600 iterations; beyond the BoB IPOPT wanders
    "expand": True,
    "block_derivatives": True,
}
TRANSCRIPTION = {"lip": {"n_intervals": 300}, "flat": _WHOLE_BODY, "segmented": _WHOLE_BODY}
#: velocity continuation (:func:`extend`, ``BobConfig.extend``) per model: (scale step,
#: bisections); None: never (the LIP's optimum is its analytic bound)
EXTENSION = {"lip": None, "flat": (0.05, 4), "segmented": (0.05, 4)}
MAX_SCALE = 1.5  # the continuation stops here
DEFAULT_INTERVALS = {k: v["n_intervals"] for k, v in TRANSCRIPTION.items()}
DEFAULT_RANGE = {"lip": (-1.3, 1.3), "flat": (-0.6, 0.6), "segmented": (-0.6, 0.6)}


def make_problem(name: str, **margins: float) -> BobProblem:
    """The BoB problem of a named model, built from its MJCF (``margins``: whole body only,
    see :class:`~bobgym.labelers.wholebody.WholeBodyProblem`)."""
    model = load_model(name)
    if name == "lip":
        from bobgym.labelers.ocp.lip_problem import LipProblem

        return LipProblem(model)
    from bobgym.labelers.ocp.wholebody import WholeBodyProblem

    return WholeBodyProblem(model, segmented=(name == "segmented"), **margins)


def chains(cfg: BobConfig, home_x: float) -> list[tuple[str, list[list[float]]]]:
    """One job per direction: ``(direction, [forward x~..., backward x~...])``, both legs walking
    outward from the home position (the forward leg starts there)."""
    lo, hi = cfg.x_range or DEFAULT_RANGE[cfg.model]
    s = cfg.spacing
    fwd = [round(home_x + k * s, 6) for k in range(int(np.floor((hi - home_x) / s)) + 1)]
    bwd = [round(home_x - k * s, 6) for k in range(1, int(np.floor((home_x - lo) / s)) + 1)]
    if cfg.max_points is not None:
        fwd, bwd = fwd[: cfg.max_points], bwd[: cfg.max_points]
    return [(d, [leg for leg in (fwd, bwd) if leg]) for d in ("max", "min")]


def _row(cfg: BobConfig, x: float, direction: str, res, tr: Transcription, scale) -> dict:  # noqa: ANN001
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
    }


def run_chain(
    cfg: BobConfig, direction: str, legs: list[list[float]], out: str | None, done: dict
) -> list[dict]:
    """Solve one direction's legs in this process; write each finished point as a part file.

    The first leg starts cold at its first point (home); every leg warm-starts each point from its
    last converged neighbour, later legs from the first leg's first point.
    """
    problem = make_problem(cfg.model)
    n = cfg.n_intervals or DEFAULT_INTERVALS[cfg.model]
    tr = Transcription(problem, **{**TRANSCRIPTION[cfg.model], "n_intervals": n})
    extension = EXTENSION[cfg.model] if _extends(cfg) else None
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


def _solve_point(tr: Transcription, x: float, y: float, direction: str, w_prev, lam_prev):  # noqa: ANN001, ANN202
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
    return cfg.extend and EXTENSION[cfg.model] is not None


def extend(tr: Transcription, res, step: float, bisections: int):  # noqa: ANN001, ANN201
    """Velocity continuation of a solved point: ``(result, scale)``.

    IPOPT's optimum is local, and the acceleration regularisation in its objective trades initial
    velocity for smoothness, so the optimum's initial state still has room: its generalised
    velocities are scaled by ``s = 1 + step, 1 + 2 step, ...`` (the COM position, posture, lean
    and flat-foot conditions stay; the COM velocity scales with them) and a recovery from exactly
    that state is solved (:meth:`~bobgym.labelers.transcription.Transcription.solve_from`,
    re-checked like every value), until one fails or ``s`` reaches :data:`MAX_SCALE`; the last
    gap is then bisected ``bisections`` times. The result is the recovery from the largest scale
    found (``scale`` 1.0: the optimum itself); its time and iterations include every attempt.
    """
    nv = tr.problem.nv
    q0, qd0 = res.w[:nv], res.w[nv : 2 * nv]
    best, lo, hi = res, 1.0, None
    spent_s, spent_it = 0.0, 0

    def attempt(s: float):  # noqa: ANN202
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


def run_bob(
    cfg: BobConfig,
    out: Path | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> dict:
    """Run (or resume) a BoB sweep; returns the summary of the issue's JSON output."""
    if workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    t0 = time.perf_counter()
    h = model_hash(cfg.model)
    done: dict = {}
    if out is not None:
        rows, trajs = ds.read_all(Path(out), cfg.model, h)
        tmap = {ds.key(t): t["w"] for t in trajs}
        done = {ds.key(r): (r, tmap.get(ds.key(r))) for r in rows}
    # resumed rows only count if they belong to this mesh
    n = cfg.n_intervals or DEFAULT_INTERVALS[cfg.model]
    power = TRANSCRIPTION[cfg.model].get("mesh_power", 1.0)
    done = {
        k: v
        for k, v in done.items()
        if v[0]["n_intervals"] == n
        and v[0]["mesh_power"] == power
        and (v[0]["status"] != "ok" or (v[0]["scale"] is not None) == _extends(cfg))
    }
    # the grid runs through the home COM x (paper: x0 = 0.001 m for the whole body, 0 for the LIP)
    jobs = chains(cfg, round(make_problem(cfg.model).home_x(), 6))
    all_rows: list[dict] = []
    outs = str(out) if out is not None else None
    if workers == 1:
        for d, legs in jobs:
            rs = run_chain(cfg, d, legs, outs, done)
            all_rows += rs
            if progress:
                progress(len(rs))
    else:
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
            futs = [ex.submit(run_chain, cfg, d, legs, outs, done) for d, legs in jobs]
            for f in as_completed(futs):
                rs = f.result()
                all_rows += rs
                if progress:
                    progress(len(rs))
    if out is not None:
        ds.merge_parts(Path(out), cfg.model, h)
    return summarize(cfg, all_rows, time.perf_counter() - t0)


#: where the commands keep and look for BoB datasets: ``runs/<model>.parquet``
DATA_DIR = Path("runs")


def default_dataset(model: str) -> Path:
    """The default dataset path of ``model``'s BoB."""
    return DATA_DIR / f"{model}.parquet"


def ensure_dataset(
    model: str, path: Path, y: float = 1.12, spacing: float = 0.02, workers: int = 1
) -> list[dict]:
    """The rows of ``model``'s BoB dataset at ``path`` (model hash checked), solved there first
    (with ``y``, ``spacing`` and ``workers``) if it does not exist."""
    path = Path(path)
    if not path.exists():
        run_bob(BobConfig(model=model, spacing=spacing, y=y), out=path, workers=workers)
    return ds.load_dataset(path, model, model_hash(model)).to_pylist()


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
        "y": cfg.y,
        "points": [by_x[k] for k in sorted(by_x)],
        "wall_s": wall_s,
        "solves": len(rows),
        "median_solve_s": float(np.median(times)) if times else None,
        "median_iterations": float(np.median([r["iterations"] for r in rows])) if rows else None,
    }
