"""The push-protocol boundary as data: per canonical lean x~ and direction, the largest impulse J*
of the protocol's trunk pulse from which a recovery exists (``bobgym bob --protocol push``).

The protocol: the model starts at rest in the canonical ankle lean whose COM is at x~ (the lean
joint at an angle, every other joint 0, the foot flat: the state ``bobgym evaluate`` starts from,
:func:`bobgym.models.posture.lean_for_com`), a horizontal force pulse of ``duration`` s acts on
``body`` from t = 0 while the controller acts, and the recovery must reach upright rest within
the horizon without a stance change (:meth:`bobgym.labelers.state.StateLabeler.push_point`: the
pulse is a known force in the dynamics, its size the NLP's variable). The grid is the BoB's
(spacing ``s`` through the home x); each direction is one job walking outward from home, every
point warm-started from its neighbour, a leg stopping after two points without a value.

A dataset row is one (x~, direction) point; :func:`load_push_boundary` reads a dataset into a
:class:`PushBoundary`, the target that ``bobgym evaluate`` scores agents against.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np
import pyarrow as pa

from bobgym import catalogue
from bobgym.labelers import DEFAULT_SPACING
from bobgym.labelers import dataset as ds
from bobgym.models.strength import DEFAULT_TORQUE_MODEL, check_torque_model
from bobgym.parallel import check_workers, map_tasks

#: columns of a push-protocol dataset row (besides those of every label dataset)
PUSH_SCHEMA = pa.schema(
    [
        ("model", pa.string()),
        ("x", pa.float64()),  # x~: COM x of the canonical ankle lean (m)
        ("y", pa.float64()),  # its COM height (m)
        ("direction", pa.string()),  # "max": forward push, "min": backward
        ("value", pa.float64()),  # J*, N s (>= 0), null unless status == "ok"
        ("lean", pa.float64()),  # the lean joint's angle (rad) of the starting posture
        ("lean_joint", pa.string()),
        ("pulse_duration", pa.float64()),  # s
        ("pulse_body", pa.string()),
        ("profile", pa.string()),  # contact profile (bobgym.models.stance.PROFILES)
        ("torque_model", pa.string()),
        ("status", pa.string()),
        ("solve_s", pa.float64()),
        ("iterations", pa.int64()),
        ("violation", pa.float64()),
        ("worst_constraint", pa.string()),
        ("n_intervals", pa.int64()),
        ("horizon", pa.float64()),
        ("mesh_power", pa.float64()),
        ("model_hash", pa.string()),
        ("version", pa.string()),
    ]
)
DIRECTION_SIGN = {"max": 1, "min": -1}


@dataclass(frozen=True)
class PushPoint:
    """One point of the boundary: from the lean at ``x`` (joint ``lean_joint`` at ``lean``,
    at rest), a pulse in ``direction`` (+1 forward, -1 backward) of any impulse up to
    ``impulse`` (J*, N s) is recoverable; ``impulse`` is None unless ``status`` is ``ok``."""

    x: float
    lean: float
    direction: int
    impulse: float | None
    status: str


@dataclass(frozen=True)
class PushBoundary:
    """The push-protocol boundary of one model under one protocol (pulse ``duration`` s on the
    body ``body``) and contact ``profile``; ``points`` sorted by (direction, x)."""

    model: str
    duration: float
    body: str
    lean_joint: str
    profile: str
    points: tuple[PushPoint, ...]

    def impulse(self, x: float, direction: int) -> float | None:
        """J* at the grid point ``x`` (to 0.1 mm) and ``direction``; None if not solved there."""
        for p in self.points:
            if p.direction == direction and abs(p.x - x) < 1e-4:
                return p.impulse
        return None


def default_push_dataset(model: str, directory: Path = Path("runs")) -> Path:
    """Where the commands keep ``model``'s push-protocol boundary: ``runs/<model>.push.parquet``."""
    return Path(directory) / f"{model}.push.parquet"


def load_push_boundary(path: Path, model: str) -> PushBoundary:
    """The boundary in the dataset at ``path`` (model and hash checked; one protocol only)."""
    from bobgym.models import model_hash

    rows = ds.load_dataset(Path(path), model, model_hash(model), PUSH_SCHEMA).to_pylist()
    if not rows:
        raise ValueError(f"{path}: no rows")
    protocols = {
        (r["pulse_duration"], r["pulse_body"], r["lean_joint"], r["profile"]) for r in rows
    }
    if len(protocols) != 1:
        raise ValueError(f"{path}: rows of several protocols {sorted(protocols)}; need one")
    duration, body, joint, profile = protocols.pop()
    points = tuple(
        PushPoint(
            r["x"],
            r["lean"],
            DIRECTION_SIGN[r["direction"]],
            r["value"] if r["status"] == "ok" else None,
            r["status"],
        )  # fmt: skip
        for r in sorted(rows, key=lambda r: (-DIRECTION_SIGN[r["direction"]], r["x"]))
    )
    return PushBoundary(model, duration, body, joint, profile, points)


