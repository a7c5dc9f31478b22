"""Training hyperparameters per env id, in rl-zoo3's YAML layout (``hyperparams/<algo>.yml``).

Each file maps an env id to its settings. The special keys are ``n_envs``, ``n_timesteps``,
``policy``, ``normalize`` (``true``/``false`` or ``VecNormalize`` keyword arguments; its reward
discount is the algorithm's ``gamma``, as in rl-zoo3), ``env_kwargs``, ``policy_kwargs``,
``critic_warmup`` (env steps with the actor frozen, for a fine-tune: ours, not rl-zoo3's) and
``protocol`` (episodes are push-protocol trials, :mod:`bobgym.training.protocol`: a mapping of
``fractions`` and ``horizon_s``, possibly empty; ours too); every other key is a keyword
argument of the algorithm. Two rl-zoo3 conventions are kept:
``"lin_<value>"`` is a schedule decaying linearly to 0, and ``policy_kwargs.activation_fn`` names
a ``torch.nn`` activation (:data:`ACTIVATIONS`). Unlike rl-zoo3, nothing is evaluated as Python:
``policy_kwargs`` is a YAML mapping. :mod:`bobgym.training.zoo` writes the files that rl-zoo3
itself reads.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import yaml

ALGOS = ("ppo", "sac")
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
#: ``policy_kwargs.activation_fn`` names and their ``torch.nn`` classes
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}
SPECIAL = ("n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "policy_kwargs",
           "critic_warmup", "protocol")  # fmt: skip


@dataclass(frozen=True)
class LinearSchedule:
    """``initial * progress_remaining``: SB3 calls it with 1 at the start and 0 at the end."""

    initial: float

    def __call__(self, progress_remaining: float) -> float:
        return self.initial * progress_remaining


@dataclass
class Hyperparams:
    """The settings of one (algo, env id), ready for the algorithm's constructor."""

    algo: str
    env_id: str
    n_envs: int
    n_timesteps: int
    policy: str
    normalize: dict | None  # VecNormalize keyword arguments but gamma, None: no normalisation
    gamma: float  # the algorithm's discount (also VecNormalize's)
    env_kwargs: dict = field(default_factory=dict)
    policy_kwargs: dict = field(default_factory=dict)
    algo_kwargs: dict = field(default_factory=dict)
    critic_warmup: int = 0  # env steps with the actor frozen (a fine-tune's critic learns first)
    protocol: dict | None = None  # ProtocolEpisodes keyword arguments; None: the env's own resets
    raw: dict = field(default_factory=dict)  # the YAML entry as written (saved in the run dir)


