"""The estimator's features: the XCoM rule's margins by hand, the mode one-hot, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bobgym.estimator.features import FeatureLayout, com_state, features, xcom_ends
from bobgym.models import load_model
from bobgym.models.contact_modes import FEASIBLE_MODES


@pytest.fixture(scope="module")
def flat():
    return FeatureLayout.from_model(load_model("flat"))


def test_layout_reads_the_sole_from_the_model(flat):
    assert flat.heel < 0 < flat.toe and flat.gravity == pytest.approx(9.81)
    assert len(flat.names()) == flat.size == 7 + 7 + 6 + len(FEASIBLE_MODES)


def test_xcom_margins_and_ends_by_hand(flat):
    com, vel = np.array([0.03, 0.95]), np.array([0.2, 0.0])
    x = features(flat, np.zeros(7), np.zeros(7), com, vel, 2)
    w = math.sqrt(9.81 / 0.95)
    front, back = w * (flat.toe - 0.03) - 0.2, 0.2 - w * (flat.heel - 0.03)
    assert x[-7:-5] == pytest.approx([front, back])
    assert x[-5:].tolist() == [m == 2 for m in FEASIBLE_MODES]
    assert xcom_ends(flat, x).tolist() == pytest.approx([back, front])  # moving forward
    x[7 + 7 + 2] = -0.2
    assert xcom_ends(flat, x).tolist() == pytest.approx([x[-7], x[-6]])  # moving backward


def test_com_state_is_the_env_s_readout():
    """The COM the estimator's callers compute from (qpos, qvel) is the env's own ``info``."""
    import gymnasium as gym

    env = gym.make("FlatFootStand-v0", random_pushes=False)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(5):
        _, _, _, _, info = env.step(rng.uniform(-0.2, 0.2, 4))
    d = env.unwrapped.data
    c = com_state(env.unwrapped.model, d.qpos, d.qvel)[0]
    assert c[:2] == pytest.approx(info["com"], abs=1e-12)
    assert c[2:] == pytest.approx(info["com_vel"], abs=1e-12) and abs(c[2]) > 1e-4
    lay = FeatureLayout.from_model(env.unwrapped.model)
    x = features(lay, np.tile(d.qpos, (3, 1)), np.tile(d.qvel, (3, 1)), np.tile(c[:2], (3, 1)),
                 np.tile(c[2:], (3, 1)), np.array([1, 2, 1]))  # fmt: skip
    assert x.shape == (3, lay.size) and x[0].tolist() == x[2].tolist() != x[1].tolist()


@pytest.mark.parametrize(
    ("change", "message"),
    [({"qpos": np.zeros(6)}, "qpos of 7"), ({"mode": 3}, "contact mode must be one of"),
     ({"qvel": np.full(7, np.nan)}, "non-finite"), ({"com": np.zeros(3)}, "com and com_vel")],
)  # fmt: skip
def test_bad_states_are_named(flat, change, message):
    state = {"qpos": np.zeros(7), "qvel": np.zeros(7), "com": np.array([0.0, 0.9]),
             "com_vel": np.zeros(2), "mode": 1, **change}  # fmt: skip
    with pytest.raises(ValueError, match=message):
        features(flat, **state)
