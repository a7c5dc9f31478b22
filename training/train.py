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

:class:`Experiment` takes a run through the steps of rl-zoo3's ``ExperimentManager``: set up the
run directory (:meth:`~Experiment.open`), build the envs and the model
(:meth:`~Experiment.build`), learn and save (:meth:`~Experiment.learn`); :func:`train` runs them.
``resume=True`` continues from the newest checkpoint (its model, normalisation statistics and
replay buffer) with the step count kept, up to the same target. The random streams are seeded
again from the run's seed, so a resumed run is reproducible but not identical to an unbroken one.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import time
from functools import partial
from pathlib import Path

import yaml

from bobgym.training.checkpoints import checkpoint_file, latest_checkpoint
from bobgym.training.config import Hyperparams, algorithm_class, load_hyperparams

EVAL_SEED_OFFSET = 10_000  # the evaluation env's seed is the run's seed plus this


def make_env(env_id: str, env_kwargs: dict):
    """One env of ``env_id`` (registers bobgym's ids first, so it works in worker processes)."""
    import gymnasium as gym

    import bobgym  # noqa: F401

    return gym.make(env_id, **env_kwargs)


def check_env_id(env_id: str) -> None:
    """A ValueError unless Gymnasium knows ``env_id`` (bobgym's ids are registered first)."""
    import gymnasium as gym

    import bobgym  # noqa: F401

    if env_id not in gym.registry:
        from bobgym.catalogue import env_ids

        raise ValueError(f"unknown env id {env_id!r}; bobgym's ids: {', '.join(env_ids())}")


def model_of_env(env_id: str) -> str | None:
    """Name of the bobgym model (:mod:`bobgym.catalogue`) the env simulates; None for an env
    that is not bobgym's."""
    from bobgym import catalogue

    try:
        return catalogue.env(env_id).model
    except ValueError:
        return None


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


def default_run_dir(algo: str, env_id: str, seed: int) -> Path:
    """``runs/train/<algo>_<env>_s<seed>``."""
    return Path("runs") / "train" / f"{algo}_{env_id}_s{seed}"


