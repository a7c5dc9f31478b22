"""The stepping envs (HumanStep-v0, DarwinStep-v0): resets in DS and SS, the observation, contact
forces, falls, the step rules and the option checks (API, determinism, pickling, rendering:
``test_conformance.py``)."""

import gymnasium as gym
import numpy as np
import pytest

from bobgym import catalogue
from bobgym.envs.stepping_controller import SteppingController

ENV_IDS = catalogue.env_ids(baseline=catalogue.STEPPING)
STEP = {"HumanStep-v0": 0.3, "DarwinStep-v0": 0.05}  # m, a step length of each model


def make(env_id, **kwargs):
    return gym.make(env_id, random_pushes=False, reset_noise_scale=0.0, **kwargs).unwrapped


def ankles(env):
    return {s: env.data.site_xpos[env.model.site(f"ankle_{s}").id, ::2].copy() for s in "rl"}


def sole_heights(env, side):
    return [env.data.geom_xpos[env.model.geom(f"{g}_{side}").id, 2] for g in ("heel", "toe")]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_double_support_reset_puts_the_feet_where_asked(env_id):
    env = make(env_id)
    step = STEP[env_id]
    obs, info = env.reset(seed=0, options={"step_length": step, "lead": "l"})
    a = ankles(env)
    assert a["r"][0] == pytest.approx(0.0, abs=1e-6) and a["l"][0] == pytest.approx(step, abs=1e-6)
    for side in "rl":
        assert a[side][1] == pytest.approx(env.ankle_height, abs=1e-6)
        heel, toe = sole_heights(env, side)
        assert heel == pytest.approx(toe, abs=1e-6)  # flat
    assert env.data.xpos[1, 0] == pytest.approx(step / 2, abs=1e-4)  # pelvis between the feet
    assert info["support"] == "ds" and info["stance"] == "r" and info["steps"] == 0
    s = env.obs_slices
    np.testing.assert_allclose(obs[s["swing"]], [step, 0.0], atol=1e-6)
    np.testing.assert_allclose(obs[s["com"]], info["com"] - a["r"])
    assert 0 < obs[s["com"]][0] < step


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("stance", ["r", "l"])
def test_single_support_reset_lifts_the_swing_foot(env_id, stance):
    env = make(env_id)
    dx, dz = 0.2 * STEP[env_id] * 2, 0.03 * STEP[env_id] / 0.05 * 0.5
    obs, info = env.reset(seed=0, options={"support": f"ss_{stance}", "swing": (dx, dz)})
    other = "l" if stance == "r" else "r"
    a = ankles(env)
    assert a[stance] == pytest.approx([0.0, env.ankle_height], abs=1e-6)
    np.testing.assert_allclose(a[other] - a[stance], [dx, dz], atol=1e-6)
    heel, toe = sole_heights(env, stance)
    assert heel == pytest.approx(toe, abs=1e-6)
    s = env.obs_slices
    assert obs[s["stance"]][0] == (1.0 if stance == "r" else -1.0)
    np.testing.assert_allclose(obs[s["swing"]], [dx, dz], atol=1e-6)
    assert abs(obs[s["com"]][0]) < 0.005  # the COM over the stance ankle
    assert info["support"] == f"ss_{stance}"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_observation_layout_and_contact_forces_carry_the_weight(env_id):
    env = make(env_id)
    obs, _ = env.reset(seed=0)
    s = env.obs_slices
    nh = len(env.hinges)
    assert obs.shape == (2 * nh + 17,) == env.observation_space.shape
    assert [s[k].stop - s[k].start for k in s] == [nh, nh, 2, 2, 2, 2, 4, 2, 2, 1]
    for _ in range(3):  # the contacts settle within a few ms; the body has barely moved
        obs, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert not terminated
    force = obs[s["foot_force"]]
    assert force[0] + force[2] == pytest.approx(env.mass * env.gravity, rel=0.1)
    np.testing.assert_array_equal(obs[s["foot_contact"]], [1.0, 1.0])
    np.testing.assert_array_equal(force, info["foot_force"])
    assert info["support"] == "ds" and info["feet_flat"] == (True, True)
    np.testing.assert_array_equal(obs[s["qpos"]], env.data.qpos[3:])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_hard_push_is_a_fall(env_id):
    env = make(env_id)
    push = {"magnitude": 20.0 * env.mass, "duration": 0.2, "onset": 0.05}
    env.reset(seed=0, options={"push": push})
    for _ in range(300):
        _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
        if terminated:
            break
    assert terminated and info["reason"].startswith(("fall", "second step"))
    assert not info["success"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_second_step_ends_the_episode(env_id):
    """A touch-down of a lifted foot at a new place is a step; the second one terminates."""
    env = make(env_id)
    env.reset(seed=0, options={"support": "ss_r"})
    env._steps = 1  # one step already taken; the stance foot lifted off 1 m behind
    env._on_ground["r"], env._places["r"] = False, -1.0
    _, _, terminated, _, info = env.step(np.zeros(env.action_space.shape))
    assert terminated and info["reason"] == "second step" and info["steps"] == 2


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_bad_reset_options_give_one_line_errors(env_id):
    env = make(env_id)
    bad = {
        "'support'": {"support": "tripod"},
        "'swing' needs support": {"swing": (0.0, 0.1)},
        "'swing' needs dz": {"support": "ss_r", "swing": (0.0, -0.1)},
        "'swing' must be": {"support": "ss_r", "swing": "up"},
        "'swing'": {"support": "ss_l", "swing": (5.0, 0.1)},  # out of reach
        "'step_length' must be": {"step_length": -0.1},
        "'step_length'": {"step_length": 50.0},
        "'step_length' needs support": {"support": "ss_r", "step_length": 0.1},
        "'lead'": {"lead": "x"},
        "unknown joint 'elbow'": {"joints": {"elbow": 0.1}},
        "'rootx' is the root": {"qvel": {"rootx": 1.0}},
        "must be a number": {"qvel": {"hip_r": "fast"}},
    }
    for message, options in bad.items():
        with pytest.raises(ValueError, match=message) as error:
            env.reset(seed=0, options=options)
        assert "\n" not in str(error.value)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_baseline_acts_within_the_action_space(env_id):
    env = gym.make(env_id, random_pushes=False)
    controller = SteppingController(env)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        action = controller(obs)
        assert env.action_space.contains(action)
        obs, *_ = env.step(action)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_baseline_stands_a_full_episode(env_id):
    env = gym.make(env_id, random_pushes=False)
    controller = SteppingController(env)
    obs, info = env.reset(seed=0)
    for _ in range(env.spec.max_episode_steps):
        obs, _, terminated, _, info = env.step(controller(obs))
        assert not terminated, info["reason"]
        assert info["support"] == "ds" and info["steps"] == 0  # never lifts a foot
    assert info["success"]


def run_pulse(env_id, magnitude, allow_step):
    """A full episode of the baseline after a 100 ms forward trunk pulse at 0.5 s."""
    env = gym.make(env_id, random_pushes=False)
    controller = SteppingController(env, allow_step=allow_step)
    push = {"magnitude": magnitude, "duration": 0.1, "onset": 0.5}
    obs, info = env.reset(seed=0, options={"push": push})
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(controller(obs))
    return terminated, info


@pytest.mark.parametrize(
    "env_id, magnitude",
    [
        # limits (benchmarks/stepping_baseline.py, N x 0.1 s): about 204 without a step, 368 with
        ("HumanStep-v0", 250.0),
        # about 9 without a step, 14 with one
        ("DarwinStep-v0", 12.0),
    ],
)
def test_the_baseline_recovers_from_a_pulse_above_its_no_step_limit_with_one_step(
    env_id, magnitude
):
    """Between its no-step and one-step limits the ankle strategy alone fails, one
    capture-point step recovers, ending in double support."""
    terminated, info = run_pulse(env_id, magnitude, allow_step=False)
    assert not info["success"]
    terminated, info = run_pulse(env_id, magnitude, allow_step=True)
    assert not terminated, info["reason"]
    assert info["steps"] == 1 and info["success"]
    assert info["support"] == "ds"