#: the lean joint of each model family: the envs' ``LEAN_JOINT``
LEAN_JOINTS = {catalogue.WHOLE_BODY: "ankle", catalogue.LIP: "lip_x"}


@dataclass(frozen=True)
class PushConfig:
    """Settings of one push-protocol sweep."""

    model: str
    duration: float = 0.1  # s, the pulse (bobgym evaluate's protocol)
    body: str | None = None  # pushed body; None: the env's (trunk; the LIP's mass)
    profile: str = "env"
    torque_model: str = DEFAULT_TORQUE_MODEL
    spacing: float = DEFAULT_SPACING
    x_range: tuple[float, float] | None = None  # default: the catalogue's BoB range
    max_points: int | None = None  # cap per leg (small test sweeps)
    stop_after: int = 2

    def __post_init__(self) -> None:
        from bobgym.labelers.bob import bob_model
        from bobgym.models.stance import profile

        bob_model(self.model)
        profile(self.profile)
        check_torque_model(self.torque_model)
        if not self.spacing > 0:
            raise ValueError(f"spacing must be > 0, got {self.spacing}")
        if not 0 < self.duration < 1.5:
            raise ValueError(f"pulse duration must be in (0, 1.5) s, got {self.duration}")
        if self.body is None:
            lip = catalogue.model(self.model).family == catalogue.LIP
            object.__setattr__(self, "body", "com" if lip else "trunk")
        import mujoco

        from bobgym.models import load_model

        if mujoco.mj_name2id(load_model(self.model), mujoco.mjtObj.mjOBJ_BODY, self.body) < 0:
            raise ValueError(f"unknown body {self.body!r} for the pulse on model {self.model!r}")

    @property
    def lean_joint(self) -> str:
        return LEAN_JOINTS[catalogue.model(self.model).family]


def grid(cfg: PushConfig) -> list[tuple[float, float]]:
    """``(x~, lean)`` of every grid point the canonical lean reaches, home first, then the
    forward leg, then the backward one (as :func:`bobgym.labelers.bob.chains`)."""
    from bobgym.labelers.bob import BobConfig, chains, home_x
    from bobgym.models import load_model
    from bobgym.models.posture import lean_for_com

    bob = BobConfig(cfg.model, spacing=cfg.spacing, x_range=cfg.x_range, max_points=cfg.max_points)
    legs = chains(bob, round(home_x(cfg.model), 6))[0][1]
    model = load_model(cfg.model)
    bracket = catalogue.env(catalogue.benchmark_env(cfg.model)).lean_bracket
    out = []
    for leg in legs:
        points = [(x, lean_for_com(model, cfg.lean_joint, x, bracket)) for x in leg]
        out.append([(x, lean) for x, lean in points if lean is not None])
    return out


def _row(cfg: PushConfig, x: float, lean: float, y: float, direction: str, res, tr) -> dict:
    from bobgym.models import model_hash

    return {
        "model": cfg.model, "x": float(x), "y": float(y), "direction": direction,
        "value": abs(res.value) if res.status == "ok" else None, "lean": float(lean),
        "lean_joint": cfg.lean_joint, "pulse_duration": cfg.duration, "pulse_body": cfg.body,
        "profile": cfg.profile, "torque_model": cfg.torque_model, "status": res.status,
        "solve_s": float(res.solve_s), "iterations": int(res.iterations),
        "violation": float(res.violation), "worst_constraint": res.worst,
        "n_intervals": int(tr.n), "horizon": float(tr.problem.horizon),
        "mesh_power": float(tr.mesh_power),
        "model_hash": model_hash(cfg.model), "version": ds.package_version(),
    }  # fmt: skip