class Experiment:
    """One run of ``algo`` on ``env_id``: its settings, checked, and the steps of a session."""

    def __init__(
        self,
        env_id: str,
        algo: str,
        seed: int = 0,
        hyperparams: Path | None = None,
        out: Path | None = None,
        timesteps: int | None = None,
        n_envs: int | None = None,
        eval_freq: int = 25_000,
        save_freq: int = 50_000,
        eval_episodes: int = 5,
        init_from: Path | None = None,
        push: Path | None = None,
    ):
        algorithm_class(algo)
        check_env_id(env_id)
        self.init_from = None if init_from is None else check_init_from(init_from, env_id, algo)
        self.hp = load_hyperparams(algo, env_id, hyperparams)
        self.boundary = None  # the push-protocol boundary of protocol episodes
        if self.hp.protocol is not None:
            from bobgym.evaluation.scoring import load_push

            self.boundary = load_push(env_id, push)
        elif push is not None:
            raise ValueError("--push needs hyperparameters with a protocol entry, or dagger")
        for name, value in (
            ("timesteps", timesteps),
            ("n_envs", n_envs),
            ("eval_freq", eval_freq),
            ("save_freq", save_freq),
            ("eval_episodes", eval_episodes),
        ):
            if value is not None and value < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        self.env_id, self.algo, self.seed, self.timesteps = env_id, algo, seed, timesteps
        self.run_dir = Path(out) if out is not None else default_run_dir(algo, env_id, seed)
        self.n_envs = n_envs or self.hp.n_envs
        self.eval_freq, self.save_freq, self.eval_episodes = eval_freq, save_freq, eval_episodes

    @property
    def record_path(self) -> Path:
        return self.run_dir / "run.json"

    def open(self, resume: bool) -> dict:
        """The run's record: a new one, or (``resume``) the one in the run directory, checked to
        be a run of these settings, with its target updated by ``timesteps``."""
        if not self.record_path.exists():
            record = run_record(
                self.env_id, self.algo, self.seed, self.hp, self.timesteps or self.hp.n_timesteps
            )
            if self.init_from is not None:
                record["init_from"] = str(self.init_from)
            if self.boundary is not None:
                record["push_boundary"] = {"duration_s": self.boundary.duration,
                                           "body": self.boundary.body}  # fmt: skip
            return record
        if not resume:
            raise ValueError(f"{self.run_dir} already holds a run; resume it or choose another out")
        record = json.loads(self.record_path.read_text())
        for key, value in (("env", self.env_id), ("algo", self.algo), ("seed", self.seed)):
            if record[key] != value:
                raise ValueError(f"{self.run_dir} is a run of {key} {record[key]!r}, not {value!r}")
        record["target_timesteps"] = self.timesteps or record["target_timesteps"]
        return record

    def build(self, resume: bool):
        """``(model, evaluation env, checkpoint or None)``: the training envs (normalised as the
        hyperparameters say) and the model on them, new or from the newest checkpoint."""
        import torch
        from stable_baselines3.common.utils import set_random_seed
        from stable_baselines3.common.vec_env import VecNormalize

        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / "config.yml").write_text(
            yaml.safe_dump({self.env_id: self.hp.raw}, sort_keys=False)
        )
        torch.set_num_threads(1)  # small MLPs: one thread is fastest and leaves cores to the envs
        set_random_seed(self.seed)
        venv = self._vec_env(self.n_envs, self.seed)
        eval_env = self._vec_env(1, self.seed + EVAL_SEED_OFFSET)
        checkpoint = latest_checkpoint(self.run_dir) if resume else None
        cls = algorithm_class(self.algo)
        tensorboard = _tensorboard_dir(self.run_dir)
        normalize = self.hp.normalize
        if checkpoint is not None:
            if normalize is not None:
                stats = checkpoint_file(checkpoint[1], "vecnormalize")
                venv = VecNormalize.load(str(stats), venv)
            model = cls.load(str(checkpoint[1]), env=venv, tensorboard_log=tensorboard)
            model.set_random_seed(self.seed)
            if self.algo == "sac":
                model.load_replay_buffer(str(checkpoint_file(checkpoint[1], "replay_buffer")))
        else:
            if normalize is not None:
                venv = VecNormalize(venv, gamma=self.hp.gamma, **normalize)
            model = cls(
                self.hp.policy,
                venv,
                seed=self.seed,
                tensorboard_log=tensorboard,
                verbose=0,
                policy_kwargs=self.hp.policy_kwargs or None,
                **self.hp.algo_kwargs,
            )
            if self.init_from is not None:
                warm_start(model, self.init_from)
        if normalize is not None:
            kwargs = {k: v for k, v in normalize.items() if k != "norm_reward"}
            eval_env = VecNormalize(
                eval_env, training=False, norm_reward=False, gamma=self.hp.gamma, **kwargs
            )
        return model, eval_env, checkpoint

    def learn(
        self, record: dict, model, eval_env, new: bool, progress: bool, command: list[str]
    ) -> dict:
        """One session: learn up to the record's target, save the model and its normalisation
        statistics, and write the session into ``run.json``; returns the record."""
        start = int(model.num_timesteps)
        target = record["target_timesteps"]
        session = {"command": command, "start_timesteps": start, "n_envs": self.n_envs}
        record["sessions"].append(session)
        self.record_path.write_text(json.dumps(record, indent=2))
        t0 = time.perf_counter()
        if start < target:
            from bobgym.training.callbacks import callbacks

            model.learn(
                total_timesteps=target - start,
                callback=callbacks(self.run_dir, self.algo, eval_env, self.n_envs,
                                   self.eval_freq, self.save_freq, self.eval_episodes,
                                   self.hp.critic_warmup),
                reset_num_timesteps=new,
                tb_log_name=self.algo,
                progress_bar=_progress_bar(progress),
            )  # fmt: skip
        wall = time.perf_counter() - t0
        model.save(str(self.run_dir / "model.zip"))
        if self.hp.normalize is not None:
            model.get_vec_normalize_env().save(str(self.run_dir / "vecnormalize.pkl"))
        model.get_env().close()
        eval_env.close()
        steps = int(model.num_timesteps) - start
        session.update(
            end_timesteps=int(model.num_timesteps),
            wall_s=round(wall, 2),
            steps_per_s=round(steps / wall, 1) if wall > 0 and steps else None,
        )
        record["timesteps"] = int(model.num_timesteps)
        self.record_path.write_text(json.dumps(record, indent=2))
        return record

    def _vec_env(self, n_envs: int, seed: int):
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        if self.boundary is None:
            factory = partial(make_env, self.env_id, self.hp.env_kwargs)
        else:
            from bobgym.training.protocol import make_protocol_env

            factory = partial(make_protocol_env, self.env_id, self.hp.env_kwargs, self.boundary,
                              self.hp.protocol)  # fmt: skip
        return make_vec_env(
            factory,
            n_envs=n_envs,
            seed=seed,
            vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv,
        )


