"""Balanced, steppable and falling COM states: the stepping boundaries' sweep, dataset and labels.

One *label set* is a model, a stance foot, a step length, a swing-foot position and the arms'
condition (free or locked). For each COM position ``x`` on a grid it holds (Peng, Mummolo & Kim
2020; :mod:`bobgym.labelers.ocp.stepping`, :mod:`bobgym.labelers.ocp.lip_step`):

* ``ss``: the single-support BSB, ``[v_min, v_max]`` with the swing foot where it is;
* ``ds``: the double-support BSB at the step length, ``[v_min, v_max]``;
* ``sub``: the paper's steppable boundary, ``v_max`` (the footed LIP's is unbounded);
* ``cb1``: the one-step capture boundary, ``v_max``; forward steps only, so its lower limit is
  the single support's.

A COM state of single support (x, v) is ``balanced`` inside the SS BSB, ``steppable`` outside it
with v up to CB1's v_max, ``falling`` otherwise, and ``unknown`` where a boundary it depends on
has no value at that x (a solver failure is never a label). Each (boundary, direction) is one job:
a chain over x walking outward from the home COM, warm-started from its last converged neighbour
(a two-legged chain's first DS or CB1 point by a continuation, an upright-trunk point by
tightening the trunk's bound from the free optimum, and a point whose warm solve fails cold, the
same way), stopping after ``stop_after`` points without a value; an optimum that fails the
re-check is polished 1 % inwards. Jobs run in processes and write one part file per point
(resumable, warm from the stored points, :mod:`bobgym.labelers.dataset`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cache, partial
from pathlib import Path

import numpy as np
import pyarrow as pa

from bobgym import catalogue
from bobgym.labelers import dataset as ds
from bobgym.labelers.analysis.capture import sub as lip_sub
from bobgym.labelers.analysis.lip import lip_params_from_model
from bobgym.labelers.ocp import ipopt_options
from bobgym.labelers.ocp.from_state import check_trunk_pitch
from bobgym.labelers.ocp.lip_step import LipStepProblem
from bobgym.labelers.ocp.stepping import MIN_SWING_TIME, SPLIT, TOUCHDOWN, StepProblem
from bobgym.labelers.ocp.transcription import POLISH, PointResult, Transcription
from bobgym.models import custom_numeric, load_model, model_hash
from bobgym.models.posture import home_com
from bobgym.parallel import check_workers, map_tasks

BOUNDARIES = {"ss": ("max", "min"), "ds": ("max", "min"), "sub": ("max",), "cb1": ("max",)}
SIGN = {"max": 1.0, "min": -1.0}
LABELS = ("balanced", "steppable", "falling", "unknown")
ARMS = ("free", "locked")
ARM_JOINTS = ("shoulder", "elbow", "wrist")
STEP_FAMILIES = (catalogue.TWO_LEG, catalogue.LIP)
#: the label sets measured for docs/stepping.md, shipped for the report (steps/README.md)
SHIPPED = Path(__file__).resolve().parent / "steps"
#: transcription per model family (normalised time; see docs/ground_truth.md)
TRANSCRIPTION = {
    catalogue.LIP: {"n_intervals": 200, "interior_points": 2, "mesh_power": 1.5, "expand": True},
    catalogue.TWO_LEG: {
        "n_intervals": 40,
        "interior_points": 2,
        "mesh_power": 2.0,
        # the standing BoB's 1e-4 in physical time: the spline runs in tau = t / T, T = 3 s
        "regularization": 1e-4 / 27,
        "tol": 1e-6,
        "max_iter": 500,
        "expand": True,
        "block_derivatives": True,
        # IPOPT's adaptive barrier: the monotone one stalls at mu = 1e-7 on these cold starts
        "ipopt": {"ipopt.mu_strategy": "adaptive"},
    },
}

#: the DS continuation's first step length, as a fraction of the foot's length (:func:`ladder`)
DS_FIRST_RUNG = 1 / 32  # DARwIn: 4.9 mm, then 9.8, 19.6, 39.1 mm and the step
#: a failed rung of the continuation is tried again halfway from the last one this many times
DS_HALVINGS = 2
#: a solve that spends its CPU budget (``StepConfig.max_solve_s``) ends its point: no retry
SPENT = "max_time"
#: s: a two-legged CB1 chain's first point is solved cold with this shortest swing first, then
#: with the label set's, warm from it (:func:`cb1_continuation`; DARwIn: docs/stepping.md)
CB1_FIRST_SWING = 0.15
#: rad: the upright-trunk continuation's step of the trunk-pitch bound (:func:`trunk_continuation`;
#: DARwIn's CB1 at the home COM, from its free optimum's 124 deg to 60 deg: docs/stepping.md)
TRUNK_RUNG = np.radians(10.0)

STEP_SCHEMA = pa.schema(
    [
        ("model", pa.string()),
        ("boundary", pa.string()),  # ss | ds | sub | cb1
        ("x", pa.float64()),
        ("y", pa.float64()),
        ("direction", pa.string()),  # max | min
        ("value", pa.float64()),  # the extreme initial COM x-velocity; null unless status ok
        ("horizon_s", pa.float64()),  # the optimum's horizon (sub: t_step)
        ("status", pa.string()),
        ("solve_s", pa.float64()),
        ("iterations", pa.int64()),
        ("violation", pa.float64()),
        ("worst_constraint", pa.string()),
        ("stance", pa.string()),
        ("step_length", pa.float64()),
        ("swing_dx", pa.float64()),
        ("swing_dz", pa.float64()),
        ("arms", pa.string()),
        ("min_swing_time", pa.float64()),
        ("trunk_pitch", pa.float64()),  # rad: the upright-trunk variant's bound (null: none)
        ("torque_model", pa.string()),
        ("n_intervals", pa.int64()),
        ("mesh_power", pa.float64()),
        ("model_hash", pa.string()),
        ("version", pa.string()),
    ]
)
#: the options a label set is made of: resuming with other values would mix two label sets
SET_OPTIONS = (
    "stance", "step_length", "swing_dx", "swing_dz", "arms", "min_swing_time", "trunk_pitch",
)  # fmt: skip
#: the set options all the sets of one combined file share (the swing foot differs: DS has none)
COMBINED_OPTIONS = tuple(k for k in SET_OPTIONS if not k.startswith("swing"))


@dataclass(frozen=True)
class StepConfig:
    """Settings of one label set's sweep."""

    model: str
    step_length: float
    swing: tuple[float, float] = (0.0, 0.0)  # the swing ankle from the stance ankle (dx, dz)
    stance: str = "r"
    arms: str = "free"
    min_swing_time: float = MIN_SWING_TIME
    spacing: float | None = None  # default: a tenth of the foot length
    x_range: tuple[float, float] | None = None  # default: from the soles
    boundaries: tuple[str, ...] = tuple(BOUNDARIES)
    stop_after: int = 2
    max_points: int | None = None
    n_intervals: int | None = None
    torque_model: str | None = None  # None: the model's own (models.strength)
    trunk_pitch: float | None = None  # rad: the upright-trunk variant (None: no bound)
    max_solve_s: float | None = None  # IPOPT's CPU budget per solve (None: none): SPENT
    extra: dict = field(default_factory=dict)  # more problem keywords (tests)

    def __post_init__(self) -> None:
        family = catalogue.model(self.model).family
        if family not in STEP_FAMILIES:
            raise ValueError(
                f"model {self.model!r} cannot step; stepping models: {', '.join(stepping_models())}"
            )
        if not np.isfinite(self.step_length) or self.step_length < 0:
            raise ValueError(f"step_length must be a finite length >= 0, got {self.step_length}")
        if self.arms not in ARMS:
            raise ValueError(f"arms must be free or locked, not {self.arms!r}")
        unknown = [b for b in self.boundaries if b not in BOUNDARIES]
        if unknown:
            raise ValueError(f"unknown boundaries {unknown}; choose from {', '.join(BOUNDARIES)}")
        if family == catalogue.LIP and (self.arms != "free" or any(self.swing)):
            raise ValueError(
                "the footed LIP has no arms and a massless swing foot: no swing or arms"
            )
        if self.spacing is not None and not self.spacing > 0:
            raise ValueError(f"spacing must be > 0, got {self.spacing}")
        check_trunk_pitch(self.trunk_pitch, family == catalogue.TWO_LEG)
        ipopt_options.cpu_budget(self.max_solve_s)

    @property
    def family(self) -> str:
        return catalogue.model(self.model).family

    def options(self) -> dict:
        out = dict(TRANSCRIPTION[self.family])
        if self.n_intervals is not None:
            out["n_intervals"] = self.n_intervals
        return ipopt_options.with_cpu_budget(out, self.max_solve_s)

    def grid_spacing(self) -> float:
        return self.spacing or round(custom_numeric(load_model(self.model), "foot_fl") / 10, 4)

    def set_options(self) -> dict:
        return {
            "stance": self.stance, "step_length": float(self.step_length),
            "swing_dx": float(self.swing[0]), "swing_dz": float(self.swing[1]),
            "arms": self.arms, "min_swing_time": float(self.min_swing_time),
            "trunk_pitch": None if self.trunk_pitch is None else float(self.trunk_pitch),
        }  # fmt: skip


