"""Small pieces shared by every bobgym environment: input checks and push pulses."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np


def validate_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """The action as a float array, or a ValueError that names what is wrong with it."""
    array = np.asarray(action, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"action has shape {array.shape}, expected {shape}")
    if not np.all(np.isfinite(array)):
        bad = "NaN" if np.isnan(array).any() else "inf"
        raise ValueError(f"action contains {bad}: {array.tolist()}")
    return array


def check_options(options: Mapping | None, allowed: Iterable[str]) -> dict:
    """``reset`` options as a dict; unknown keys raise a ValueError listing the known ones."""
    options = dict(options or {})
    allowed = set(allowed)
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; known: {sorted(allowed)}")
    return options


@dataclass(frozen=True)
class ForcePulse:
    """A horizontal force pulse: ``magnitude`` N along ``direction`` (+1 forward, -1 backward),
    from ``onset`` s (episode time) for ``duration`` s. Its impulse is magnitude x duration."""

    magnitude: float
    direction: float = 1.0
    duration: float = 0.1
    onset: float = 0.0

    def __post_init__(self):
        for name in ("magnitude", "direction", "duration", "onset"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"push {name} must be finite, got {getattr(self, name)}")
        if self.magnitude < 0 or self.duration <= 0 or self.onset < 0:
            raise ValueError(
                "push needs magnitude >= 0 N, duration > 0 s and onset >= 0 s, got "
                f"magnitude={self.magnitude}, duration={self.duration}, onset={self.onset}"
            )
        if self.direction not in (-1.0, 1.0):
            raise ValueError(
                f"push direction must be +1 (forward) or -1 (backward), got {self.direction}"
            )

    @classmethod
    def from_dict(cls, spec: Mapping) -> ForcePulse:
        """Build from a reset option such as ``{"magnitude": 80, "direction": -1}``."""
        unknown = sorted(set(spec) - {"magnitude", "direction", "duration", "onset"})
        if unknown:
            raise ValueError(f"unknown push field(s) {unknown}")
        if "magnitude" not in spec:
            raise ValueError("a push needs a magnitude (N)")
        return cls(**{k: float(v) for k, v in spec.items()})

    @property
    def end(self) -> float:
        return self.onset + self.duration

    @property
    def impulse(self) -> float:
        """Signed impulse (N s)."""
        return self.direction * self.magnitude * self.duration

    def force_at(self, t: float) -> float:
        """Signed horizontal force (N) at time ``t``."""
        eps = 1e-9  # times are multiples of the physics step; absorb their rounding
        return self.direction * self.magnitude if self.onset - eps <= t < self.end - eps else 0.0
