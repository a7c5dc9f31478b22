"""Train a push-recovery policy with stable-baselines3 (``bobgym train``).

A run directory holds everything of one run::

    run.json                  env, algo, seed, package version, model hash, hyperparameters and
                              one entry per session (command, start step, wall time, steps/s)
    config.yml                the hyperparameter entry used (rl-zoo3's name)
    model.zip                 the final model        vecnormalize.pkl  its normalisation stats
    best/                     best model of the evaluations (best_model.zip, vecnormalize.pkl)
    checkpoints/              rl_model_<N>_steps.zip, rl_model_vecnormalize_<N>_steps.pkl and,
                              for SAC, rl_model_replay_buffer_<N>_steps.pkl (the last two kept)
    eval/evaluations.npz      EvalCallback's log        tb/  TensorBoard logs

``resume=True`` continues from the newest checkpoint (its model, normalisation statistics and
replay buffer) with the step count kept, up to the same target. The random streams are seeded
again from the run's seed, so a resumed run is reproducible but not identical to an unbroken one.
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
import time
from functools import partial
from pathlib import Path

import yaml

from bobgym.training.config import Hyperparams, algorithm_class, load_hyperparams

CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip$")
EVAL_SEED_OFFSET = 10_000  # the evaluation env's seed is the run's seed plus this


def make_env(env_id: str, env_kwargs: dict, wrapper: tuple[str, dict] | None = None):
    """One env of ``env_id`` (registers bobgym's ids first, so it works in worker processes),
    in the hyperparameters' ``env_wrapper`` if one is given."""
    import gymnasium as gym

    import bobgym  # noqa: F401
    from bobgym.training.residual import wrap

    return wrap(gym.make(env_id, **env_kwargs), wrapper)


def check_env_id(env_id: str) -> None:
    """A ValueError unless Gymnasium knows ``env_id`` (bobgym's ids are registered first)."""
    import gymnasium as gym

    import bobgym  # noqa: F401

    if env_id not in gym.registry:
        from bobgym.catalogue import env_ids

        raise ValueError(f"unknown env id {env_id!r}; bobgym's ids: {', '.join(env_ids())}")


def model_of_env(env_id: str) -> str | None:
    """Name of the bobgym model (``bobgym.models.MODELS``) the env simulates, if it is one."""
    from bobgym.models import MODELS, model_path

    env = make_env(env_id, {})
    path = str(getattr(env.unwrapped, "fullpath", ""))
    env.close()
    return next((name for name in MODELS if str(model_path(name)) == path), None)


def run_record(env_id: str, algo: str, seed: int, hp: Hyperparams, target: int) -> dict:
    """The identity part of ``run.json``."""
    from bobgym import __version__
    from bobgym.models import model_hash

    model = model_of_env(env_id)
    return {
        "env": env_id,
        "algo": algo,
        "seed": seed,
        "target_timesteps": target,
        "version": __version__,
        "model": model,
        "model_hash": model_hash(model) if model else None,
        "hyperparams": hp.raw,
        "sessions": [],
    }


def latest_checkpoint(run_dir: Path) -> tuple[int, Path] | None:
    """``(steps, model zip)`` of the newest checkpoint in ``run_dir/checkpoints``, if any."""
    found = [
        (int(m.group(1)), p)
        for p in (run_dir / "checkpoints").glob("rl_model_*_steps.zip")
        if (m := CHECKPOINT.search(p.name))
    ]
    return max(found) if found else None


def _checkpoint_file(zip_path: Path, kind: str) -> Path:
    steps = CHECKPOINT.search(zip_path.name).group(1)
    return zip_path.with_name(f"rl_model_{kind}_{steps}_steps.pkl")


def _callbacks(
    run_dir: Path,
    algo: str,
    eval_env,
    n_envs: int,
    eval_freq: int,
    save_freq: int,
    eval_episodes: int,
):
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

    class PrunedCheckpoint(CheckpointCallback):
        """CheckpointCallback that keeps only the newest two checkpoints' pickles."""

        def _on_step(self) -> bool:
            saved = self.n_calls % self.save_freq == 0
            result = super()._on_step()
            if saved:
                found = sorted(
                    Path(self.save_path).glob("rl_model_*_steps.zip"),
                    key=lambda p: int(CHECKPOINT.search(p.name).group(1)),
                )
                for old in found[:-2]:
                    for kind in ("vecnormalize", "replay_buffer"):
                        _checkpoint_file(old, kind).unlink(missing_ok=True)
            return result

    class SaveNormalization(BaseCallback):
        """On a new best model, save the training env's normalisation statistics beside it."""

        def _on_step(self) -> bool:
            venv = self.model.get_vec_normalize_env()
            if venv is not None:
                venv.save(str(run_dir / "best" / "vecnormalize.pkl"))
            return True

    checkpoint = PrunedCheckpoint(
        save_freq=max(save_freq // n_envs, 1),
        save_path=str(run_dir / "checkpoints"),
        save_vecnormalize=True,
        save_replay_buffer=algo == "sac",
    )
    evaluation = EvalCallback(
        eval_env,
        callback_on_new_best=SaveNormalization(),
        n_eval_episodes=eval_episodes,
        eval_freq=max(eval_freq // n_envs, 1),
        log_path=str(run_dir / "eval"),
        best_model_save_path=str(run_dir / "best"),
        deterministic=True,
        verbose=0,
    )
    return [checkpoint, evaluation]


def _vec_env(env_id: str, hp: Hyperparams, n_envs: int, seed: int):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    return make_vec_env(
        partial(make_env, env_id, hp.env_kwargs, hp.env_wrapper),
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv,
    )


def _tensorboard_dir(run_dir: Path) -> str | None:
    if importlib.util.find_spec("tensorboard") is None:
        print("bobgym train: tensorboard is not installed; no TensorBoard logs", file=sys.stderr)
        return None
    return str(run_dir / "tb")


def _progress_bar(wanted: bool) -> bool:
    if wanted and not all(importlib.util.find_spec(m) for m in ("tqdm", "rich")):
        print("bobgym train: no progress bar (it needs tqdm and rich)", file=sys.stderr)
        return False
    return wanted


def train(
    env_id: str,
    algo: str,
    timesteps: int | None = None,
    seed: int = 0,
    hyperparams: Path | None = None,
    out: Path | None = None,
    resume: bool = False,
    n_envs: int | None = None,
    eval_freq: int = 25_000,
    save_freq: int = 50_000,
    eval_episodes: int = 5,
    progress: bool = True,
    command: list[str] | None = None,
) -> dict:
    """Train (or resume) one run; returns its ``run.json`` record."""
    algorithm_class(algo)
    check_env_id(env_id)
    hp = load_hyperparams(algo, env_id, hyperparams)
    for name, value in (
        ("timesteps", timesteps),
        ("n_envs", n_envs),
        ("eval_freq", eval_freq),
        ("save_freq", save_freq),
        ("eval_episodes", eval_episodes),
    ):
        if value is not None and value < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    run_dir = Path(out) if out is not None else Path("runs") / "train" / f"{algo}_{env_id}_s{seed}"
    record_path = run_dir / "run.json"
    target = timesteps or hp.n_timesteps
    if record_path.exists():
        if not resume:
            raise ValueError(f"{run_dir} already holds a run; pass --resume or another --out")
        record = json.loads(record_path.read_text())
        for key, value in (("env", env_id), ("algo", algo), ("seed", seed)):
            if record[key] != value:
                raise ValueError(f"{run_dir} is a run of {key} {record[key]!r}, not {value!r}")
        target = timesteps or record["target_timesteps"]
        record["target_timesteps"] = target
        if record.get("timesteps", 0) >= target:
            return {**record, "run_dir": str(run_dir)}  # finished: nothing to resume
    else:
        record = run_record(env_id, algo, seed, hp, target)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.yml").write_text(yaml.safe_dump({env_id: hp.raw}, sort_keys=False))

    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)  # small MLPs: one thread is fastest and leaves cores to the envs
    set_random_seed(seed)
    workers = n_envs or hp.n_envs
    venv = _vec_env(env_id, hp, workers, seed)
    eval_env = _vec_env(env_id, hp, 1, seed + EVAL_SEED_OFFSET)
    checkpoint = latest_checkpoint(run_dir) if resume else None
    cls = algorithm_class(algo)
    tensorboard = _tensorboard_dir(run_dir)
    if checkpoint is not None:
        if hp.normalize is not None:
            venv = VecNormalize.load(str(_checkpoint_file(checkpoint[1], "vecnormalize")), venv)
        model = cls.load(str(checkpoint[1]), env=venv, tensorboard_log=tensorboard)
        model.set_random_seed(seed)
        if algo == "sac":
            model.load_replay_buffer(str(_checkpoint_file(checkpoint[1], "replay_buffer")))
    else:
        if hp.normalize is not None:
            venv = VecNormalize(venv, **hp.normalize)
        model = cls(
            hp.policy,
            venv,
            seed=seed,
            tensorboard_log=tensorboard,
            verbose=0,
            policy_kwargs=hp.policy_kwargs or None,
            **hp.algo_kwargs,
        )
    if hp.normalize is not None:
        eval_env = VecNormalize(
            eval_env,
            training=False,
            norm_reward=False,
            **{k: v for k, v in hp.normalize.items() if k != "norm_reward"},
        )
    start = int(model.num_timesteps)
    session = {"command": command or sys.argv, "start_timesteps": start, "n_envs": workers}
    record["sessions"].append(session)
    record_path.write_text(json.dumps(record, indent=2))
    t0 = time.perf_counter()
    if start < target:
        model.learn(
            total_timesteps=target - start,
            callback=_callbacks(
                run_dir, algo, eval_env, workers, eval_freq, save_freq, eval_episodes
            ),
            reset_num_timesteps=checkpoint is None,
            tb_log_name=algo,
            progress_bar=_progress_bar(progress),
        )
    wall = time.perf_counter() - t0
    model.save(str(run_dir / "model.zip"))
    if hp.normalize is not None:
        model.get_vec_normalize_env().save(str(run_dir / "vecnormalize.pkl"))
    venv.close()
    eval_env.close()
    steps = int(model.num_timesteps) - start
    session.update(
        end_timesteps=int(model.num_timesteps),
        wall_s=round(wall, 2),
        steps_per_s=round(steps / wall, 1) if wall > 0 and steps else None,
    )
    record["timesteps"] = int(model.num_timesteps)
    record_path.write_text(json.dumps(record, indent=2))
    return {**record, "run_dir": str(run_dir)}