def stepping_models() -> list[str]:
    """The models with stepping problems: the two-legged ones and the footed LIP."""
    return [m.name for m in catalogue.MODELS if m.family in STEP_FAMILIES]


def make_problem(cfg: StepConfig, kind: str, symmetric: bool = False):
    """The problem of one boundary of a label set (``symmetric``: the two-legged DS problem
    with the legs tied, feet side by side: the continuation's start, :func:`ds_continuation`)."""
    model = load_model(cfg.model)
    if cfg.family == catalogue.LIP:
        return LipStepProblem(model, kind, min_swing_time=cfg.min_swing_time, **cfg.extra)
    lock = ()
    if cfg.arms == "locked":
        lock = tuple(
            model.joint(j).name
            for j in range(model.njnt)
            if model.joint(j).name.startswith(ARM_JOINTS)
        )
    return StepProblem(
        model, kind, stance=cfg.stance, lock=lock, torque_model=cfg.torque_model,
        min_swing_time=cfg.min_swing_time, symmetric=symmetric, trunk_pitch=cfg.trunk_pitch,
        **cfg.extra,
    )  # fmt: skip


def transcription(cfg: StepConfig, problem) -> Transcription:
    pulse = TOUCHDOWN if problem.kind == "cb1" else None
    return Transcription(problem, pulse=pulse, **cfg.options())


