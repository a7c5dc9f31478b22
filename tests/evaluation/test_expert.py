"""The expert: recovers from a push at the env's control rate; the baseline without a plan."""

import gymnasium as gym
import numpy as np
import pytest

import bobgym  # noqa: F401
from bobgym import catalogue
from bobgym.evaluation.expert import ExpertAgent
from bobgym.training.agents import load_agent

ENV = "FlatFootStand-v0"
HOME_J_STAR = 33.17  # N s, the flat model's forward J* at home (docs/ground_truth.md)


def _env():
    return gym.make(ENV, random_pushes=False, reset_noise_scale=0.0)


def _episode(env, agent, push, steps):
    obs, info = env.reset(seed=0, options={"push": push})
    for _ in range(steps):
        obs, _, terminated, _, info = env.step(agent(obs))
        if terminated:
            return info["termination"]
    return None


def test_expert_recovers_where_the_baseline_falls():
    """At 0.6 J* forward (19.9 N s, above the baseline's 12.5 N s) the expert plans once and
    keeps the stance for 1.5 s; the baseline loses it."""
    push = {"magnitude": 0.6 * HOME_J_STAR / 0.1, "direction": 1, "duration": 0.1, "onset": 0.0}
    env = _env()
    expert = load_agent("expert", ENV, env)
    assert isinstance(expert, ExpertAgent)
    assert _episode(env, expert, push, 150) is None
    assert expert.plans == 1 and expert.margins is not None
    baseline = catalogue.load_baseline(ENV, env)
    assert _episode(env, baseline, push, 150) is not None


def test_without_a_push_the_expert_is_the_baseline():
    env = _env()
    expert = ExpertAgent(env)
    baseline = catalogue.load_baseline(ENV, env)
    obs, _ = env.reset(seed=0, options={"push": []})
    for _ in range(5):
        action = expert(obs)
        np.testing.assert_array_equal(action, baseline(obs))
        obs, *_ = env.step(action)
    assert expert.plans == 0


def test_expert_needs_a_whole_body_env():
    with pytest.raises(ValueError, match="whole-body model"):
        ExpertAgent(gym.make("LIPStand-v0"))