def algorithm_class(algo: str):
    """The stable-baselines3 class of ``algo`` (``ppo`` or ``sac``)."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; choose one of {', '.join(ALGOS)}")
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo]


def default_file(algo: str) -> Path:
    """The shipped hyperparameter file of ``algo``."""
    algorithm_class(algo)
    return Path(str(resources.files(__package__).joinpath("hyperparams", f"{algo}.yml")))


def load_hyperparams(algo: str, env_id: str, path: Path | None = None) -> Hyperparams:
    """The entry of ``env_id`` in ``path`` (default: the shipped file of ``algo``), checked."""
    cls = algorithm_class(algo)
    path = Path(path) if path is not None else default_file(algo)
    try:
        table = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read hyperparameters {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        at = f" at line {where.line + 1}" if where is not None else ""
        raise ValueError(f"{path}: not valid YAML{at}") from None
    if not isinstance(table, dict):
        raise ValueError(f"{path}: expected a mapping of env ids to hyperparameters")
    if env_id not in table:
        known = ", ".join(sorted(map(str, table))) or "none"
        raise ValueError(f"{path} has no {algo} hyperparameters for {env_id!r} (has: {known})")
    entry = table[env_id]
    if not isinstance(entry, dict):
        raise ValueError(f"{path}: the entry of {env_id} must be a mapping")
    parameters = inspect.signature(cls.__init__).parameters
    unknown = sorted(set(entry) - (set(parameters) - {"self", "env", "policy"}) - set(SPECIAL))
    if unknown:
        raise ValueError(f"{path}: {env_id}: unknown {algo} hyperparameter(s) {unknown}")
    algo_kwargs = {k: _schedule(k, v) for k, v in entry.items() if k not in SPECIAL}
    for key in ("seed", "tensorboard_log", "verbose"):
        if key in algo_kwargs:
            raise ValueError(f"{path}: {env_id}: {key!r} is set by `bobgym train`, not the YAML")
    return Hyperparams(
        algo=algo,
        env_id=env_id,
        n_envs=_positive_int(entry.get("n_envs", 1), "n_envs", path),
        n_timesteps=_positive_int(entry.get("n_timesteps", 1_000_000), "n_timesteps", path),
        policy=str(entry.get("policy", "MlpPolicy")),
        normalize=normalize_kwargs(entry.get("normalize", False), path),
        gamma=float(algo_kwargs.get("gamma", parameters["gamma"].default)),
        env_kwargs=_mapping(entry.get("env_kwargs"), "env_kwargs", path),
        policy_kwargs=_policy_kwargs(_mapping(entry.get("policy_kwargs"), "policy_kwargs", path)),
        algo_kwargs=algo_kwargs,
        critic_warmup=_count(entry.get("critic_warmup", 0), "critic_warmup", path),
        protocol=_protocol(entry.get("protocol"), path) if "protocol" in entry else None,
        raw=dict(entry),
    )


def _positive_int(value, name: str, path: Path) -> int:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{path}: {name} must be a number, got {value!r}") from None
    if number != int(number) or number < 1:
        raise ValueError(f"{path}: {name} must be a positive integer, got {value!r}")
    return int(number)


def _count(value, name: str, path: Path) -> int:
    return 0 if value == 0 else _positive_int(value, name, path)


def _mapping(value, name: str, path: Path) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ValueError(f"{path}: {name} must be a mapping, got {value!r}")
    return dict(value)


def _protocol(value, path: Path) -> dict:
    from bobgym.training.protocol import ProtocolEpisodes, check_fractions, check_horizon

    value = _mapping(value, "protocol", path)
    known = [
        k for k in inspect.signature(ProtocolEpisodes).parameters if k not in ("env", "boundary")
    ]
    unknown = sorted(set(value) - set(known))
    if unknown:
        raise ValueError(f"{path}: protocol takes {' and '.join(known)}, not {unknown}")
    try:
        if "fractions" in value:
            value["fractions"] = check_fractions(value["fractions"])
        if "horizon_s" in value:
            value["horizon_s"] = check_horizon(value["horizon_s"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: protocol: {exc}") from None
    return value


def normalize_kwargs(value, path: Path) -> dict | None:
    """A ``normalize`` setting as ``VecNormalize`` keyword arguments, None for none."""
    if value is True:
        return {}
    if value is False or value is None:
        return None
    if isinstance(value, dict):
        if "gamma" in value:
            raise ValueError(f"{path}: normalize takes no gamma (it is the algorithm's gamma)")
        return dict(value)
    raise ValueError(f"{path}: normalize must be true, false or a mapping, got {value!r}")


def _schedule(key: str, value):
    if isinstance(value, str) and value.startswith("lin_") and key in SCHEDULED:
        try:
            return LinearSchedule(float(value[4:]))
        except ValueError:
            raise ValueError(f"{key}: bad linear schedule {value!r} (want lin_<number>)") from None
    return value


def _policy_kwargs(kwargs: dict) -> dict:
    name = kwargs.get("activation_fn")
    if name is None:
        return kwargs
    if name not in ACTIVATIONS:
        raise ValueError(
            f"policy_kwargs.activation_fn {name!r}: choose one of {', '.join(ACTIVATIONS)}"
        )
    from torch import nn

    return {**kwargs, "activation_fn": getattr(nn, ACTIVATIONS[name])}
