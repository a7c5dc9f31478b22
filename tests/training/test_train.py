"""Training: a few hundred steps, the run directory, reload, resume; bad input."""

import json
import pickle

import numpy as np
import pytest

from bobgym.cli import main
from bobgym.training.agents import load_agent
from bobgym.training.checkpoints import checkpoint_file
from bobgym.training.config import LinearSchedule, load_hyperparams
from bobgym.training.train import make_env, train

TINY = {
    "ppo": """LIPStand-v0:
  n_envs: 1
  policy: MlpPolicy
  normalize: true
  n_steps: 64
  batch_size: 32
  n_epochs: 1
  gamma: 0.9
  learning_rate: lin_3e-4
  policy_kwargs: {net_arch: [16], activation_fn: tanh}
""",
    "sac": """LIPStand-v0:
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_starts: 32
  buffer_size: 1000
  batch_size: 16
  gamma: 0.95
  policy_kwargs: {net_arch: [16]}
""",
}
GAMMA = {"ppo": 0.9, "sac": 0.95}


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_train_reload_and_resume(tmp_path, algo):
    yml = tmp_path / f"{algo}.yml"
    yml.write_text(TINY[algo])
    run = tmp_path / "run"
    args = dict(env_id="LIPStand-v0", algo=algo, seed=3, hyperparams=yml, out=run,
                eval_freq=64, save_freq=64, eval_episodes=1, progress=False)  # fmt: skip
    first = train(timesteps=128, **args)
    assert first["timesteps"] == 128 and first["seed"] == 3 and first["model_hash"]
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "best/best_model.zip",
                 "checkpoints/rl_model_128_steps.zip", "eval/evaluations.npz"):  # fmt: skip
        assert (run / name).exists(), name
    if algo == "sac":
        assert (run / "checkpoints/rl_model_replay_buffer_128_steps.pkl").exists()
    # VecNormalize discounts the returns it normalises by with the algorithm's gamma
    with open(run / "vecnormalize.pkl", "rb") as f:
        assert pickle.load(f).gamma == GAMMA[algo]
    with pytest.raises(ValueError, match="resume it"):
        train(timesteps=192, **args)
    resumed = train(timesteps=192, resume=True, **args)
    assert resumed["timesteps"] == 192
    # every checkpoint keeps its statistics; one without them is refused, not run unnormalised
    oldest = run / "checkpoints/rl_model_64_steps.zip"
    env = make_env("LIPStand-v0", {})
    assert load_agent(str(oldest), "LIPStand-v0", env).normalization is not None
    checkpoint_file(oldest, "vecnormalize").unlink()
    with pytest.raises(ValueError, match="normalised the observations"):
        load_agent(str(oldest), "LIPStand-v0", env)
    assert [s["start_timesteps"] for s in resumed["sessions"]] == [0, 128]
    assert json.loads((run / "run.json").read_text())["timesteps"] == 192
    agent = load_agent(str(run), "LIPStand-v0", env)
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(np.asarray(agent(obs), dtype=np.float32))


def test_hyperparams_of_the_shipped_files():
    hp = load_hyperparams("ppo", "SegmentedFootStand-v0")
    assert hp.n_envs == 2 and hp.normalize == {"norm_obs": True, "norm_reward": True}
    assert isinstance(hp.algo_kwargs["learning_rate"], LinearSchedule)
    assert load_hyperparams("sac", "FlatFootStand-v0").algo_kwargs["buffer_size"] == 200_000
    assert (hp.gamma, load_hyperparams("ppo", "BLIPMStand-v0").gamma) == (0.99, 0.995)
    assert load_hyperparams("sac", "LIPStand-v0").gamma == 0.99  # SAC's default