def parameters(cfg: StepConfig, problem, x: float) -> np.ndarray:
    if cfg.family == catalogue.LIP:
        return problem.parameters(x, cfg.step_length)
    return problem.parameters(x, cfg.swing, cfg.step_length)


def chains(cfg: StepConfig) -> list[tuple[str, str, list[list[float]]]]:
    """One job per (boundary, direction): ``(boundary, direction, [forward x, backward x])``,
    on one grid of spacing ``s`` through the home COM x; a chain walks out from the grid point
    nearest its rest posture's COM x: the home COM's, and for ``ds`` the support's middle (the
    human's DS states at 0.55 m have no posture at the home COM x; docs/stepping.md), a
    two-legged DS chain within :func:`ds_reach`."""
    model = load_model(cfg.model)
    x0 = round(float(home_com(model)[0]), 6)
    fl, hl = custom_numeric(model, "foot_fl"), custom_numeric(model, "foot_hl")
    lo, hi = cfg.x_range or (-hl - fl, cfg.step_length + 2 * fl - hl)
    s = cfg.grid_spacing()
    n_lo, n_hi = int(np.floor((x0 - lo) / s)), int(np.floor((hi - x0) / s))
    jobs = []
    for b in cfg.boundaries:
        if cfg.family == catalogue.LIP and b == "sub":
            continue  # unbounded: the closed form (capture.sub)
        k_lo, k_hi = -n_lo, n_hi
        reach = ds_reach(cfg) if b == "ds" else None
        if reach is not None:  # no DS state outside it
            a, z = reach
            k_lo = max(k_lo, int(np.ceil((a - x0) / s)))
            k_hi = min(k_hi, int(np.floor((z - x0) / s)))
        k0 = min(max(round(cfg.step_length / 2 / s), k_lo), k_hi) if b == "ds" else 0
        fwd = [round(x0 + k * s, 6) for k in range(k0, k_hi + 1)]
        bwd = [round(x0 + k * s, 6) for k in range(k0 - 1, k_lo - 1, -1)]
        if cfg.max_points is not None:
            fwd, bwd = fwd[: cfg.max_points], bwd[: cfg.max_points]
        for d in BOUNDARIES[b]:
            jobs.append((b, d, [leg for leg in (fwd, bwd) if leg]))
    return jobs


def _row(cfg: StepConfig, kind: str, x: float, y: float, direction: str, res: PointResult,
         tr: Transcription) -> dict:  # fmt: skip
    horizon = float(res.w[tr.problem.coordinate_names.index("T")])
    return {
        "model": cfg.model, "boundary": kind, "x": float(x), "y": float(y),
        "direction": direction, "value": res.value, "horizon_s": horizon, "status": res.status,
        "solve_s": float(res.solve_s), "iterations": int(res.iterations),
        "violation": float(res.violation), "worst_constraint": res.worst,
        **cfg.set_options(), "torque_model": _torque_model(tr.problem),
        "n_intervals": int(tr.n), "mesh_power": float(tr.mesh_power),
        "model_hash": model_hash(cfg.model), "version": ds.package_version(),
    }  # fmt: skip


def _torque_model(problem) -> str:
    strength = getattr(problem, "strength", None)
    return strength.torque_model if strength is not None else "constant"


def solve_point(tr: Transcription, par: np.ndarray, direction: str, warm) -> PointResult:
    """One point, warm-started from a neighbour's result ``warm`` when there is one; a cold
    solve stopped by IPOPT's iteration limit goes on once from its last iterate with the warm
    options and no multipliers (a fresh barrier at a small mu: the human's cold DS ends at
    0.55 m, each 500 iterations short, converge in 87 and 121 more; docs/stepping.md); a failed
    warm start other than by local infeasibility is retried with the monotone barrier, and an
    optimum that fails the re-check is polished (:func:`polish`); a solve that spends its CPU
    budget ends the point (SPENT)."""
    problem = tr.problem
    nz = 3 * problem.nv
    free = (np.full(nz, -np.inf), np.full(nz, np.inf))
    sign = SIGN[direction]
    if warm is None:
        w0 = problem.guess(par[0], par[1], tr.t, par)
        res = tr.solve_state(par, sign, free, w0)
        if res.status == "max_iter":
            fresh = (np.zeros(tr.lbw.size), np.zeros(tr.lbg.size))
            res = tr.solve_state(par, sign, free, res.w, fresh).after(res)
    else:
        res = tr.solve_state(par, sign, free, warm.w, warm.multipliers)
        if res.status not in ("ok", "infeasible", SPENT) and warm.multipliers is not None:
            # (without multipliers a retry would be the same solve again)
            retry = tr.solve_state(par, sign, free, warm.w, warm.multipliers, monotone=True)
            res = retry.after(res)
    return polish(tr, par, direction, res) if res.status == "failed_check" else res


