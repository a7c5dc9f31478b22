"""Every registered env id passes the same checks (as dm_control's ``suite_test.py``): Gymnasium's
and stable-baselines3's ``check_env``, bit-for-bit determinism under a seed, pickling, an
``rgb_array`` frame with content and clear errors on bad input. An env is covered the moment it
is in the catalogue."""

import dataclasses
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from bobgym import catalogue

ENV_IDS = catalogue.env_ids()
STEPS = 60


def make_pushy(env_id: str):
    """The env with its random pushes early and often, so that a rollout meets them."""
    env = gym.make(env_id)
    base = env.unwrapped
    early = (0.0, 0.01)
    interval = None if base.push_schedule.interval is None else early
    base.push_schedule = dataclasses.replace(base.push_schedule, onset=early, interval=interval)
    return env


def rollout(env, seed: int, actions: np.ndarray) -> list[np.ndarray]:
    """Observations, rewards, episode ends and push forces of a run, resetting at episode end."""
    obs, info = env.reset(seed=seed)
    trace = [obs, [info["push_force"]]]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace += [obs, [reward, terminated, truncated, info["push_force"]]]
        if terminated or truncated:
            obs, info = env.reset()
            trace += [obs]
    return [np.asarray(x, dtype=np.float64) for x in trace]


def actions_for(env, seed: int = 0) -> np.ndarray:
    space = env.action_space
    return np.random.default_rng(seed).uniform(space.low, space.high, (STEPS, *space.shape))


def assert_same(trace_a, trace_b) -> None:
    assert len(trace_a) == len(trace_b)
    for a, b in zip(trace_a, trace_b):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id):
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == catalogue.env(env_id).max_episode_steps
    gym_check_env(env.unwrapped, skip_render_check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # stable-baselines3 reports problems as warnings
        sb3_check_env(env.unwrapped, warn=True)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_rollout_bit_for_bit(env_id):
    env_a, env_b = make_pushy(env_id), make_pushy(env_id)
    actions = actions_for(env_a)
    trace = rollout(env_a, 3, actions)
    assert_same(trace, rollout(env_b, 3, actions))
    steps = [t for t in trace if t.shape == (4,)]  # (reward, terminated, truncated, push)
    assert any(t[3] != 0 for t in steps), "the random push schedule was not exercised"
    other = rollout(env_a, 4, actions)
    assert len(other) != len(trace) or not all(np.array_equal(a, b) for a, b in zip(trace, other))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickled_env_rolls_out_as_the_original(env_id):
    """Pickling keeps the constructor's arguments: a clone of an env made with non-default ones
    rolls out as the original, and not as a default env does."""
    env = gym.make(env_id, reset_noise_scale=0.05, random_pushes=False)
    clone = pickle.loads(pickle.dumps(env))
    assert type(clone.unwrapped) is type(env.unwrapped)
    actions = actions_for(env)
    trace = rollout(env, 5, actions)
    assert_same(trace, rollout(clone, 5, actions))
    default = rollout(gym.make(env_id), 5, actions)
    assert len(default) != len(trace) or not all(
        np.array_equal(a, b) for a, b in zip(trace, default)
    )


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rgb_array_frame_has_content(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    env.close()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # the scene, not a blank image
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_input_gives_clear_errors(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(n, np.nan))
    with pytest.raises(ValueError, match="inf"):
        env.step(np.full(n, np.inf))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(n + 1))
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"shove": 1})
    malformed = {
        "duration": {"magnitude": 10, "duration": -1},
        "direction": {"magnitude": 10, "direction": 0.5},
        "unknown push field": {"magnitude": 10, "start": 1},
        "needs a magnitude": {"duration": 0.1},
        "must be a number": {"magnitude": "big"},
        "push must be": 5,
        "a push must be": [{"magnitude": 10}, 3],
    }
    for message, push in malformed.items():
        with pytest.raises(ValueError, match=message):
            env.reset(options={"push": push})