def run_leg_chain(cfg: PushConfig, out: str | None, done: dict, job: tuple) -> list[dict]:
    """One direction's legs in this process (as the BoB's chains); each point a part file."""
    import mujoco

    from bobgym.labelers.state import StateLabeler
    from bobgym.models.posture import stand

    direction, legs = job
    sign = DIRECTION_SIGN[direction]
    lab = StateLabeler(cfg.model, cfg.profile, cfg.torque_model, cfg.body)
    tr = lab.transcription("impulse", cfg.duration)
    data = mujoco.MjData(lab.mjmodel)
    rows: list[dict] = []
    origin = None
    for i, leg in enumerate(legs):
        warm, misses = (origin if i else None), 0
        for j, (x, lean) in enumerate(leg):
            stand(lab.mjmodel, data, {cfg.lean_joint: lean})
            y = float(data.subtree_com[1][2])
            k = (cfg.model, round(x, 4), round(y, 4), direction)
            if k in done:
                rows.append(done[k])
                misses = 0 if done[k]["status"] == "ok" else misses + 1
                warm = None if done[k]["status"] != "ok" else warm
            else:
                res = lab.push_point(data.qpos.copy(), sign, cfg.duration, warm)
                row = _row(cfg, x, lean, y, direction, res, tr)
                if out is not None:
                    traj = {f: row[f] for f in ("model", "x", "y", "direction")}
                    traj.update(nv=tr.problem.nv, w=res.w.tolist())
                    ds.write_part(Path(out), row, traj, PUSH_SCHEMA)
                rows.append(row)
                if res.status == "ok":
                    warm = res
                    if i == 0 and j == 0:
                        origin = res
                misses = 0 if res.status == "ok" else misses + 1
            if misses >= cfg.stop_after:
                break
    return rows


def run_push(
    cfg: PushConfig,
    out: Path | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
) -> dict:
    """Run (or resume) a push-protocol sweep in ``workers`` processes; the CLI's JSON."""
    from bobgym.models import model_hash

    check_workers(workers)
    t0 = time.perf_counter()
    h = model_hash(cfg.model)
    done: dict = {}
    if out is not None:
        rows, _ = ds.read_all(Path(out), cfg.model, h, PUSH_SCHEMA)
        for r in rows:
            same = (r["pulse_duration"], r["pulse_body"], r["profile"], r["torque_model"])
            want = (cfg.duration, cfg.body, cfg.profile, cfg.torque_model)
            if same != want:
                raise ValueError(
                    f"{out}: rows of another protocol {same}, not {want}; use another path"
                )
        done = {ds.key(r): r for r in rows}
    legs = grid(cfg)
    jobs = [(d, legs) for d in ("max", "min")]
    on_result = (lambda rs: progress(len(rs))) if progress else None
    outs = str(out) if out is not None else None
    results = map_tasks(partial(run_leg_chain, cfg, outs, done), jobs, workers, on_result=on_result)
    if out is not None:
        ds.merge_parts(Path(out), cfg.model, h, PUSH_SCHEMA)
    rows = sorted((r for rs in results for r in rs), key=lambda r: (r["direction"], r["x"]))
    return {
        "model": cfg.model, "model_hash": h, "protocol": "push", "pulse_duration": cfg.duration,
        "pulse_body": cfg.body, "profile": cfg.profile, "torque_model": cfg.torque_model,
        "spacing": cfg.spacing, "wall_s": time.perf_counter() - t0, "solves": len(rows),
        "median_solve_s": float(np.median([r["solve_s"] for r in rows])) if rows else None,
        "points": [{k: r[k] for k in ("x", "lean", "direction", "value", "status")} for r in rows],
    }  # fmt: skip


def thinned(boundary: PushBoundary, every: int) -> PushBoundary:
    """``boundary`` with every ``every``-th point of each direction, counted both ways from the
    one nearest the home posture (lean 0)."""
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every}")
    keep = []
    for d in (1, -1):
        leg = [p for p in boundary.points if p.direction == d]
        if leg:
            home = min(range(len(leg)), key=lambda i: abs(leg[i].lean))
            keep += leg[home % every :: every]
    return replace(boundary, points=tuple(p for p in boundary.points if p in keep))


def load_push_trajectories(path: Path, model: str) -> dict[tuple[float, int], list[float]]:
    """The optimal decision vectors of a push-protocol dataset's ``ok`` points, by
    ``(x~ to 0.1 mm, direction)`` (warm starts of the replay's plans)."""
    import pyarrow.parquet as pq

    from bobgym.models import model_hash

    rows = ds.load_dataset(Path(path), model, model_hash(model), PUSH_SCHEMA).to_pylist()
    ok = {ds.key(r) for r in rows if r["status"] == "ok"}
    trajs = pq.read_table(ds.traj_path(Path(path))).to_pylist()
    return {
        (round(t["x"], 4), DIRECTION_SIGN[t["direction"]]): t["w"] for t in trajs if ds.key(t) in ok
    }
