"""The standing push-recovery envs: API, determinism, physics of pushes, baseline controller."""

import pickle

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from bobgym.envs import StandingController

ENV_IDS = ["SegmentedFootStand-v0", "FlatFootStand-v0", "LIPStand-v0"]
BIPEDS = ["SegmentedFootStand-v0", "FlatFootStand-v0"]


def rollout(env, seed, steps, actions=None, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    trace = [obs]
    for i in range(steps):
        action = env.action_space.sample() * 0.05 if actions is None else actions[i]
        obs, reward, terminated, truncated, _ = env.step(action)
        trace.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return trace


def run_controller(env, options, steps):
    controller = StandingController(env)
    obs, info = env.reset(seed=0, options=options)
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(controller(obs))
        if terminated or truncated:
            return info
    return info


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == 1000


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_rollout_bit_for_bit(env_id):
    # random pushes on, so the push schedule's draws are part of what must repeat
    env_a = gym.make(env_id, push_interval_range=(0.05, 0.1))
    env_b = gym.make(env_id, push_interval_range=(0.05, 0.1))
    actions = np.random.default_rng(0).uniform(-0.05, 0.05, (60, env_a.action_space.shape[0]))
    trace_a = rollout(env_a, 3, 60, actions)
    trace_b = rollout(env_b, 3, 60, actions)
    assert len(trace_a) == len(trace_b)
    for a, b in zip(trace_a, trace_b):
        np.testing.assert_array_equal(a, b)
    other = rollout(env_a, 4, 60, actions)
    assert not all(np.array_equal(a, b) for a, b in zip(trace_a, other))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickling(env_id):
    env = gym.make(env_id)
    clone = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(env.reset(seed=5)[0], clone.reset(seed=5)[0])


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
    with pytest.raises(ValueError, match="duration"):
        env.reset(options={"push": {"magnitude": 10, "duration": -1}})
    with pytest.raises(ValueError, match="push_body"):
        gym.make(env_id, push_body="elbow")


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_info_and_observation_layout(env_id):
    env = gym.make(env_id, random_pushes=False)
    controller = StandingController(env)
    obs, info = env.reset(seed=0)
    for _ in range(50):  # let the reset noise settle
        obs, _, _, _, info = env.step(controller(obs))
    slices = env.unwrapped.obs_slices
    np.testing.assert_array_equal(obs[slices["com"]], info["com"])
    assert info["contact_mode"] == 1
    # standing still: the ground carries the weight, the COP lies under the COM inside the foot
    assert info["ground_reaction"][1] == pytest.approx(env.unwrapped.mass * 9.81, rel=0.05)
    assert -0.081 < info["cop"] < 0.149
    assert obs[slices["contact"]][1::2].sum() == pytest.approx(info["ground_reaction"][1])


def test_rgb_array_frame_has_content():
    env = gym.make("SegmentedFootStand-v0", render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # the scene, not a blank image
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 50


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_baseline_stands_ten_seconds(env_id):
    env = gym.make(env_id, random_pushes=False)
    info = run_controller(env, None, 1000)
    assert info["termination"] is None
    assert info["time"] == pytest.approx(10.0)
    assert np.abs(info["com"] - env.unwrapped.home_com).max() < 0.01
    assert abs(info["com_vel"][0]) < 0.01


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("direction", [1, -1])
def test_baseline_recovers_from_a_small_push(env_id, direction):
    env = gym.make(env_id, random_pushes=False)
    push = {"magnitude": 50.0, "direction": direction, "duration": 0.1, "onset": 0.2}
    info = run_controller(env, {"push": push}, 300)
    assert info["termination"] is None
    assert abs(info["com_vel"][0]) < 0.02 and abs(info["com"][0]) < 0.02


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_large_push_ends_the_episode(env_id):
    env = gym.make(env_id, random_pushes=False)
    push = {"magnitude": 600.0, "direction": 1, "duration": 0.2, "onset": 0.2}
    info = run_controller(env, {"push": push}, 500)
    assert info["termination"] is not None
    assert info["termination"].startswith(("fall", "stance change"))


@pytest.mark.parametrize("env_id", BIPEDS)
def test_push_pulse_delivers_its_impulse(env_id):
    """In free flight (no gravity, no ground) the COM velocity jumps by impulse / mass."""
    env = gym.make(env_id, random_pushes=False, reset_noise_scale=0.0).unwrapped
    env.model.opt.gravity[:] = 0.0
    env.reset(seed=0, options={"push": {"magnitude": 120.0, "duration": 0.1, "onset": 0.05}})
    env.data.qpos[env.model.joint("footz").qposadr[0]] += 0.5
    mujoco.mj_forward(env.model, env.data)
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    expected = 120.0 * 0.1 / env.mass
    assert info["com_vel"][0] == pytest.approx(expected, rel=1e-4)  # up to integration error


@pytest.mark.parametrize("env_id", BIPEDS)
def test_short_push_in_stance_changes_com_velocity_by_impulse_over_mass(env_id):
    env = gym.make(env_id, random_pushes=False, reset_noise_scale=0.0)
    push = {"magnitude": 400.0, "direction": 1, "duration": 0.02, "onset": 0.1}
    obs, info = env.reset(seed=0, options={"push": push})
    for _ in range(10):
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    before = info["com_vel"][0]
    for _ in range(2):
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    assert info["com_vel"][0] - before == pytest.approx(400.0 * 0.02 / env.unwrapped.mass, rel=0.05)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_velocity_kick_sets_com_velocity_with_the_foot_at_rest(env_id):
    env = gym.make(env_id, random_pushes=False, reset_noise_scale=0.0).unwrapped
    obs, info = env.reset(seed=0, options={"kick": {"dv": 0.3}})
    assert info["com_vel"][0] == pytest.approx(0.3, abs=1e-9)
    if env_id in BIPEDS:
        velocity = np.zeros(6)
        foot = env.model.body("foot").id
        mujoco.mj_objectVelocity(env.model, env.data, mujoco.mjtObj.mjOBJ_BODY, foot, velocity, 0)
        assert np.abs(velocity).max() < 1e-9


@pytest.mark.parametrize(("ankle", "modes"), [(0.6, {2, 7}), (-0.9, {4})])
def test_segmented_foot_rocks_on_ball_and_heel(ankle, modes):
    """A strong plantarflexion lifts the heel (pivot on the ball); dorsiflexion lifts the toes."""
    env = gym.make("SegmentedFootStand-v0", random_pushes=False, reset_noise_scale=0.0)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)
    action[3] = ankle  # the ankle actuator
    seen = set()
    for _ in range(8):
        _, _, terminated, _, info = env.step(action)
        seen.add(info["contact_mode"])
        if terminated:
            break
    assert seen & modes, seen


def test_lip_starts_off_centre_when_asked() -> None:
    """The LIP's slide is unlimited, so a reset position is used as given (not clipped to 0)."""
    env = gym.make("bobgym:LIPStand-v0")
    _, info = env.reset(seed=0, options={"joints": {"lip_x": 0.05}})
    assert info["com"][0] == pytest.approx(0.05)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_lean_range_draws_the_canonical_lean_from_the_seed(env_id):
    """``lean_range`` spreads the initial COM over the range (seeded), the ``joints`` option wins,
    and without it the reset draws are those of the default env."""
    lean = gym.make(env_id, lean_range=(-0.1, 0.1), reset_noise_scale=0.0, random_pushes=False)
    com = [lean.reset(seed=s)[1]["com"][0] for s in range(8)]
    again = [lean.reset(seed=s)[1]["com"][0] for s in range(8)]
    assert com == again and np.ptp(com) > 0.05 and max(np.abs(com)) < 0.11
    joint = lean.unwrapped.LEAN_JOINT
    fixed = lean.reset(seed=1, options={"joints": {joint: 0.0}})[1]["com"][0]
    home = gym.make(env_id, reset_noise_scale=0.0).reset(seed=1)[1]["com"][0]
    assert fixed == pytest.approx(home, abs=1e-12)
    np.testing.assert_array_equal(gym.make(env_id).reset(seed=2)[0],
                                  gym.make(env_id, lean_range=None).reset(seed=2)[0])  # fmt: skip
    with pytest.raises(ValueError, match="lean_range"):
        gym.make(env_id, lean_range=(0.1, -0.1))
