"""Agents to evaluate: the baseline controller, the expert, the shipped agents (``pretrained``:
the best one shipped for the env, for FlatFootStand-v0 the expert distilled and fine-tuned with
PPO; ``ppo``: the PPO agent trained from scratch, which is ``pretrained`` where nothing better is
shipped), or a trained run.

An agent is a callable ``action = agent(obs)`` on the raw observation of one env. A trained
agent is a stable-baselines3 model zip plus its ``VecNormalize`` statistics.

**Security:** SB3 model zips and ``vecnormalize.pkl`` files are Python pickles, and loading a
pickle can run arbitrary code. ``load_agent`` loads only the agents shipped in
``bobgym/training/pretrained/`` and paths the user names; never point it at files you do not trust.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bobgym.training.checkpoints import CHECKPOINT, checkpoint_file
from bobgym.training.config import algorithm_class, normalize_kwargs

PRETRAINED_DIR = Path(__file__).parent / "pretrained"
# agent name: its folders in <env id>/, the first that holds a model.zip
SHIPPED = {"pretrained": ("",), "ppo": ("ppo", "")}


class PolicyAgent:
    """A trained SB3 model acting deterministically on observations normalised as in training."""

    def __init__(self, model, normalization=None):
        self.model = model
        self.normalization = normalization

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.normalization is not None:
            obs = self.normalization.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=True)
        return action


@dataclass(frozen=True)
class AgentSpec:
    """A picklable recipe for an agent (``baseline``, ``pretrained`` or a path) of ``env_id``;
    calling it with the env builds the agent (in each evaluation worker). ``push``: the
    push-protocol boundary the expert's plans start from (:func:`load_agent`)."""

    spec: str
    env_id: str
    push: Path | None = None

    def __call__(self, env):
        return load_agent(self.spec, self.env_id, env, self.push)


def pretrained_dir(env_id: str, name: str = "pretrained") -> Path:
    """Where the shipped agent ``name`` (:data:`SHIPPED`) of ``env_id`` lies (it may not exist)."""
    folders = [PRETRAINED_DIR / env_id / f for f in SHIPPED[name]]
    return next((f for f in folders if (f / "model.zip").exists()), folders[0])


def resolve(spec: str, env_id: str) -> tuple[Path, Path | None, dict | None]:
    """``(model zip, vecnormalize.pkl or None, run.json record or None)`` of an agent path."""
    if spec in SHIPPED:
        path = pretrained_dir(env_id, spec)
        if not (path / "model.zip").exists():
            raise ValueError(
                f"no {spec} agent is shipped for {env_id}; train one with `bobgym train` and "
                "pass its run directory as the agent"
            )
    else:
        path = Path(spec)
        if not path.exists():
            raise ValueError(
                f"agent {spec!r}: no such file or directory (use pretrained, ppo, "
                "baseline, a run directory or a model zip)"
            )
    if path.is_dir():
        model = path / "model.zip"
        if not model.exists():
            raise ValueError(f"agent {spec!r}: {path} has no model.zip")
        normalization = path / "vecnormalize.pkl"
        record = path / "run.json"
    else:
        model = path
        is_checkpoint = CHECKPOINT.fullmatch(path.name) is not None
        normalization = (
            checkpoint_file(path, "vecnormalize")
            if is_checkpoint
            else path.with_name("vecnormalize.pkl")
        )
        record = next((d / "run.json" for d in path.parents[:2] if (d / "run.json").exists()),
                      path.with_name("run.json"))  # fmt: skip
    run = json.loads(record.read_text()) if record.exists() else None
    if normalization.exists():
        return model, normalization, run
    norm = normalize_kwargs(((run or {}).get("hyperparams") or {}).get("normalize"), record)
    if norm is not None and norm.get("norm_obs", True):
        raise ValueError(
            f"agent {spec!r}: its run normalised the observations, but {normalization} is "
            "missing (the policy would act on unnormalised inputs)"
        )
    return model, None, run


def check_record(run: dict | None, env_id: str, where: Path) -> None:
    """Refuse an agent trained on another env or on a different model (MJCF hash)."""
    if run is None:
        return
    from bobgym.models import model_hash

    if run.get("env") != env_id:
        raise ValueError(f"{where} was trained on {run.get('env')!r}, not {env_id!r}")
    model = run.get("model")
    if model and run.get("model_hash") != model_hash(model):
        raise ValueError(
            f"{where} was trained on model {model!r} hash {run.get('model_hash')}; the current "
            f"model's hash is {model_hash(model)}: retrain it"
        )


def algo_of(model_zip: Path, run: dict | None) -> str:
    """``ppo`` or ``sac``: from run.json, else from the policy class stored in the zip."""
    if run is not None and "algo" in run:
        return run["algo"]
    try:
        with zipfile.ZipFile(model_zip) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, ValueError, OSError):
        raise ValueError(f"{model_zip}: not a stable-baselines3 model zip") from None
    module = str(data.get("policy_class", {}).get("__module__", ""))
    return "sac" if ".sac." in module else "ppo"


def load_policy(spec: str, env_id: str, env) -> PolicyAgent:
    """The trained agent named by ``spec`` (``pretrained``, ``ppo`` or a path) for ``env``."""
    model_zip, normalization, run = resolve(spec, env_id)
    check_record(run, env_id, model_zip)
    cls = algorithm_class(algo_of(model_zip, run))
    try:
        model = cls.load(str(model_zip), device="cpu")
    except Exception as exc:  # SB3 raises many kinds for a broken file; name it in one line
        raise ValueError(
            f"{model_zip}: cannot load the {cls.__name__} model ({type(exc).__name__}: {exc})"
        ) from None
    if model.observation_space.shape != env.observation_space.shape:
        raise ValueError(
            f"{model_zip}: observations of shape {model.observation_space.shape}, but {env_id} "
            f"has {env.observation_space.shape}"
        )
    stats = None
    if normalization is not None:
        try:
            with open(normalization, "rb") as f:
                stats = pickle.load(f)  # a VecNormalize without its venv: only obs_rms is used
        except Exception as exc:
            raise ValueError(f"{normalization}: cannot load ({type(exc).__name__})") from None
    return PolicyAgent(model, stats)


def load_agent(spec: str, env_id: str, env, push: Path | None = None):
    """``baseline`` (the env's baseline policy, :func:`bobgym.catalogue.load_baseline`),
    ``expert`` (the labeler's plans tracked, :class:`bobgym.evaluation.expert.ExpertAgent`;
    whole-body standing envs; its plans warm-started from the J* optima of the push-protocol
    boundary ``push`` where given), ``pretrained``, ``ppo`` or a path."""
    if spec == "baseline":
        from bobgym.catalogue import load_baseline

        return load_baseline(env_id, env)
    if spec == "expert":
        from bobgym.evaluation.expert import ExpertAgent

        return ExpertAgent(env, push=push)
    return load_policy(spec, env_id, env)
