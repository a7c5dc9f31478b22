"""How good an estimator is, beside the predictors a user would otherwise take.

On held-out samples (:mod:`bobgym.training.estimator_set`), each predictor gives a velocity
margin (m/s, positive: predicted balanced):

* ``estimator``: the learned one;
* ``xcom``: the XCoM rule (Hof 2005) on the state's COM, ``min(omega (toe - x) - v,
  v - omega (heel - x))``;
* ``bob``: the COM-plane Boundary-of-Balance lookup (the benchmark's
  :class:`~bobgym.evaluation.scoring.Region`), ``min(v - v_min(x), v_max(x) - v)`` at the
  state's COM x: what the best posture could do, not what this posture can do.

Metrics (:func:`metrics`): the boundary error ``|predicted - labeled margin|`` (median, p95, as
values of the sample; where the label has a margin; infinite for the BoB lookup outside its
x-extent), the accuracy overall and within ``NEAR`` of the boundary, the
unsafe rate (predicted balanced among states labeled falling) and, for the estimator, the
expected calibration error of its confidence.
"""

from __future__ import annotations

import numpy as np

from bobgym.estimator.features import FeatureLayout
from bobgym.evaluation.scoring import Region
from bobgym.training.estimator_set import Samples

NEAR = 0.05  # m/s: "near the boundary"
ECE_BINS = 10
PREDICTORS = ("estimator", "xcom", "bob")


BOB_FIELDS = ("x", "y", "direction", "value", "status")  # what a BoB row keeps in a card


def bob_margin(region: Region, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The BoB lookup's margins of COM states (:meth:`Region.label`): ``-inf`` where the BoB
    says nothing (outside its x-extent, or where its sweep failed): the lookup cannot vouch
    for those states."""
    margins = [region.label(float(a), float(b))[1] for a, b in zip(x, v)]
    return np.array([-np.inf if m is None else m for m in margins])


def xcom_margin(layout: FeatureLayout, x: np.ndarray) -> np.ndarray:
    """The XCoM rule's velocity margin from feature rows (its two columns)."""
    k = layout.nq + layout.nv + 4
    return np.minimum(x[:, k], x[:, k + 1])


def ece(p_balanced: np.ndarray, balanced: np.ndarray) -> float:
    """Expected calibration error of the predicted class's confidence, ``ECE_BINS`` bins."""
    pred = p_balanced > 0.5
    conf = np.where(pred, p_balanced, 1 - p_balanced)
    right = pred == balanced
    bins = np.minimum(((conf - 0.5) * 2 * ECE_BINS).astype(int), ECE_BINS - 1)
    total = 0.0
    for b in range(ECE_BINS):
        sel = bins == b
        if sel.any():
            total += sel.mean() * abs(right[sel].mean() - conf[sel].mean())
    return float(total)


def metrics(pred: np.ndarray, s: Samples, p_balanced: np.ndarray | None = None) -> dict:
    """The metrics (module docstring) of predicted margins ``pred`` on samples ``s``."""
    label, balanced = s.margin, s.balanced.astype(bool)
    has = ~np.isnan(label)
    err = np.abs(pred[has] - label[has])  # infinite where a peer says "outside its range"
    right = (pred > 0) == balanced
    near = has & (np.abs(np.nan_to_num(label)) <= NEAR)
    falls = ~balanced
    out = {
        "states": int(len(pred)),
        "boundary_error_median": _quantile(err, 0.5),
        "boundary_error_p95": _quantile(err, 0.95),
        "accuracy": float(right.mean()),
        "near_states": int(near.sum()),
        "accuracy_near": float(right[near].mean()) if near.any() else None,
        "falling_states": int(falls.sum()),
        "unsafe_rate": float((pred[falls] > 0).mean()) if falls.any() else None,
    }
    if p_balanced is not None:
        out["ece"] = ece(p_balanced, balanced)
    return out


def _quantile(values: np.ndarray, q: float) -> float | None:
    """An empirical quantile (a value of the sample: infinite errors stay infinite)."""
    return float(np.quantile(values, q, method="inverted_cdf")) if values.size else None


def compare(estimate: dict, s: Samples, layout: FeatureLayout, bob: Region) -> dict:
    """The metrics of every predictor on ``s`` (:data:`PREDICTORS`), side by side."""
    return {
        "estimator": metrics(estimate["margin"], s, estimate["p_balanced"]),
        "xcom": metrics(xcom_margin(layout, s.x), s),
        "bob": metrics(bob_margin(bob, s.com_x, s.com_vx), s),
    }