def polish(tr: Transcription, par: np.ndarray, direction: str, res: PointResult) -> PointResult:
    """An optimum ``res`` that failed the re-check between points, polished: a recovery from its
    own initial posture with the joints' rates scaled so that the initial COM x-velocity moves
    1 - POLISH of its size inwards (the COM velocity, its vertical part and the angular momentum
    are linear in the rates at a fixed posture, so the other initial rows still hold), the
    horizon kept, the smoothness objective alone, warm from it. Its value is the label (a bound
    within 1 %, on the safe side), also where IPOPT stops at its iteration limit on an iterate
    that passes the re-check (a feasibility question; docs/stepping.md). It carries the
    optimum's multipliers, for the neighbours' warm starts (its own are of another objective)."""
    problem, v = tr.problem, res.objective_velocity
    sign = SIGN[direction]
    if v == 0.0:
        return res
    c = (v - sign * (1.0 - POLISH) * abs(v)) / v  # the rates' factor
    nv = problem.nv
    force = [problem.coordinate_names.index(n) for n in SPLIT if n in problem.coordinate_names]
    state = np.setdiff1d(np.arange(nv), force)  # the joints (and the constant coordinates)
    lo, hi = np.full(3 * nv, -np.inf), np.full(3 * nv, np.inf)
    lo[state] = hi[state] = res.w[state]
    lo[nv + state] = hi[nv + state] = c * res.w[nv + state]
    polished = tr.solve_state(par, 0.0, (lo, hi), res.w)
    if polished.status == "max_iter" and polished.violation <= 1.0:
        # a feasibility question: an iterate that passes the independent re-check is a verified
        # recovery, whatever IPOPT's optimality test of the smoothness objective says
        polished.status, polished.value = "ok", polished.objective_velocity
    if polished.status == SPENT:
        return polished.after(res)  # the budget ends the point (SPENT)
    if polished.status != "ok":
        return res.after(polished)  # the optimum's failure stands
    polished = polished.after(res)
    polished.multipliers = res.multipliers
    return polished


def ladder(cfg: StepConfig) -> list[float]:
    """The step lengths of the DS continuation: from DS_FIRST_RUNG of the foot's length, doubling,
    to the label set's (measured on DARwIn: docs/stepping.md)."""
    model = load_model(cfg.model)
    first = (custom_numeric(model, "foot_fl") + custom_numeric(model, "foot_hl")) * DS_FIRST_RUNG
    rungs = [first * 2**k for k in range(64) if first * 2**k < cfg.step_length]
    return rungs + [cfg.step_length]


def ds_continuation(
    cfg: StepConfig, tr: Transcription, par: np.ndarray, direction: str
) -> PointResult:
    """A cold start of the two-legged DS problem at ``par``: the tied problem with the feet side
    by side (which converges cold), then the untied one at each :func:`ladder` step length (each
    at its own reference height, the last at ``par``), warm from the last that converged; a rung
    that fails is tried again halfway from there, up to DS_HALVINGS times in a row (one that
    spent its CPU budget not), then ends it with its status (the time of every solve counted).
    Along the ladder the COM keeps its offset from the support's middle (at ``par``'s x and
    step length)."""
    x = float(par[0]) - cfg.step_length / 2  # the COM x of step 0

    def at(sl: float) -> float:
        return x + sl / 2

    tied = make_problem(cfg, "ds", symmetric=True)
    tied_tr = transcription(cfg, tied)
    res = solve_point(tied_tr, tied.parameters(at(0.0), cfg.swing, 0.0), direction, None)
    if res.multipliers is not None:  # on the rows the two problems share
        res.multipliers = tr.carry_multipliers(tied_tr, res.multipliers)
    spent_s, iterations = res.solve_s, res.iterations
    rungs, k, last, halvings = ladder(cfg), 0, 0.0, 0
    while res.status == "ok" and k < len(rungs):
        sl = rungs[k]
        rung = par if sl == cfg.step_length else tr.problem.parameters(at(sl), cfg.swing, sl)
        trial = solve_point(tr, rung, direction, res)
        spent_s, iterations = spent_s + trial.solve_s, iterations + trial.iterations
        if trial.status == "ok":
            res, last, k, halvings = trial, sl, k + 1, 0
        elif halvings < DS_HALVINGS and trial.status != SPENT:
            rungs.insert(k, (last + sl) / 2)
            halvings += 1
        else:
            res = trial
    res.solve_s, res.iterations = spent_s, iterations
    return res


def cb1_continuation(
    cfg: StepConfig, tr: Transcription, par: np.ndarray, direction: str
) -> PointResult:
    """A cold start of the two-legged CB1 problem at ``par``: with the swing's minimum
    CB1_FIRST_SWING first (cold), then the label set's warm from it (the same rows: only the
    horizon's lower bound differs); a failed first solve ends it with its status. The time of
    both solves is counted."""
    if cfg.min_swing_time <= CB1_FIRST_SWING:
        return solve_point(tr, par, direction, None)
    short = make_problem(replace(cfg, min_swing_time=CB1_FIRST_SWING), "cb1")
    first = solve_point(transcription(cfg, short), par, direction, None)
    if first.status != "ok":
        return first
    return solve_point(tr, par, direction, first).after(first)


