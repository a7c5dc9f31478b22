"""Active learning for the estimator: label next the states it is least sure about.

A round draws a pool of visited states (:func:`bobgym.training.estimator_data.collect`, split
``active``: the training pushes on seeds of their own), scores every one with the current
ensemble and keeps the ``k`` whose calibrated logit ``|z|``, ``z = m / sqrt((a s)^2 + b^2)``, is
smallest: a predicted margin ``m`` near 0, or members that disagree (a large spread ``s``), or
both. The kept states stay in their pool chains (neighbours of one episode, in order), so the
labeler still warm-starts each from the last, and keep their pool ids: the ranking is fixed by
the pool and the first ensemble, so a larger ``k`` later labels only the states it adds.
"""

from __future__ import annotations

import numpy as np

from bobgym.estimator.features import com_state
from bobgym.estimator.network import Estimator


def acquisition(est: Estimator, model, rows: list[dict]) -> np.ndarray:
    """``|z|`` of each state row (module docstring): small is uncertain."""
    qpos = np.array([r["qpos"] for r in rows], dtype=float)
    qvel = np.array([r["qvel"] for r in rows], dtype=float)
    c = com_state(model, qpos, qvel)
    e = est.estimate(qpos, qvel, c[:, :2], c[:, 2:], np.array([r["mode"] for r in rows]))
    return np.abs(est.logit(e["margin"], e["margin_spread"]))


def select(pool: list[dict], k: int) -> list[dict]:
    """The ``k`` rows of a scored pool (an ``acquisition`` each) of smallest acquisition (fewer
    if the pool is smaller), in pool order (chains kept), ids kept."""
    if k < 1:
        raise ValueError(f"an active round needs k >= 1 states, got {k}")
    score = np.array([r["acquisition"] for r in pool], dtype=float)
    keep = np.sort(np.argsort(score, kind="stable")[:k])
    return [pool[i] for i in keep]
