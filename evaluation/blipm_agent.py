"""Policies for the bLIPM push experiments: the paper's reactive controller or a trained agent.

:class:`BLIPMPolicy` is a picklable recipe (it travels to the sweep's worker processes): called
with an env it returns ``action = policy(obs)`` for one run. ``agent`` is ``controller`` (the
:class:`~bobgym.envs.blipm.controller.ReactiveBalanceController`, a fresh one per run),
``pretrained`` (the agent shipped for ``env_id`` in ``training/pretrained/``) or a run directory
/ model zip (see :func:`bobgym.training.agents.load_policy`; SB3 files are pickles: load only
files you trust). A trained agent acts deterministically on observations normalised with its
``VecNormalize`` statistics, at the control rate it was trained at (``frame_skip`` of its
training env, 10 ms unless its ``env_kwargs`` say otherwise); the controller acts at the physics
rate (1 ms), as in the paper's figures, unless ``decision_steps`` sets another rate (e.g. 10 for
the controller at an agent's 10 ms).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from bobgym import catalogue

BLIPM_ENVS = catalogue.env_ids(family=catalogue.BLIPM)
CONTROLLER = "controller"

_LOADED: dict[tuple[str, str], object] = {}  # one load per (agent, env id) and process


@dataclass(frozen=True)
class BLIPMPolicy:
    """``controller``, ``pretrained`` or a path, for ``env_id`` (the env it was trained on);
    ``decision_steps`` overrides the physics steps per decision (:attr:`frame_skip`)."""

    agent: str = CONTROLLER
    env_id: str = "BLIPMStand-v0"
    decision_steps: int | None = None

    def __post_init__(self):
        if self.env_id not in BLIPM_ENVS:
            raise ValueError(f"unknown bLIPM env {self.env_id!r}; choose {', '.join(BLIPM_ENVS)}")
        if self.decision_steps is not None and int(self.decision_steps) < 1:
            raise ValueError(f"decision_steps must be >= 1, got {self.decision_steps}")
        if not self.is_controller:
            from bobgym.training.agents import resolve

            resolve(self.agent, self.env_id)  # a missing agent is an error now, not in a worker

    @property
    def is_controller(self) -> bool:
        return self.agent == CONTROLLER

    @cached_property
    def frame_skip(self) -> int:
        """Physics steps (1 ms) per decision: 1 for the controller, the training env's for an
        agent; ``decision_steps`` if given."""
        if self.decision_steps is not None:
            return int(self.decision_steps)
        if self.is_controller:
            return 1
        from bobgym.envs.blipm import BLIPMWalkEnv
        from bobgym.training.agents import resolve

        _, _, run = resolve(self.agent, self.env_id)
        env_kwargs = ((run or {}).get("hyperparams") or {}).get("env_kwargs") or {}
        return int(env_kwargs.get("frame_skip", BLIPMWalkEnv.DEFAULT_FRAME_SKIP))

    @property
    def label(self) -> str:
        name = CONTROLLER if self.is_controller else f"{self.agent} ({self.env_id})"
        return name if self.decision_steps is None else f"{name}, {self.frame_skip} ms"

    def __call__(self, env):
        """The policy for one run of ``env`` (a ``BLIPMWalkEnv`` or ``BLIPMStandEnv``)."""
        if self.is_controller:
            from bobgym.envs.blipm.controller import ReactiveBalanceController

            return ReactiveBalanceController(env.params)
        key = (self.agent, self.env_id)
        if key not in _LOADED:
            import torch

            from bobgym.training.agents import load_policy

            torch.set_num_threads(1)
            _LOADED[key] = load_policy(self.agent, self.env_id, env)
        return _LOADED[key]  # stateless: an MLP on the normalised observation