def trunk_continuation(
    cfg: StepConfig, tr: Transcription, par: np.ndarray, kind: str, direction: str,
    continuation: bool = True,
) -> PointResult:  # fmt: skip
    """A cold start of the upright-trunk variant (``cfg.trunk_pitch``) at ``par``: the point
    without the bound by its own :func:`cold_start`, then the bound from that optimum's largest
    trunk pitch down to the label set's in TRUNK_RUNG steps, each solve warm from the last (its
    multipliers carried onto the bound's rows), the last at ``cfg.trunk_pitch``; a failed solve
    ends it with its status (the time of every solve counted). A cold start with the bound on
    ended at the iteration limit where this converges (DARwIn's CB1 at home: docs/stepping.md)."""
    free_cfg = replace(cfg, trunk_pitch=None)
    last_tr = transcription(free_cfg, make_problem(free_cfg, kind))
    res = cold_start(free_cfg, last_tr, par, kind, direction, continuation)
    if res.status != "ok":
        return res
    reached = tr.path_extreme(res.w, "trunk pitch")  # rad, the free optimum's
    rungs = [reached - TRUNK_RUNG * k for k in range(1, int(reached / TRUNK_RUNG) + 1)]
    for bound in [b for b in rungs if b > cfg.trunk_pitch] + [cfg.trunk_pitch]:
        rung_cfg = replace(cfg, trunk_pitch=bound)
        rung_tr = tr if bound == cfg.trunk_pitch else transcription(
            rung_cfg, make_problem(rung_cfg, kind))  # fmt: skip
        res.multipliers = rung_tr.carry_multipliers(last_tr, res.multipliers)
        res, last_tr = solve_point(rung_tr, par, direction, res).after(res), rung_tr
        if res.status != "ok":
            break
    return res


def cold_start(
    cfg: StepConfig, tr: Transcription, par: np.ndarray, kind: str, direction: str,
    continuation: bool = True,
) -> PointResult:  # fmt: skip
    """A point's solve with no neighbour to start from: by IPOPT from the transcription's own
    initial guess, except a two-legged model's CB1 point (by its continuation) and DS point
    (directly, and where that fails and ``continuation`` by its continuation: the human's DS
    converges directly at 0.55 m, its continuation stalls at a few mm; DARwIn's, by the
    continuation only before the start postures of 2026-12-25, now directly too;
    docs/stepping.md), and a two-legged upright-trunk point (by :func:`trunk_continuation`)."""
    two_legs = cfg.family == catalogue.TWO_LEG
    if two_legs and cfg.trunk_pitch is not None:
        return trunk_continuation(cfg, tr, par, kind, direction, continuation)
    if two_legs and kind == "cb1":
        return cb1_continuation(cfg, tr, par, direction)
    res = solve_point(tr, par, direction, None)
    ladder_next = continuation and two_legs and kind == "ds" and cfg.step_length
    if res.status in ("ok", SPENT) or not ladder_next:
        return res
    return ds_continuation(cfg, tr, par, direction).after(res)


def chain_point(
    cfg: StepConfig, tr: Transcription, par: np.ndarray, kind: str, direction: str,
    warm: PointResult | None,
) -> PointResult:  # fmt: skip
    """A chain's point: warm from its neighbour's optimum ``warm``, and by :func:`cold_start`
    where there is none or the warm solve fails (a neighbour's optimum can lead IPOPT astray
    where its own start does not: DARwIn's SS min 1 cm behind home, docs/stepping.md), without
    the DS continuation then (the chain's first point had its chance at it, and the human's
    stalls at a few mm after 1164 s); the time of every attempt counted. A solve that spends
    its CPU budget ends the point ``max_time`` (SPENT: no label; a resumed set keeps it)."""
    if warm is None:
        return cold_start(cfg, tr, par, kind, direction)
    res = solve_point(tr, par, direction, warm)
    if res.status in ("ok", SPENT):
        return res
    return cold_start(cfg, tr, par, kind, direction, continuation=False).after(res)


def run_chain(cfg: StepConfig, out: str | None, done: dict, job: tuple) -> list[dict]:
    """One (boundary, direction) job in this process; each finished point a part file. A point
    of this run that failed next to a converged one it was not started from (the chain's cold
    first point, once its legs have converged around it) is solved once more, warm from that
    neighbour (:func:`refill`)."""
    kind, direction, legs = job
    problem = make_problem(cfg, kind)
    tr = transcription(cfg, problem)
    base = parameters(cfg, problem, legs[0][0])  # the sampled COM height y is the label set's
    y = base[1]

    def write(x: float, row: dict, res: PointResult) -> None:
        if out is not None:
            traj = {"model": cfg.model, "x": float(x), "y": float(y),
                    "direction": f"{kind}:{direction}", "nv": problem.nv,
                    "w": res.w.tolist()}  # fmt: skip
            ds.write_part(Path(out), row, traj, STEP_SCHEMA)

    rows: dict[float, dict] = {}
    converged: dict[float, PointResult] = {}  # x: a warm start for the neighbours
    started: dict[float, float | None] = {}  # x of this run's point: the x it was warm from
    origin = None
    for i, xs in enumerate(legs):
        warm, misses = (origin if i else None), 0
        for j, x in enumerate(xs):
            k = (cfg.model, round(x, 4), round(y, 4), f"{kind}:{direction}")
            if k in done:
                row, w = done[k]
                res = _stored(row, w, tr)
            else:
                started[x] = None if warm is None else warm[0]
                res = chain_point(cfg, tr, _with_x(problem, base, x), kind, direction,
                                  None if warm is None else warm[1])  # fmt: skip
                row = _row(cfg, kind, x, y, direction, res, tr)
                write(x, row, res)
                if res.status != "ok":
                    res = None
            if res is not None:
                converged[x], warm = res, (x, res)
                if i == 0 and j == 0:
                    origin = warm
            rows[x] = row
            misses = 0 if row["status"] == "ok" else misses + 1
            if misses >= cfg.stop_after:
                break
    for x, res in refill(tr, base, direction, rows, converged, started):
        rows[x] = _row(cfg, kind, x, y, direction, res, tr)
        write(x, rows[x], res)
    return [rows[x] for leg in legs for x in leg if x in rows]