@pytest.mark.parametrize(
    ("text", "env", "algo", "message"),
    [
        ("LIPStand-v0: {n_steps: 64", "LIPStand-v0", "ppo", "not valid YAML"),
        ("LIPStand-v0: {n_stepz: 64}", "LIPStand-v0", "ppo", "unknown ppo hyperparameter"),
        ("LIPStand-v0: {n_envs: 0}", "LIPStand-v0", "ppo", "positive integer"),
        ("LIPStand-v0: {}", "FlatFootStand-v0", "ppo", "no ppo hyperparameters"),
        ("LIPStand-v0: {}", "LIPStand-v0", "dqn", "unknown algo"),
        ("LIPStand-v0: {}", "NoSuchEnv-v0", "ppo", "unknown env id"),
        ("LIPStand-v0: {env_wrapper: os.system}", "LIPStand-v0", "ppo", "unknown ppo hyper"),
        ("LIPStand-v0: {normalize: {gamma: 0.9}}", "LIPStand-v0", "ppo", "takes no gamma"),
        ("LIPStand-v0: {n_envs: 2}", "LIPStand-v0", "ppo", "timesteps must be >= 1"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, text, env, algo, message):
    yml = tmp_path / "h.yml"
    yml.write_text(text)
    timesteps = "0" if "timesteps" in message else "64"
    argv = ["train", "--env", env, "--algo", algo, "--hyperparams", str(yml), "--out",
            str(tmp_path / "run"), "--timesteps", timesteps]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_init_from_starts_with_the_source_policy(tmp_path, capsys):
    """Fine-tuning: the new run's policy acts as the source's did before it learns (the
    source's weights and observation statistics, the new run's own action noise)."""
    yml = tmp_path / "ppo.yml"
    yml.write_text(TINY["ppo"])
    args = dict(env_id="LIPStand-v0", algo="ppo", hyperparams=yml, eval_freq=64, save_freq=64,
                eval_episodes=1, progress=False)  # fmt: skip
    train(timesteps=128, out=tmp_path / "source", seed=1, **args)
    tuned = train(timesteps=64, out=tmp_path / "tuned", seed=2, init_from=tmp_path / "source",
                  **args)  # fmt: skip
    assert tuned["init_from"] == str(tmp_path / "source")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from bobgym.training.train import warm_start

    venv = VecNormalize(DummyVecEnv([lambda: make_env("LIPStand-v0", {})]))
    fresh = PPO("MlpPolicy", venv, seed=5, policy_kwargs={"net_arch": [16]}, n_steps=64)
    warm_start(fresh, tmp_path / "source")
    env = make_env("LIPStand-v0", {})
    source = load_agent(str(tmp_path / "source"), "LIPStand-v0", env)
    obs, _ = env.reset(seed=0)
    norm = venv.normalize_obs(obs)
    mine = np.clip(fresh.predict(norm, deterministic=True)[0], -1, 1)
    np.testing.assert_allclose(mine, source(obs), atol=1e-6)
    argv = ["train", "--env", "LIPStand-v0", "--algo", "sac", "--hyperparams", str(yml),
            "--out", str(tmp_path / "x"), "--init-from", str(tmp_path / "source")]  # fmt: skip
    assert main(argv) == 2
    assert "--init-from starts a PPO run" in capsys.readouterr().err
    argv[4], argv[-1] = "ppo", str(tmp_path / "nothing")
    assert main(argv) == 2
    assert "no model.zip" in capsys.readouterr().err


def test_critic_warmup_keeps_the_actor_and_trains_the_critic(tmp_path):
    """With ``critic_warmup`` covering the whole run, the fine-tuned actor is the source's,
    weight for weight, and only the value function has learned."""
    import torch
    from stable_baselines3 import PPO

    source_yml, tuned_yml = tmp_path / "ppo.yml", tmp_path / "tuned.yml"
    source_yml.write_text(TINY["ppo"])
    tuned_yml.write_text(TINY["ppo"] + "  critic_warmup: 128\n")
    args = dict(env_id="LIPStand-v0", algo="ppo", eval_freq=64, save_freq=64, eval_episodes=1,
                progress=False)  # fmt: skip
    train(timesteps=64, out=tmp_path / "source", hyperparams=source_yml, **args)
    train(timesteps=128, out=tmp_path / "tuned", hyperparams=tuned_yml,
          init_from=tmp_path / "source", **args)  # fmt: skip
    before, after = (PPO.load(str(tmp_path / d / "model.zip")).policy.state_dict()
                     for d in ("source", "tuned"))  # fmt: skip
    actor = [k for k in after if k.startswith(("mlp_extractor.policy_net", "action_net"))]
    critic = [k for k in after if k.startswith(("mlp_extractor.value_net", "value_net"))]
    assert actor and critic
    assert all(torch.equal(before[k], after[k]) for k in actor)
    assert not all(torch.equal(before[k], after[k]) for k in critic)
