"""Ray margins of many states (``bobgym label``): states in, margins and statuses out.

The states file is Parquet with one row per state: ``qpos`` and ``qvel`` (lists, the model's
MuJoCo state), optionally ``mode`` (its contact mode), ``pulse_force`` (N) and
``pulse_duration`` (s, what is left of a known pulse on the labeler's body), ``id`` and ``chain``.
Rows of one ``chain`` (neighbouring states of a rollout, in file order) are one task: each solve
warm-starts from the last state's (a cold solve takes 10-50 times longer). Every row is checked
before anything is solved (a bad row is a one-line error naming it, nothing written). Each
finished task's states are written atomically as part files in ``<out>.parts/`` and the parts are
merged into ``<out>`` at the end, so a killed run resumes where it stopped (rows are keyed by
``id``, the row index by default). Tasks run in local processes, or on Ray (``backend="ray"``,
:func:`bobgym.parallel.map_tasks`).
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from bobgym.labelers import dataset as ds
from bobgym.labelers.state import Pulse, StateLabeler
from bobgym.parallel import check_workers, map_tasks

MARGIN_SCHEMA = pa.schema(
    [
        ("id", pa.int64()),
        ("model", pa.string()),
        ("s_min", pa.float64()),  # null unless status_min == "ok"
        ("s_max", pa.float64()),
        ("status_min", pa.string()),
        ("status_max", pa.string()),
        ("com_velocity", pa.float64()),  # m/s: the ends in COM-velocity units are s * this
        ("balanced", pa.bool_()),  # null: a solver failure decided nothing
        ("margin", pa.float64()),  # min(1 - s_min, s_max - 1)
        ("velocity_margin", pa.float64()),  # m/s
        ("at_rest", pa.bool_()),
        ("solve_s", pa.float64()),
        ("profile", pa.string()),
        ("trunk_pitch", pa.float64()),  # rad: the labeler's trunk-pitch bound (null: none)
        ("model_hash", pa.string()),
        ("version", pa.string()),
    ]
)


def read_states(path: Path) -> list[dict]:
    """The states of a states file (a one-line ValueError if it is not one)."""
    try:
        rows = pq.read_table(Path(path)).to_pylist()
    except (pa.ArrowInvalid, OSError) as exc:
        raise ValueError(f"{path}: not a readable Parquet states file ({exc})") from None
    for i, r in enumerate(rows):
        if "qpos" not in r or "qvel" not in r:
            raise ValueError(f"{path}: a states file needs columns qpos and qvel")
        r.setdefault("id", i)
    ids = [r["id"] for r in rows]
    if len(set(ids)) != len(ids):
        raise ValueError(f"{path}: state ids are not unique")
    return rows


def pulse_of(row: dict, body: str) -> Pulse | None:
    """The known pulse of a state row (None: none)."""
    if row.get("pulse_duration") in (None, 0) and row.get("pulse_force") in (None, 0):
        return None
    return Pulse(float(row.get("pulse_force") or 0.0), float(row.get("pulse_duration") or 0), body)


def check_states(labeler: StateLabeler, rows: list[dict]) -> None:
    """A one-line ValueError naming the first state the labeler cannot take."""
    for r in rows:
        try:
            labeler.stance_state(np.asarray(r["qpos"]), np.asarray(r["qvel"]), r.get("mode"))
            labeler.check_pulse(pulse_of(r, labeler.body))
        except (ValueError, TypeError) as exc:
            raise ValueError(f"state {r['id']}: {exc}") from None


def _label_chain(labeler: StateLabeler, rows: list[dict]) -> list[dict]:
    """The margin rows of one chain of states, each solve warm-started from the last."""
    from bobgym.models import model_hash

    out, warm = [], None
    for row in rows:
        m, warm = labeler.ray(
            np.asarray(row["qpos"]), np.asarray(row["qvel"]), pulse_of(row, labeler.body),
            row.get("mode"), warm,
        )  # fmt: skip
        out.append({
            "id": int(row["id"]), "model": labeler.name, "s_min": m.s_min, "s_max": m.s_max,
            "status_min": m.status_min, "status_max": m.status_max,
            "com_velocity": m.com_velocity, "balanced": m.balanced, "margin": m.margin,
            "velocity_margin": m.velocity_margin, "at_rest": m.at_rest, "solve_s": m.solve_s,
            "profile": labeler.profile_name, "trunk_pitch": labeler.trunk_pitch,
            "model_hash": model_hash(labeler.name),
            "version": ds.package_version(),
        })  # fmt: skip
    return out


def _write_parts(out: Path, results: list[dict]) -> None:
    for r in results:
        part = ds.parts_dir(out) / f"state_{r['id']}.parquet"
        ds.atomic_write(pa.Table.from_pylist([r], schema=MARGIN_SCHEMA), part)


def chains_of(rows: list[dict]) -> list[list[dict]]:
    """The rows grouped by ``chain`` (a row without one is its own), in file order."""
    groups: dict = {}
    for r in rows:
        groups.setdefault(("chain", r["chain"]) if r.get("chain") is not None else ("id", r["id"]),
                          []).append(r)  # fmt: skip
    return list(groups.values())


def _done(out: Path, labeler: StateLabeler) -> dict[int, dict]:
    """Rows already labelled in ``out`` and its parts (by the same model hash, contact profile
    and trunk-pitch bound as ``labeler``)."""
    from bobgym.models import model_hash

    rows = []
    if out.exists():
        rows += pq.read_table(out).to_pylist()
    parts = ds.parts_dir(out)
    if parts.exists():
        for f in sorted(parts.glob("*.parquet")):
            rows += pq.read_table(f).to_pylist()
    ours = (labeler.name, model_hash(labeler.name), labeler.profile_name, labeler.trunk_pitch)
    for r in rows:
        if (r["model"], r["model_hash"], r["profile"], r.get("trunk_pitch")) != ours:
            raise ValueError(
                f"{out}: rows of another model, hash, profile or trunk-pitch bound; use another "
                "--out"
            )
    return {r["id"]: r for r in rows}


def label_states(
    model: str,
    states: Path,
    out: Path | None = None,
    workers: int = 1,
    profile: str = "env",
    progress=None,
    labeler: StateLabeler | None = None,
    backend: str = "local",
    max_solve_s: float | None = None,
    trunk_pitch: float | None = None,
) -> dict:
    """Label every state of ``states`` (module docstring); the CLI's JSON object (``labeler``:
    one already built for ``model`` and ``profile``, whose trunk-pitch bound the workers' take;
    ``backend``: ``local`` processes or ``ray``; ``max_solve_s``, ``trunk_pitch``:
    :class:`StateLabeler`'s)."""
    check_workers(workers)
    t0 = time.perf_counter()
    labeler = labeler or StateLabeler(model, profile, max_solve_s=max_solve_s,
                                      trunk_pitch=trunk_pitch)  # fmt: skip
    make = partial(StateLabeler, max_solve_s=max_solve_s, trunk_pitch=labeler.trunk_pitch)
    rows = read_states(states)
    check_states(labeler, rows)
    done = _done(Path(out), labeler) if out is not None else {}
    tasks = chains_of([r for r in rows if r["id"] not in done])

    def finished(results: list[dict]) -> None:
        if out is not None:
            _write_parts(Path(out), results)
        if progress:
            progress(len(results))

    if workers == 1 and backend == "local":
        fresh = map_tasks(partial(_label_chain, labeler), tasks, on_result=finished)
    else:
        fresh = map_tasks(_label_chain, tasks, workers, make, (model, profile),
                          on_result=finished, backend=backend)  # fmt: skip
    fresh = [r for chain in fresh for r in chain]
    results = sorted(list(done.values()) + fresh, key=lambda r: r["id"])
    if out is not None:
        ds.atomic_write(pa.Table.from_pylist(results, schema=MARGIN_SCHEMA), Path(out))
        parts = ds.parts_dir(Path(out))
        for f in parts.glob("*.parquet") if parts.exists() else ():
            f.unlink()
    balanced = [r["balanced"] for r in results]
    return {
        "model": model, "profile": labeler.profile_name, "trunk_pitch": labeler.trunk_pitch,
        "states": len(results),
        "balanced": sum(b is True for b in balanced),
        "not_balanced": sum(b is False for b in balanced),
        "unknown": sum(b is None for b in balanced), "resumed": len(done),
        "wall_s": time.perf_counter() - t0,
        "median_solve_s": float(np.median([r["solve_s"] for r in fresh])) if fresh else None,
        "rows": results,
    }  # fmt: skip
