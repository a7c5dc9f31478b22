"""Residual policies over the baseline controller: the wrapper, training and reloading."""

import numpy as np
import pytest

from bobgym.envs.baseline import StandingController
from bobgym.training.agents import load_agent
from bobgym.training.residual import BaselineResidual, compose, parse_wrapper
from bobgym.training.train import make_env, train

WRAPPER = "bobgym.training.residual.BaselineResidual"
PUSH = {"push": {"magnitude": 60.0, "direction": 1, "duration": 0.1, "onset": 0.05}}


@pytest.mark.parametrize("env_id", ["SegmentedFootStand-v0", "LIPStand-v0"])
def test_zero_residual_is_the_baseline(env_id):
    """With a zero correction the wrapped env follows the baseline controller step for step."""
    raw, wrapped = make_env(env_id, {}), make_env(env_id, {}, (WRAPPER, {"scale": 0.5}))
    controller = StandingController(raw)
    obs, _ = raw.reset(seed=4, options=PUSH)
    obs_w, _ = wrapped.reset(seed=4, options=PUSH)
    zero = np.zeros(raw.action_space.shape, dtype=np.float32)
    for _ in range(40):
        obs, *_ = raw.step(controller(obs))
        obs_w, *_ = wrapped.step(zero)
        np.testing.assert_array_equal(obs_w, obs)
    assert np.abs(obs[raw.unwrapped.obs_slices["qvel"]]).max() > 1e-3  # the push moved it


def test_compose_scales_and_clips():
    base = np.array([0.9, -0.2, 0.0], dtype=np.float32)
    out = compose(base, np.array([1.0, -3.0, 0.4]), 0.5)
    np.testing.assert_allclose(out, [1.0, -0.7, 0.2], atol=1e-7)


@pytest.mark.parametrize(
    ("value", "message"),
    [("nope", "unknown env_wrapper"), ({WRAPPER: {}, "x": 1}, "name or"), ([WRAPPER], "name or")],
)
def test_bad_wrapper_entries(value, message):
    with pytest.raises(ValueError, match=message):
        parse_wrapper(value)


def test_bad_scale():
    with pytest.raises(ValueError, match="scale"):
        BaselineResidual(make_env("LIPStand-v0", {}), scale=0.0)


def test_residual_run_trains_and_reloads_with_its_baseline(tmp_path):
    yml = tmp_path / "ppo.yml"
    yml.write_text(f"""LIPStand-v0:
  n_envs: 1
  normalize: true
  n_steps: 64
  batch_size: 32
  n_epochs: 1
  policy_kwargs: {{net_arch: [16]}}
  env_wrapper: {{{WRAPPER}: {{scale: 0.25}}}}
""")
    run = tmp_path / "run"
    train("LIPStand-v0", "ppo", timesteps=64, hyperparams=yml, out=run, eval_freq=64,
          save_freq=64, eval_episodes=1, progress=False)  # fmt: skip
    env = make_env("LIPStand-v0", {})
    agent = load_agent(str(run), "LIPStand-v0", env)
    assert agent.residual is not None and agent.residual.scale == 0.25
    obs, _ = env.reset(seed=0, options=PUSH)
    policy, _ = agent.model.predict(agent.normalization.normalize_obs(obs), deterministic=True)
    expected = compose(StandingController(env)(obs), policy, 0.25)
    np.testing.assert_array_equal(agent(obs), expected)
