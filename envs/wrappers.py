"""The learned balance estimate in an env's ``info``, and optional early termination on it.

``BalanceEstimate(gym.make("FlatFootStand-v0"))`` adds to every ``info`` (reset and step):

| key | meaning | unit |
|---|---|---|
| ``balance_class`` | ``balanced`` or ``falling`` (standing models have no ``steppable``) | |
| ``balance_margin`` | estimated velocity margin along the state's ray (> 0: balanced) | m/s |
| ``balance_confidence`` | calibrated probability that ``balance_class`` is right | |

(all None in a contact mode outside every stance, where there is nothing to judge).

With ``terminate_on_falling``, a step whose estimate is ``falling`` with at least
``min_confidence`` ends the episode (``terminated``, ``info["termination"]`` says so): an early
stop for training, never the benchmark's rule. The estimator is the shipped one of the env's
model (:meth:`bobgym.estimator.Estimator.load`) or one given; it reads the state the env already
holds (MuJoCo's ``qpos``, ``qvel``, the COM and its velocity and the contact mode of ``info``).
"""

from __future__ import annotations

import gymnasium as gym

from bobgym.estimator import Estimator
from bobgym.models.contact_modes import FEASIBLE_MODES


class BalanceEstimate(gym.Wrapper):
    """Adds the learned balance estimate to every ``info`` (the keys of the module docstring)."""

    def __init__(
        self,
        env: gym.Env,
        estimator: Estimator | str | None = None,
        terminate_on_falling: bool = False,
        min_confidence: float = 0.9,
    ):
        super().__init__(env)
        if not 0.5 <= min_confidence <= 1.0:
            raise ValueError(f"min_confidence must be in [0.5, 1], got {min_confidence}")
        model = getattr(env.unwrapped, "MODEL", None)
        if not isinstance(estimator, Estimator):
            if estimator is None and model is None:
                raise ValueError("this env names no model; give the estimator")
            estimator = Estimator.load(estimator or model)
        if model is not None and estimator.model != model:
            raise ValueError(f"an estimator of {estimator.model} cannot judge a {model} env")
        self.estimator = estimator
        self.terminate_on_falling = terminate_on_falling
        self.min_confidence = min_confidence
        self._base = env.unwrapped  # kept: the lookup through the wrapper chain costs 0.2 us a step

    def _estimate(self, info: dict) -> None:
        mode = info.get("contact_mode")
        if mode not in FEASIBLE_MODES:  # off every stance: nothing to judge
            info["balance_class"] = info["balance_margin"] = info["balance_confidence"] = None
            return
        d = self._base.data
        margin, p = self.estimator.margin_one(d.qpos, d.qvel, info["com"], info["com_vel"], mode)
        balanced = margin > 0
        info["balance_class"] = "balanced" if balanced else "falling"
        info["balance_margin"] = margin
        info["balance_confidence"] = p if balanced else 1.0 - p

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._estimate(info)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._estimate(info)
        if (
            self.terminate_on_falling
            and not terminated
            and info["balance_class"] == "falling"
            and info["balance_confidence"] >= self.min_confidence
        ):
            terminated = True
            info["termination"] = (
                f"estimated fall: margin {info['balance_margin']:+.3f} m/s "
                f"(confidence {info['balance_confidence']:.2f})"
            )
        return obs, reward, terminated, truncated, info
