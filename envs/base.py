"""The base of every bobgym environment: input checks, push pulses and the random push schedule.

:class:`BobgymEnv` (over Gymnasium's ``MujocoEnv``, picklable through ``EzPickle``) owns what the
env families share: the reset-option check (each env class declares its own options in
``RESET_OPTIONS``; every env takes ``push`` and ``random_pushes``), the parsing of exact pushes,
the random push schedule (:class:`PushSchedule`) and the push info keys (``push_force``,
``push_active``). Push magnitudes are in N everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.utils import EzPickle

#: the reset options of every env: exact pushes, and the random schedule on or off
PUSH_OPTIONS = ("push", "random_pushes")
_DIRECTIONS = (-1.0, 1.0)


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
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"push {name} must be finite, got {getattr(self, name)}")
        if self.magnitude < 0 or self.duration <= 0 or self.onset < 0:
            raise ValueError(
                "push needs magnitude >= 0 N, duration > 0 s and onset >= 0 s, got "
                f"magnitude={self.magnitude}, duration={self.duration}, onset={self.onset}"
            )
        if self.direction not in _DIRECTIONS:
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
        fields = {}
        for name, value in spec.items():
            try:
                fields[name] = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"push {name} must be a number, got {value!r}") from None
        return cls(**fields)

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


def parse_pushes(value) -> list[ForcePulse]:
    """The reset option ``push``: a dict or :class:`ForcePulse`, or a list of them."""
    items = [value] if isinstance(value, (Mapping, ForcePulse)) else value
    if not isinstance(items, (list, tuple)):
        raise ValueError(f"push must be a dict, a ForcePulse or a list of them, got {value!r}")
    pulses = []
    for item in items:
        if isinstance(item, ForcePulse):
            pulses.append(item)
        elif isinstance(item, Mapping):
            pulses.append(ForcePulse.from_dict(item))
        else:
            raise ValueError(f"a push must be a dict or a ForcePulse, got {item!r}")
    return pulses


def _check_range(name: str, value, positive: str | None = None) -> tuple[float, float]:
    """``(low, high)`` with ``0 <= low <= high``, finite; ``positive``: "low" or "high" > 0."""
    try:
        low, high = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (low, high), got {value!r}") from None
    if not (np.isfinite([low, high]).all() and 0 <= low <= high):
        raise ValueError(f"{name} must be (low, high) with 0 <= low <= high, got {value!r}")
    if positive and {"low": low, "high": high}[positive] <= 0:
        raise ValueError(f"{name} needs {positive} > 0, got {value!r}")
    return low, high


@dataclass(frozen=True)
class PushSchedule:
    """Random force pulses, drawn from the env's ``np_random`` in the order magnitude, direction,
    duration, onset: magnitude (N) and duration (s) uniform in their ranges, direction -1 or +1
    with equal chance, the first onset uniform in ``onset`` s. With ``interval`` a new pulse is
    drawn each time the last one has ended, its onset a gap uniform in ``interval`` s after that
    end (repeated pushes); without it there is one pulse per episode.

    Each field ``f`` is the env argument ``push_f_range``, and its errors name that argument.
    """

    magnitude: tuple[float, float]
    duration: tuple[float, float]
    onset: tuple[float, float]
    interval: tuple[float, float] | None = None

    def __post_init__(self):
        checks = {"magnitude": None, "duration": "low", "interval": "high", "onset": None}
        for field, positive in checks.items():
            if getattr(self, field) is not None:
                value = _check_range(f"push_{field}_range", getattr(self, field), positive)
                object.__setattr__(self, field, value)

    def first(self, rng: np.random.Generator) -> ForcePulse:
        """The episode's first pulse."""
        return self._draw(rng, 0.0, self.onset)

    def after(self, rng: np.random.Generator, last: ForcePulse) -> ForcePulse | None:
        """The pulse that follows ``last`` (None without ``interval``)."""
        return None if self.interval is None else self._draw(rng, last.end, self.interval)

    def _draw(self, rng: np.random.Generator, start: float, onset: tuple) -> ForcePulse:
        return ForcePulse(
            magnitude=float(rng.uniform(*self.magnitude)),
            direction=_DIRECTIONS[int(rng.integers(2))],  # the draw of rng.choice((-1.0, 1.0))
            duration=float(rng.uniform(*self.duration)),
            onset=start + float(rng.uniform(*onset)),
        )


class BobgymEnv(MujocoEnv, EzPickle):
    """Base of bobgym's MuJoCo envs: reset options, exact and random pushes, push info keys.

    A subclass declares ``RESET_OPTIONS`` (its own reset options), calls :meth:`_init_pushes` in
    its constructor and ``EzPickle.__init__`` with its own arguments, reads its options in
    :meth:`_read_options`, draws the episode's random pushes in ``reset_model`` by
    :meth:`_draw_random_pushes` (at its place in the env's order of random draws), extends the
    schedule by :meth:`_extend_random_pushes` as time goes on, applies :meth:`push_force` and
    reports :meth:`_push_info`.
    """

    RESET_OPTIONS: tuple[str, ...] = ()
    metadata = {"render_modes": ["human", "rgb_array", "depth_array"]}

    def __init__(self, model_path: str, frame_skip: int, **kwargs):
        if int(frame_skip) < 1:
            raise ValueError(f"frame_skip must be >= 1, got {frame_skip}")
        MujocoEnv.__init__(self, model_path, int(frame_skip), **kwargs)
        self.metadata = dict(self.metadata, render_fps=int(np.round(1.0 / self.dt)))

    def _init_pushes(self, random_pushes: bool, schedule: PushSchedule) -> None:
        self.push_schedule = schedule
        self._random_pushes = bool(random_pushes)
        self._random_episode = False
        self._pulses: list[ForcePulse] = []

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options = check_options(options, (*PUSH_OPTIONS, *self.RESET_OPTIONS))
        exact = "push" in options  # exact pushes (even none) replace the random ones
        self._pulses = parse_pushes(options["push"]) if exact else []
        self._random_episode = not exact and bool(options.get("random_pushes", self._random_pushes))
        self._read_options(options)
        return super().reset(seed=seed)

    def _read_options(self, options: dict) -> None:
        """Read the env's own reset options (before the episode's random draws)."""

    def _draw_random_pushes(self) -> None:
        if self._random_episode:
            self._pulses = [self.push_schedule.first(self.np_random)]

    def _extend_random_pushes(self, t: float) -> None:
        """Draw the next random pulse once the last one has ended by time ``t``."""
        if self._random_episode and self._pulses[-1].end <= t:
            nxt = self.push_schedule.after(self.np_random, self._pulses[-1])
            if nxt is not None:
                self._pulses.append(nxt)

    @property
    def pulses(self) -> tuple[ForcePulse, ...]:
        """The episode's pulses so far (exact, or drawn by the random schedule)."""
        return tuple(self._pulses)

    def push_force(self, t: float) -> float:
        """Signed horizontal push force (N) at time ``t``: the sum of the episode's pulses."""
        return sum(p.force_at(t) for p in self._pulses)

    @staticmethod
    def _push_info(force: float) -> dict:
        """The push info keys: the pulses' force (N) over the last physics step, and whether one
        acted."""
        return {"push_force": force, "push_active": force != 0.0}
