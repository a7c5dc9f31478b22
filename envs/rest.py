"""Upright rest: the standing tasks' success criterion, shared by ``bobgym evaluate``,
``bobgym replay`` and ``bobgym demo`` (the BoB's "upright rest" as the simulator sees it)."""

from __future__ import annotations

import numpy as np

from bobgym.models.stance import RestRule

__all__ = ["RestRule", "RestTracker"]


class RestTracker:
    """Follows one run: call :meth:`update` once per step of ``dt`` s."""

    def __init__(self, rule: RestRule, dt: float, z0: float):
        self.rule, self.z0 = rule, float(z0)
        self.needed = max(1, round(rule.duration / dt))
        self.still = 0
        self.speed = float("inf")
        self.height = self.z0

    def update(self, com: np.ndarray, com_vel: np.ndarray) -> bool:
        """Record a step's COM position ``(x, z)`` and velocity; True once :attr:`settled`."""
        self.speed = float(np.linalg.norm(com_vel))
        self.height = float(com[1])
        self.still = self.still + 1 if self.speed < self.rule.speed else 0
        return self.settled

    @property
    def settled(self) -> bool:
        """The COM has been slower than the rule's speed for its duration."""
        return self.still >= self.needed

    @property
    def at_rest(self) -> bool:
        """Settled and upright: the run ends in upright rest."""
        return self.settled and self.height >= self.rule.height * self.z0
