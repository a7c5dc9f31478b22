"""The estimator's three evaluation paths agree: blocks of states (``estimate``), the members'
ends of feature rows (``ends`` + ``summarise``) and one state (``estimate_one``, and
``margin_one``, the env wrapper's); each refuses a bad state in one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bobgym.estimator import Estimator
from bobgym.estimator.features import features
from bobgym.estimator.network import CHUNK
from bobgym.models.contact_modes import FEASIBLE_MODES


@pytest.fixture(scope="module")
def est():
    return Estimator.load("flat")


def _states(est, n: int, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    lay = est.layout
    return {
        "qpos": rng.normal(0, 0.1, (n, lay.nq)), "qvel": rng.normal(0, 0.5, (n, lay.nv)),
        "com": np.stack([rng.normal(0, 0.03, n), rng.uniform(0.85, 0.95, n)], 1),
        "com_vel": rng.normal(0, 0.3, (n, 2)), "mode": rng.choice(FEASIBLE_MODES, n),
    }  # fmt: skip


def test_blocks_equal_one_pass_and_single_states(est):
    s = _states(est, 2 * CHUNK + 7)  # three blocks, the last one short
    batch = est.estimate(**s)
    x = features(est.layout, **s)
    ref = est.summarise(est.ends(x), s["com_vel"][:, 0])
    assert (batch["balance_class"] == ref["balance_class"]).all()
    assert set(ref) == set(batch)
    for k in ref:
        if k != "balance_class":
            assert batch[k] == pytest.approx(ref[k], rel=1e-6, abs=1e-7), k
    for i in (0, CHUNK - 1, CHUNK, 2 * CHUNK + 6):
        state = [s[k][i] for k in ("qpos", "qvel", "com", "com_vel")] + [int(s["mode"][i])]
        one = est.estimate_one(*state)
        assert est.margin_one(*state) == (one["margin"], one["p_balanced"])  # the wrapper's
        assert one["balance_class"] == batch["balance_class"][i]
        for k in ("margin", "d_lo", "d_hi", "p_balanced", "confidence", "s_min", "s_max"):
            assert one[k] == pytest.approx(float(batch[k][i]), rel=1e-4, abs=1e-5), (i, k)
    assert math.isfinite(one["margin"]) and len(est.estimate(**_states(est, 0))["margin"]) == 0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_state_is_refused_on_every_path(est, bad):
    s = _states(est, CHUNK + 1)
    s["qvel"][CHUNK, 3] = bad  # in the second block
    with pytest.raises(ValueError, match="non-finite"):
        est.estimate(**s)
    one = {k: v[CHUNK] for k, v in s.items()}
    for path in (est.estimate_one, est.margin_one):
        with pytest.raises(ValueError, match="non-finite"):
            path(one["qpos"], one["qvel"], one["com"], one["com_vel"], int(one["mode"]))
    with pytest.raises(ValueError, match="qpos of 7"):
        est.estimate_one(one["qpos"][:6], one["qvel"], one["com"], one["com_vel"], 1)
    with pytest.raises(ValueError, match="contact mode must be one of"):
        est.estimate_one(one["qpos"], one["qvel"], one["com"], one["com_vel"], 3)