def refill(
    tr: Transcription, base: np.ndarray, direction: str, rows: dict, converged: dict,
    started: dict,
) -> list[tuple[float, PointResult]]:  # fmt: skip
    """The failed points of this run (``started``: x to the x it was warm from, None if cold;
    not those that spent their budget) solved once more, warm from a converged neighbour on the
    grid that they were not started from (until one converges or spends its budget): ``(x,
    result)`` of those that converge now (their time and iterations include the failed
    attempts'). Measured: DARwIn's SUB at the home COM, the chain's cold first point, failed the
    re-check after its polish (the shoulder's speed 1.01 tolerances over, 683 iterations);
    refilled from the point 1 cm behind it converges to 1.174 m/s in 37 more (docs/stepping.md)."""
    xs = sorted(rows)
    out = []
    for a, x in enumerate(xs):
        if x not in started or rows[x]["status"] in ("ok", SPENT):
            continue
        near = [n for n in xs[max(a - 1, 0) : a + 2] if n in converged and n != started[x]]
        for n in near:
            res = solve_point(tr, _with_x(tr.problem, base, x), direction, converged[n])
            if res.status == "ok":
                res.solve_s += rows[x]["solve_s"]
                res.iterations += rows[x]["iterations"]
                out.append((x, res))
            if res.status in ("ok", SPENT):
                break
    return out


def _stored(row: dict, w: list | None, tr: Transcription) -> PointResult | None:
    """A resumed point as a warm start for its neighbours, or None without one: its stored
    solution and zero multipliers, so that the neighbour starts with the warm options (without
    any, IPOPT's cold barrier from it: DARwIn's DS max 1 cm from its stored middle had not
    converged after 25 min, against 39 iterations, 19 s, with them; docs/stepping.md)."""
    if row["status"] != "ok" or w is None or len(w) != tr.lbw.size:
        return None
    value = float(row["value"])
    zero = (np.zeros(tr.lbw.size), np.zeros(tr.lbg.size))
    return PointResult("ok", value, value, 0.0, 0, row["violation"], row["worst_constraint"],
                       np.asarray(w, dtype=float), zero)  # fmt: skip


def _with_x(problem, par: np.ndarray, x: float) -> np.ndarray:
    out = np.array(par, dtype=float)
    out[0], out[2] = x, problem.lean_sign(x)
    return out