def check_init_from(path: Path, env_id: str, algo: str) -> Path:
    """A run directory to start from: a PPO ``model.zip`` with its ``vecnormalize.pkl`` and
    ``run.json``, trained on this env and model (:func:`~bobgym.training.agents.check_record`);
    a one-line ValueError otherwise."""
    from bobgym.training.agents import algo_of, check_record

    path = Path(path)
    if algo != "ppo":
        raise ValueError(f"--init-from starts a PPO run from a PPO policy, not a {algo} run")
    missing = [n for n in ("model.zip", "vecnormalize.pkl", "run.json") if not (path / n).exists()]
    if missing:
        raise ValueError(f"--init-from {path}: no {', '.join(missing)} there")
    source = json.loads((path / "run.json").read_text())
    check_record(source, env_id, path)
    if algo_of(path / "model.zip", source) != "ppo":
        raise ValueError(f"--init-from {path}: not a PPO run")
    return path


def warm_start(model, source: Path) -> None:
    """Fine-tuning: ``model`` takes the policy and value weights and the observation statistics
    of the run in ``source`` (e.g. a distilled student), keeping its own action noise
    (``log_std_init`` of its hyperparameters). The statistics are frozen (the policy was fit on
    them: updating them with the new run's states moves its inputs, and within 20k steps that
    tipped a distilled student's foot at every push), so are the reward's."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    weights = PPO.load(str(source / "model.zip"), device="cpu").policy.state_dict()
    own = model.policy.state_dict()
    shapes = {k: tuple(v.shape) for k, v in own.items() if k != "log_std"}
    if shapes != {k: tuple(v.shape) for k, v in weights.items() if k != "log_std"}:
        raise ValueError(f"--init-from {source}: its policy's architecture is not this run's")
    model.policy.load_state_dict({**weights, "log_std": own["log_std"]})
    venv = model.get_vec_normalize_env()
    if venv is not None:
        stats = VecNormalize.load(str(source / "vecnormalize.pkl"), venv.venv)
        venv.obs_rms, venv.training = stats.obs_rms, False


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
    init_from: Path | None = None,
    push: Path | None = None,
) -> dict:
    """Train (or resume) one run, new or (``init_from``) fine-tuning the PPO policy of another
    run, its episodes push-protocol trials of the boundary ``push`` where the hyperparameters
    have a ``protocol`` entry; returns its ``run.json`` record and ``run_dir``."""
    experiment = Experiment(env_id, algo, seed, hyperparams, out, timesteps, n_envs, eval_freq,
                            save_freq, eval_episodes, init_from, push)  # fmt: skip
    record = experiment.open(resume)
    if record.get("timesteps", 0) < record["target_timesteps"]:  # else finished: nothing to do
        model, eval_env, checkpoint = experiment.build(resume)
        record = experiment.learn(record, model, eval_env, checkpoint is None, progress,
                                  command or sys.argv)  # fmt: skip
    return {**record, "run_dir": str(experiment.run_dir)}
