"""The callbacks of a ``bobgym train`` session (:mod:`bobgym.training.train`'s run directory)."""

from __future__ import annotations

from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback

from bobgym.training.checkpoints import checkpoint_file, checkpoints


class PrunedCheckpoint(CheckpointCallback):
    """CheckpointCallback that keeps only the newest two checkpoints' replay buffers (SAC's are
    hundreds of MB); every checkpoint keeps its normalisation statistics (a few kB), without
    which its policy cannot be evaluated."""

    def _on_step(self) -> bool:
        saved = self.n_calls % self.save_freq == 0
        result = super()._on_step()
        if saved:
            for _, old in checkpoints(Path(self.save_path))[:-2]:
                checkpoint_file(old, "replay_buffer").unlink(missing_ok=True)
        return result


class SaveNormalization(BaseCallback):
    """On a new best model, save the training env's normalisation statistics to ``path``."""

    def __init__(self, path: Path):
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        venv = self.model.get_vec_normalize_env()
        if venv is not None:
            venv.save(str(self.path))
        return True


class CriticWarmup(BaseCallback):
    """Fine-tuning: the actor (policy layers, action head, action noise) is frozen for the first
    ``steps`` env steps, so that PPO's first updates follow a value function fit to the start
    policy, not a random one (a random critic's advantages undid a distilled student)."""

    def __init__(self, steps: int):
        super().__init__()
        self.steps, self.frozen = steps, False

    def _freeze(self, frozen: bool) -> None:
        p = self.model.policy
        for tensor in (*p.mlp_extractor.policy_net.parameters(), *p.action_net.parameters(),
                       p.log_std):  # fmt: skip
            tensor.requires_grad_(not frozen)
        self.frozen = frozen

    def _on_training_start(self) -> None:
        self._freeze(self.model.num_timesteps < self.steps)

    def _on_step(self) -> bool:
        if self.frozen and self.model.num_timesteps >= self.steps:
            self._freeze(False)
        return True


def callbacks(
    run_dir: Path,
    algo: str,
    eval_env,
    n_envs: int,
    eval_freq: int,
    save_freq: int,
    eval_episodes: int,
    critic_warmup: int = 0,
) -> list[BaseCallback]:
    """Checkpoints every ``save_freq`` and evaluations every ``eval_freq`` env steps (over all
    ``n_envs``) into ``run_dir``; a frozen actor for the first ``critic_warmup`` steps."""
    checkpoint = PrunedCheckpoint(
        save_freq=max(save_freq // n_envs, 1),
        save_path=str(run_dir / "checkpoints"),
        save_vecnormalize=True,
        save_replay_buffer=algo == "sac",
    )
    evaluation = EvalCallback(
        eval_env,
        callback_on_new_best=SaveNormalization(run_dir / "best" / "vecnormalize.pkl"),
        n_eval_episodes=eval_episodes,
        eval_freq=max(eval_freq // n_envs, 1),
        log_path=str(run_dir / "eval"),
        best_model_save_path=str(run_dir / "best"),
        deterministic=True,
        verbose=0,
    )
    return [checkpoint, evaluation] + ([CriticWarmup(critic_warmup)] if critic_warmup else [])
