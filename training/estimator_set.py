"""Training and test samples of the estimator from labeled rays.

One label is a whole ray: the labeler's margin ``[s_min, s_max]`` of a state ``(q, u)`` says that
``(q, s u)`` recovers exactly for ``s`` in it, so every state on the line is labeled by one pair
of solves. A state ``(q, s u)``, ``s != 0``, has the same ray; its ends in COM-velocity units are

* ``s > 0``: ``d_lo = (s - s_min) |v_u|``, ``d_hi = (s_max - s) |v_u|``;
* ``s < 0``: ``d_lo = (s_max - s) |v_u|``, ``d_hi = (s - s_min) |v_u|``,

with ``v_u`` the COM x-velocity of ``u`` (``d_hi`` is the room to move faster the way the COM
moves). Each ray gives the visited state (``s = 1``), samples about it, near both ends and
across the line (the near-boundary states that an estimator must get right, chosen on purpose).
A ray whose ``s_max`` solve is infeasible falls at every ``s`` (class only, no margin); a ray
with any other failure is unknown and left out (counted).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow.parquet as pq

from bobgym.estimator.features import FeatureLayout, com_state, features

NEAR_SD = 0.05  # m/s: spread of the samples about each end
ACROSS = 0.2  # m/s: the uniform samples reach this far beyond the ends
AROUND_SD = 0.2  # spread of the scales about the visited state's (1), as a fraction
MIN_SCALE = 0.05  # |s| below it is a state (almost) at rest: no ray of its own


@dataclass
class Samples:
    """Feature rows with their labels: ``margin`` and ``ends`` NaN where only the class is
    known; ``ray`` indexes the labeled ray, ``visited`` marks the ray's own state (s = 1)."""

    x: np.ndarray
    ends: np.ndarray  # (n, 2): d_lo, d_hi (m/s)
    balanced: np.ndarray  # bool
    ray: np.ndarray
    visited: np.ndarray
    com_x: np.ndarray
    com_vx: np.ndarray
    source: np.ndarray

    @property
    def margin(self) -> np.ndarray:
        return self.ends.min(axis=1)

    def take(self, mask: np.ndarray) -> Samples:
        return Samples(*(getattr(self, f)[mask] for f in self.__dataclass_fields__))

    @classmethod
    def concat(cls, parts: list[Samples]) -> Samples:
        return cls(*(np.concatenate([getattr(p, f) for p in parts])
                     for f in cls.__dataclass_fields__))  # fmt: skip


def read_rays(states_path, labels_path) -> tuple[list[dict], dict]:
    """The labeled rays (state rows joined with their labels by ``id``) and counts of what was
    left out."""
    states = {r["id"]: r for r in pq.read_table(states_path).to_pylist()}
    rays, unknown = [], 0
    for lab in pq.read_table(labels_path).to_pylist():
        row = {**states[lab["id"]], **lab}
        falls = lab["status_max"] == "infeasible"
        if lab["at_rest"] or not (falls or lab["status_min"] == lab["status_max"] == "ok"):
            unknown += not lab["at_rest"]
            continue
        rays.append(row)
    return rays, {"rays": len(rays), "unknown": unknown}


def ray_scales(ray: dict, v_u: float, rng: np.random.Generator, near: int, across: int):
    """The scales s sampled on one ray: 1, ``near`` about each end, ``across`` uniform across
    the line and ``near`` about the visited state's."""
    speed = max(abs(v_u), 1e-6)
    if ray["status_max"] == "infeasible":
        return np.concatenate([[1.0], rng.uniform(-3.0, 3.0, 3 * near + across)])
    lo, hi = ray["s_min"], ray["s_max"]
    s = [np.ones(1), lo + rng.normal(0, NEAR_SD / speed, near),
         hi + rng.normal(0, NEAR_SD / speed, near),
         rng.uniform(lo - ACROSS / speed, hi + ACROSS / speed, across),
         1.0 + rng.normal(0, AROUND_SD, near)]  # fmt: skip
    return np.concatenate(s)


def samples(
    model, layout: FeatureLayout, rays: list[dict], seed: int, near: int = 6, across: int = 6
) -> Samples:
    """The samples of ``rays`` (module docstring) for the MuJoCo ``model``."""
    rng = np.random.default_rng(seed)
    parts = []
    for i, ray in enumerate(rays):
        q, u = np.asarray(ray["qpos"]), np.asarray(ray["qvel"])
        c = com_state(model, q, u)[0]
        s = ray_scales(ray, c[2], rng, near, across)
        s = s[np.abs(s) >= MIN_SCALE]
        n = len(s)
        qv = s[:, None] * u[None]
        com_vel = s[:, None] * c[None, 2:]
        x = features(layout, np.broadcast_to(q, (n, len(q))), qv,
                     np.broadcast_to(c[:2], (n, 2)), com_vel, ray["mode"])  # fmt: skip
        speed = abs(c[2])
        if ray["status_max"] == "infeasible":
            ends, balanced = np.full((n, 2), np.nan), np.zeros(n, bool)
        else:
            lo, hi = ray["s_min"], ray["s_max"]
            up = np.stack([(s - lo) * speed, (hi - s) * speed], axis=1)
            down = np.stack([(hi - s) * speed, (s - lo) * speed], axis=1)
            ends = np.where((s > 0)[:, None], up, down)
            balanced = (lo <= s) & (s <= hi)
        parts.append(Samples(x, ends, balanced, np.full(n, i), s == 1.0,
                             np.full(n, c[0]), com_vel[:, 0],
                             np.full(n, ray.get("source", ""), dtype=object)))  # fmt: skip
    return Samples.concat(parts)
