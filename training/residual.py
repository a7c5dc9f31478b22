"""Residual policies: an agent that corrects the baseline controller instead of replacing it.

Named in a hyperparameter entry with rl-zoo3's ``env_wrapper`` key, e.g.
``env_wrapper: {bobgym.training.residual.BaselineResidual: {scale: 0.5}}``. Training wraps every
env in it, and a trained agent whose ``run.json`` names it acts through the same composition
(:func:`compose`), so the policy alone is never run without its baseline.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from bobgym.envs.baseline import StandingController


def compose(base: np.ndarray, residual: np.ndarray, scale: float) -> np.ndarray:
    """The env action of a residual policy: ``clip(base + scale * residual, -1, 1)``."""
    residual = np.asarray(residual, dtype=np.float32)
    return np.clip(base + scale * np.clip(residual, -1.0, 1.0), -1.0, 1.0).astype(np.float32)


class BaselineResidual(gym.ActionWrapper):
    """The env acts ``compose(controller(obs), action, scale)``, where ``controller`` is the
    baseline (:class:`~bobgym.envs.baseline.StandingController`) and ``obs`` the latest raw
    observation; the action space stays ``Box(-1, 1)``."""

    def __init__(self, env: gym.Env, scale: float = 0.5):
        super().__init__(env)
        if not (isinstance(scale, (int, float)) and scale > 0):
            raise ValueError(f"BaselineResidual scale must be a number > 0, got {scale!r}")
        self.scale = float(scale)
        self.controller = StandingController(env)
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(self.action(action))
        self._obs = obs
        return obs, reward, terminated, truncated, info

    def action(self, action):
        if self._obs is None:
            raise RuntimeError("BaselineResidual: call reset() before step()")
        return self.correct(self._obs, action)

    def correct(self, obs: np.ndarray, action) -> np.ndarray:
        """The env action for the raw observation ``obs`` and the policy's ``action``."""
        return compose(self.controller(obs), action, self.scale)


#: the wrappers a hyperparameter entry may name (nothing is imported from a YAML string)
WRAPPERS = {"bobgym.training.residual.BaselineResidual": BaselineResidual}


def parse_wrapper(value) -> tuple[str, dict] | None:
    """``(name, kwargs)`` of an ``env_wrapper`` entry (a name, or a one-key mapping name ->
    kwargs), checked against :data:`WRAPPERS`; None for none."""
    if value is None:
        return None
    if isinstance(value, str):
        name, kwargs = value, {}
    elif isinstance(value, dict) and len(value) == 1:
        name, kwargs = next(iter(value.items()))
        kwargs = dict(kwargs or {})
    else:
        raise ValueError(f"env_wrapper must be a name or {{name: kwargs}}, got {value!r}")
    if name not in WRAPPERS:
        raise ValueError(f"unknown env_wrapper {name!r}; known: {', '.join(WRAPPERS)}")
    return name, kwargs


def wrap(env: gym.Env, wrapper: tuple[str, dict] | None) -> gym.Env:
    """``env`` in the parsed wrapper (unchanged for None)."""
    if wrapper is None:
        return env
    name, kwargs = wrapper
    try:
        return WRAPPERS[name](env, **kwargs)
    except TypeError as exc:
        raise ValueError(f"env_wrapper {name}: {exc}") from None