def run_steps(
    cfg: StepConfig,
    out: Path | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> dict:
    """Run (or resume) a label set's sweep in ``workers`` processes: the summary object of
    :func:`summarize`, and its ``rows``."""
    check_workers(workers)
    check_step_length(cfg)
    t0 = time.perf_counter()
    h = model_hash(cfg.model)
    done: dict = {}
    if out is not None:
        rows, trajs = ds.read_all(Path(out), cfg.model, h, STEP_SCHEMA)
        check_set(rows, cfg, Path(out))
        w = {ds.key(t): t["w"] for t in trajs}
        done = {ds.key(r): (r, w.get(ds.key(r))) for r in rows}
    jobs = chains(cfg)
    outs = str(out) if out is not None else None
    on_result = (lambda rs: progress(len(rs))) if progress else None
    results = map_tasks(partial(run_chain, cfg, outs, done), jobs, workers, on_result=on_result)
    rows = [r for rs in results for r in rs]
    if out is not None:
        ds.merge_parts(Path(out), cfg.model, h, STEP_SCHEMA)
    return {**summarize(cfg, rows, time.perf_counter() - t0), "rows": rows}


def ds_reach(cfg: StepConfig) -> tuple[float, float] | None:
    """m: the COM x extent of a two-legged label set's DS states at its sampled COM height
    (:meth:`StepProblem.ds_reach`); None for a set with no such bound (the LIP, feet side by
    side)."""
    if cfg.family != catalogue.TWO_LEG or not cfg.step_length:
        return None
    return _ds_reach(cfg.model, float(cfg.step_length), cfg.stance, cfg.arms)


@cache
def _ds_reach(model: str, step_length: float, stance: str, arms: str) -> tuple[float, float]:
    """Cached (the chains and the summary ask for it): the static postures' rows depend on the
    model, the step, the stance leg and the locked arms alone."""
    problem = make_problem(StepConfig(model, step_length, stance=stance, arms=arms), "ds")
    y = problem.parameters(0.0, (0.0, 0.0), step_length)[1]
    return problem.ds_reach(y, step_length)


@cache
def largest_step(model: str, stance: str = "r", arms: str = "free") -> float:
    """m: a two-legged model's longest step, feet flat (:meth:`StepProblem.largest_step`)."""
    return make_problem(StepConfig(model, 0.0, stance=stance, arms=arms), "ss").largest_step()


def check_step_length(cfg: StepConfig) -> None:
    """Refuse a two-legged label set with a ``ds`` or ``cb1`` boundary at a step length the model
    cannot stand in with both feet flat (:meth:`StepProblem.largest_step`): one line naming it."""
    if cfg.family != catalogue.TWO_LEG or not {"ds", "cb1"} & set(cfg.boundaries):
        return
    reach = largest_step(cfg.model, cfg.stance, cfg.arms)
    if cfg.step_length > reach:
        raise ValueError(
            f"step length {cfg.step_length} m is beyond {cfg.model}'s longest step with both "
            f"feet flat ({reach:.4f} m, its joint ranges): no ds or cb1 boundary exists there; "
            f"take a shorter step or --boundaries ss,sub"
        )


def check_set(rows: list[dict], cfg: StepConfig, where: Path) -> None:
    """Refuse to resume a dataset of another label set (one line naming the option)."""
    want = cfg.set_options()
    for r in rows:
        for k, v in want.items():
            if r[k] != v:
                raise ValueError(
                    f"{where}: holds {k}={r[k]!r}, this sweep has {v!r}; use another --out"
                )


@dataclass
class StepRegions:
    """A label set's boundaries per x: ``{boundary: (v_min, v_max)}`` arrays over ``x`` (NaN where
    no value; ``sub`` and ``cb1`` have no v_min of their own)."""

    model: str
    x: np.ndarray
    bounds: dict[str, tuple[np.ndarray, np.ndarray]]
    options: dict

    def label(self, x: float, v: float) -> str:
        """The 3-class label of a single-support COM state (:data:`LABELS`), interpolating the
        boundaries linearly between grid points (``unknown`` outside the grid or next to a
        failed point)."""
        ss_lo, ss_hi = (self._at(b, x) for b in self.bounds["ss"])
        if np.isnan(ss_lo) or np.isnan(ss_hi):
            return "unknown"
        if ss_lo <= v <= ss_hi:
            return "balanced"
        if v < ss_lo:  # a forward step cannot help a backward fall
            return "falling"
        cb1 = self._at(self.bounds["cb1"][1], x)
        if np.isnan(cb1):
            return "unknown"
        return "steppable" if v <= cb1 else "falling"

    def _at(self, values: np.ndarray, x: float) -> float:
        if not self.x[0] <= x <= self.x[-1]:
            return float("nan")
        return float(np.interp(x, self.x, values))


def regions(rows: list[dict]) -> StepRegions:
    """The boundaries of a label set's rows (one model, one set)."""
    if not rows:
        raise ValueError("no rows: an empty label set")
    xs = np.array(sorted({round(r["x"], 6) for r in rows}))
    bounds = {}
    for b in BOUNDARIES:
        lo, hi = np.full(xs.size, np.nan), np.full(xs.size, np.nan)
        for r in rows:
            if r["boundary"] == b and r["status"] == "ok":
                k = int(np.searchsorted(xs, round(r["x"], 6)))
                (hi if r["direction"] == "max" else lo)[k] = r["value"]
        bounds[b] = (lo, hi)
    first = rows[0]
    if catalogue.model(first["model"]).family == catalogue.LIP:  # no swing dynamics: unbounded
        params = lip_params_from_model(load_model(first["model"]))
        bounds["sub"] = tuple(
            np.asarray(v, float) for v in lip_sub(xs, first["step_length"], params)
        )
    bounds["cb1"] = (bounds["ss"][0], bounds["cb1"][1])
    return StepRegions(first["model"], xs, bounds, {k: first[k] for k in SET_OPTIONS})


def load_steps(path: Path, model: str) -> StepRegions:
    """The regions of a stored label set (a one-line ValueError for a wrong file or model)."""
    table = ds.load_dataset(Path(path), model, model_hash(model), STEP_SCHEMA)
    return regions(table.to_pylist())


def _json_value(v: float) -> float | str | None:
    """A boundary value for JSON: None where there is none, "inf" where it is unbounded."""
    if np.isnan(v):
        return None
    return float(v) if np.isfinite(v) else ("inf" if v > 0 else "-inf")


def summarize(cfg: StepConfig, rows: list[dict], wall_s: float) -> dict:
    """The ``bobgym steps --json`` object."""
    reg = regions(rows) if rows else None
    points = []
    if reg is not None:
        for k, x in enumerate(reg.x):
            p = {"x": float(x)}
            for b, (lo, hi) in reg.bounds.items():
                p[f"{b}_min"], p[f"{b}_max"] = _json_value(lo[k]), _json_value(hi[k])
            points.append(p)
    times = [r["solve_s"] for r in rows]
    reach = ds_reach(cfg) if "ds" in cfg.boundaries else None
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    return {
        "model": cfg.model, "model_hash": model_hash(cfg.model), **cfg.set_options(),
        "spacing": cfg.grid_spacing(), "points": points, "statuses": statuses,
        "ds_reach_m": None if reach is None else [float(v) for v in reach],
        "wall_s": wall_s, "solves": len(rows),
        "median_solve_s": float(np.median(times)) if times else None,
    }  # fmt: skip


def plot(regions: StepRegions, path: Path, title: str | None = None) -> None:
    """The label set's balanced / steppable / falling regions in the (x, xdot) plane (PNG); a
    boundary without a value anywhere is left out (and out of the legend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bobgym.labelers.analysis.step_plots import plot_regions

    keys = {"ss": "ss_bsb", "ds": "ds_bsb", "cb1": "cb1", "sub": "sub"}
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    drawn = {b: v for b, v in regions.bounds.items() if not np.isnan(np.asarray(v, float)).all()}
    plot_regions(ax, regions.x, {keys[b]: v for b, v in drawn.items()})  # a boundary with values
    o = regions.options
    ax.set_title(title or f"{regions.model}: step {o['step_length']} m, arms {o['arms']}")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def region_numbers(regions: StepRegions, home: float) -> dict[str, dict]:
    """Per boundary: the x-extent with a value and the velocity limits at the home COM x (NaN:
    none there) — the numbers the docs and the report quote."""
    out = {}
    for b, (lo, hi) in regions.bounds.items():
        own = hi if b in ("sub", "cb1") else lo  # their lower limit is the single support's
        has = ~np.isnan(hi) | ~np.isnan(own)
        if not has.any():
            continue
        at = int(np.argmin(np.abs(regions.x - home)))
        out[b] = {
            "x_extent": (float(regions.x[has][0]), float(regions.x[has][-1])),
            "v_min_home": float(lo[at]),
            "v_max_home": float(hi[at]),
        }
    return out


def touchdown_s(row: dict) -> float | None:
    """When a SUB or CB1 optimum's swing foot reaches the step (s): the SUB's horizon, CB1's
    touch-down at TOUCHDOWN of its own; None for a balanced region or a point without a value.
    Against ``min_swing_time`` it says whether the shortest swing binds (docs/stepping.md)."""
    if row["status"] != "ok" or row["boundary"] not in ("sub", "cb1"):
        return None
    return row["horizon_s"] * (TOUCHDOWN if row["boundary"] == "cb1" else 1.0)


def combine(model: str, paths: list[Path], out: Path) -> Path:
    """The rows of a model's stored label sets (each of some boundaries, all at one step length
    and arms; their part files too) as one file, for the report (:data:`SHIPPED`); a one-line
    ValueError for a set of another model, stance, step length, arms, shortest swing or trunk
    bound, or two rows of one point."""
    rows: dict[tuple, dict] = {}
    for p in map(Path, paths):
        stored, _ = ds.read_all(p, model, model_hash(model), STEP_SCHEMA)
        if not stored:
            raise ValueError(f"{p}: no label set there")
        for r in stored:
            first = next(iter(rows.values()), r)
            for k in COMBINED_OPTIONS:
                if r[k] != first[k]:
                    raise ValueError(f"{p}: {k} {r[k]!r}, the other sets' {first[k]!r}")
            if ds.key(r) in rows:
                raise ValueError(f"{p}: a second row of {ds.key(r)}")
            rows[ds.key(r)] = r
    ds.atomic_write(pa.Table.from_pylist(list(rows.values()), schema=STEP_SCHEMA), Path(out))
    return Path(out)


def report_section(out: Path, directory: Path = Path("runs")) -> str:
    """Markdown of the stepping label sets (``<model>.steps.parquet`` and
    ``<model>.locked.steps.parquet``) in ``directory``, else the shipped ones (:data:`SHIPPED`),
    their figures written to ``out``; empty if there are none (the report does not compute
    them: ``bobgym steps`` does)."""
    lines = []
    for model in stepping_models():
        for tag in ("", ".locked"):
            name = f"{model}{tag}.steps.parquet"
            path = next((p for p in (Path(directory) / name, SHIPPED / name) if p.exists()), None)
            if path is None:
                continue
            rows = ds.load_dataset(path, model, model_hash(model), STEP_SCHEMA).to_pylist()
            reg = regions(rows)
            figure = f"steps_{model}{tag.replace('.', '_')}.png"
            plot(reg, Path(out) / figure)
            home = float(home_com(load_model(model))[0])
            o = reg.options
            where = " (the shipped sets, bobgym/labelers/steps)" if path.parent == SHIPPED else ""
            lines += [
                f"### {model}: step length {o['step_length']} m, arms {o['arms']}{where}",
                "",
                f"![regions]({figure})",
                "",
                "| boundary | swing ankle (m) | x extent (m) | v_min at home (m/s) | "
                f"v_max at home (m/s) | step reached at home (s; min {o['min_swing_time']}) |",
                "|---|---|---|---|---|---|",
            ]
            at = float(reg.x[np.argmin(np.abs(reg.x - home))])
            for b, n in region_numbers(reg, home).items():
                r = next((r for r in rows if r["boundary"] == b), rows[0])  # the LIP's SUB: none
                top = (q for q in rows if q["boundary"] == b and q["direction"] == "max")
                t = next((touchdown_s(q) for q in top if abs(q["x"] - at) < 1e-6), None)
                lines.append(
                    f"| {b} | ({r['swing_dx']}, {r['swing_dz']}) | {n['x_extent'][0]:.3f} .. "
                    f"{n['x_extent'][1]:.3f} | {n['v_min_home']:.3f} | {n['v_max_home']:.3f} | "
                    f"{'-' if t is None else f'{t:.3f}'} |"
                )
            lines.append("")
    if not lines:
        return ""
    head = ["## Stepping regions (`bobgym steps`)", "", "Balanced (SS BSB), steppable (up to "
            "CB1) and falling COM states of the stepping models' label sets; SUB: the paper's "
            "steppable boundary (docs/stepping.md). Velocities at the grid point nearest the "
            "home COM x (nan: no value there).", ""]  # fmt: skip
    return "\n".join(head + lines)
