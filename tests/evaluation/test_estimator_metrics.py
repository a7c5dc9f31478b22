"""The estimator's metrics and peers on hand-made samples."""

from __future__ import annotations

import numpy as np
import pytest

from bobgym.evaluation.estimator import bob_margin, ece, metrics
from bobgym.evaluation.scoring import region_of_rows
from bobgym.training.estimator_set import Samples


def _samples(margins, balanced=None):
    m = np.asarray(margins, float)
    n = len(m)
    ends = np.stack([m + 0.5, m], axis=1)
    bal = m > 0 if balanced is None else np.asarray(balanced, bool)
    return Samples(np.zeros((n, 3)), ends, bal, np.arange(n), np.ones(n, bool), np.zeros(n),
                   np.zeros(n), np.full(n, "rollout", dtype=object))  # fmt: skip


def test_metrics_by_hand():
    s = _samples([0.3, 0.04, -0.02, -0.5, np.nan], balanced=[1, 1, 0, 0, 0])
    pred = np.array([0.28, -0.01, 0.01, -0.4, 0.2])
    m = metrics(pred, s)
    assert m["boundary_error_median"] == pytest.approx(0.03)  # errors .02 .05 .03 .1: a value
    assert m["boundary_error_p95"] == pytest.approx(0.1)
    assert m["accuracy"] == pytest.approx(2 / 5)
    assert m["near_states"] == 2 and m["accuracy_near"] == 0.0
    assert m["falling_states"] == 3 and m["unsafe_rate"] == pytest.approx(2 / 3)


def test_ece_is_zero_when_confidence_matches_and_large_when_not():
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 1, 200_000)
    assert ece(p, rng.uniform(0, 1, p.size) < p) < 0.01
    assert ece(np.full(1000, 0.99), np.zeros(1000, bool)) == pytest.approx(0.99)


def test_bob_lookup_interpolates_and_falls_where_it_says_nothing():
    rows = [{"x": x, "y": 0.9, "direction": d, "value": v, "status": "ok"}
            for x, d, v in [(-0.1, "min", -0.2), (0.1, "min", -0.6), (-0.1, "max", 0.6),
                            (0.1, "max", 0.2), (0.3, "max", 0.0)]]  # fmt: skip
    rows.append({"x": 0.2, "y": 0.9, "direction": "min", "value": None, "status": "failed_check"})
    rows.append({"x": 0.5, "y": 0.9, "direction": "max", "value": None, "status": "infeasible"})
    m = bob_margin(region_of_rows(rows), np.array([0.0, 0.0, 0.2, 0.6]),
                   np.array([0.1, -0.5, 0.0, 0.0]))  # fmt: skip
    # inside; below v_min; v_min unknown at 0.2 (its solve failed); beyond the infeasible x~
    assert m[:2] == pytest.approx([0.3, -0.1]) and m[2] == m[3] == -np.inf
