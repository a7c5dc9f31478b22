"""The expert: recovers from a push at the env's control rate; the baseline without a plan; its
plans start from the nearest earlier solve of their kind."""

import gymnasium as gym
import numpy as np
import pytest

import bobgym  # noqa: F401
from bobgym import catalogue
from bobgym.evaluation.expert import ExpertAgent, WarmStarts
from bobgym.labelers.push_boundary import load_push_boundary, load_push_trajectories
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


def test_warm_starts_pick_the_nearest_start_of_the_same_kind():
    warm = WarmStarts()
    r, rd = np.zeros(3), np.zeros(3)
    warm.add(0.1, 300.0, r, rd, np.full(4, 1.0), fixed=True)  # a forward pulse of 30 N s
    warm.add(0.1, -150.0, r, rd, np.full(4, 2.0), fixed=True)  # backward
    warm.add(0.1, 300.0, r + 0.2, rd, np.full(4, 3.0), fixed=True)  # another posture
    warm.add(0.0, 0.0, r, rd, np.full(4, 4.0))  # an own plan without a pulse
    assert warm.nearest(0.1, 250.0, r, rd, 4)[0] == 1.0
    assert warm.nearest(0.1, 250.0, r + 0.15, rd, 4)[0] == 3.0
    assert warm.nearest(0.1, -10.0, r + 0.15, rd, 4)[0] == 2.0  # the force's direction first
    assert warm.nearest(0.05, 250.0, r, rd, 4) is None  # another pulse duration
    assert warm.nearest(0.1, 250.0, r, rd, 5) is None  # another transcription's size
    assert warm.nearest(0.0, 0.0, r + 1.0, rd + 1.0, 4)[0] == 4.0
    warm.forget()
    assert warm.nearest(0.0, 0.0, r, rd, 4) is None and len(warm) == 3


def test_expert_plans_from_the_boundary_optimum(flat_home_push):
    """Given the boundary (home and the next lean, both directions), a trial's first plan at
    home starts from home's J* optimum of its direction and recovers where the cold expert
    does."""
    env = _env()
    expert = load_agent("expert", ENV, env, push=flat_home_push)
    assert len(expert.warm) == 4
    home = load_push_boundary(flat_home_push, "flat").points[1]
    assert home.lean == 0.0
    trajectories = load_push_trajectories(flat_home_push, "flat")
    trajectories = {d: np.asarray(trajectories[(round(home.x, 4), d)]) for d in (1, -1)}
    obs, _ = env.reset(seed=0)
    plain = expert.planners[-1]
    r0, rd0 = plain.stance_state(env.unwrapped.data.qpos, env.unwrapped.data.qvel)
    size = len(plain.transcription("scale", 0.1).lbw)
    for direction in (1, -1):
        w = expert.warm.nearest(0.1, direction * 150.0, r0, rd0, size)
        np.testing.assert_array_equal(w, trajectories[direction])
    push = {"magnitude": 0.6 * HOME_J_STAR / 0.1, "direction": 1, "duration": 0.1, "onset": 0.0}
    assert _episode(env, expert, push, 150) is None
    assert expert.plans == expert.warm_plans == 1


@pytest.mark.slow
def test_segmented_expert_keeps_its_toe_on_the_ground():
    """At 0.75 J* backward (14.15 N s; J* 18.9 N s, docs/ground_truth.md) the segmented expert's
    cold plan keeps the stance for 2 s: its tracker's toe presses the ground only while on it and
    lifts no more than its own weight. With the toe torque free, the same plan lost the stance at
    0.11 s with the toe bent under the foot (mode 8, docs/training.md). A few minutes."""
    env = gym.make("SegmentedFootStand-v0", random_pushes=False, reset_noise_scale=0.0)
    expert = ExpertAgent(env)
    push = {"magnitude": 141.5, "direction": -1, "duration": 0.1, "onset": 0.0}
    assert _episode(env, expert, push, 200) is None
    assert expert.plans >= 1 and expert.margins is not None
