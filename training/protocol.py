"""Training episodes that are trials of the push protocol (``docs/training.md``, issue 18).

``ProtocolEpisodes(env, boundary)`` makes every reset without options one trial of the
benchmark's kind: a point of the push-protocol boundary (its lean and direction), an impulse
``f J*`` with ``f`` uniform in ``fractions`` (beyond 1, so that a policy also meets pushes it
cannot survive), the boundary's pulse from t = 0, and the episode truncated after ``horizon_s``
s. A reset with options (an evaluation's exact trial) passes through. The draws come from the
wrapper's own generator, seeded by the first seeded reset: the same seeds give the same trials.
The DAgger episodes (:mod:`bobgym.training.distill`) draw theirs with :func:`draw_trial` too.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

FRACTIONS = (0.0, 1.3)  # the default range of J / J* of an episode's push
HORIZON_S = 3.0  # s, the longest episode


def pushed_points(boundary) -> list:
    """The boundary's points with a push to draw (J* > 0); a ValueError if there is none."""
    points = [p for p in boundary.points if p.impulse]
    if not points:
        raise ValueError(f"the push-protocol boundary of {boundary.model} has no point with J* > 0")
    return points


def draw_trial(points: list, rng: np.random.Generator, fractions: tuple[float, float]):
    """``(point, f)``: a boundary point, uniformly, and ``f`` uniform in ``fractions``."""
    p = points[int(rng.integers(len(points)))]
    return p, float(rng.uniform(*fractions))


def check_fractions(fractions) -> tuple[float, float]:
    """``fractions`` as a ``(low, high)`` pair with ``0 <= low <= high``, or a ValueError."""
    try:
        low, high = (float(f) for f in fractions)
    except (TypeError, ValueError):
        raise ValueError(f"fractions must be two numbers (low, high), got {fractions!r}") from None
    if not 0.0 <= low <= high:
        raise ValueError(f"fractions need 0 <= low <= high, got {fractions!r}")
    return low, high


def check_horizon(horizon_s) -> float:
    """``horizon_s`` as a finite number of seconds > 0, or a ValueError."""
    try:
        horizon = float(horizon_s)
    except (TypeError, ValueError):
        raise ValueError(f"horizon_s must be a number, got {horizon_s!r}") from None
    if not 0 < horizon < float("inf"):
        raise ValueError(f"horizon_s must be > 0 and finite, got {horizon_s!r}")
    return horizon


class ProtocolEpisodes(gym.Wrapper):
    """Resets without options become push-protocol trials (module docstring)."""

    def __init__(
        self,
        env: gym.Env,
        boundary,
        fractions: tuple[float, float] = FRACTIONS,
        horizon_s: float = HORIZON_S,
    ):
        super().__init__(env)
        horizon_s = check_horizon(horizon_s)
        self.points = pushed_points(boundary)
        self.fractions = check_fractions(fractions)
        self.duration, self.lean_joint = boundary.duration, boundary.lean_joint
        self.max_steps = max(1, round(horizon_s / env.unwrapped.dt))
        self._rng = np.random.default_rng()
        self._steps = 0
        self.trial: dict | None = None  # the current episode's push, lean and J / J*

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:  # a stream of its own: the env's is seeded by the seed alone
            self._rng = np.random.default_rng([seed, 1])
        self._steps, self.trial = 0, None
        if options is None:
            p, f = draw_trial(self.points, self._rng, self.fractions)
            push = {"magnitude": f * p.impulse / self.duration, "direction": p.direction,
                    "duration": self.duration, "onset": 0.0}  # fmt: skip
            options = {"push": push, "joints": {self.lean_joint: p.lean}}
            self.trial = {"x": p.x, "lean": p.lean, "direction": p.direction, "fraction": f}
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._steps += 1
        if self.trial is not None and self._steps >= self.max_steps:
            truncated = True
        return obs, reward, terminated, truncated, info


def make_protocol_env(env_id: str, env_kwargs: dict, boundary, options: dict) -> ProtocolEpisodes:
    """One env of ``env_id`` (the pulse on the boundary's body) whose resets are protocol trials
    (a picklable factory with :func:`functools.partial`, for vectorised envs)."""
    from bobgym.training.train import make_env

    env = make_env(env_id, {**env_kwargs, "push_body": boundary.body})
    return ProtocolEpisodes(env, boundary, **options)
