"""The Parietti-Geyer reactive balance controller for the bLIPM (Sec. III of the paper).

It is the baseline policy of :class:`bobgym.envs.blipm.BLIPMWalkEnv` (the
env never imports it; an agent can replace it). Inputs are (x_now, v_now, v*, L_step), positions
measured from the stance foot (single support) or the hind foot (double support), positive in
the direction of motion, which makes the strategy symmetric for backward motion (Sec. III-C).

* single support: the swing target x_T that makes the double-support energy change over the
  full remaining length D_max equal the required change (Eqs. 4-6);
* double support: the remaining double-support length D such that double support plus the
  following single support up to D_max realise the required change (Eqs. 7-8).

The functions take ``params`` (:class:`bobgym.envs.blipm.BLIPMParams`): m, g, y0 and x_max all
come from the MJCF.
"""

from __future__ import annotations

import math

import numpy as np

from bobgym.envs.blipm.model import TOUCHDOWN_ANGLE_TOLERANCE, BLIPMParams


def required_energy_change(
    params: BLIPMParams, v_now: float, v_target: float, direction: float | None = None
) -> float:
    """Eq. 4: ``1/2 m (+-v*^2 - v_now^2)`` (J), + when v* points along the direction of motion
    (``direction``, +1/-1; by default the sign of ``v_now``, or of ``v_target`` at rest)."""
    if direction is None:
        direction = math.copysign(1.0, v_now if v_now != 0.0 else v_target)
    along = v_target * direction
    return 0.5 * params.mass * (math.copysign(v_target**2, along) - v_now**2)


def double_support_energy(params: BLIPMParams, x_now: float, x_t: float, d: float) -> float:
    """Eq. 5: energy change over a double support of length ``d`` entered at ``x_now`` with the
    swing foot placed ``x_t`` ahead of the mass (step length ``x_now + x_t``)."""
    x_max = params.x_max
    k = params.weight / params.height
    return k * d * (x_max - x_now - x_t) * (d + x_now - x_t) / (2 * x_max - x_now - x_t)


def total_energy(params: BLIPMParams, x_now: float, step: float, d: float) -> float:
    """Eq. 7: energy change of ``d`` more double support and single support on the front leg up
    to ``D_max`` (``x_now`` from the hind foot, ``step`` = L_step)."""
    x_max = params.x_max
    k = params.weight / params.height
    total = 2 * x_max - step
    return k * d * (x_max - step) * (d - step + 2 * x_now) / total + 0.5 * k * (
        (x_max - step) ** 2 - (d - step + x_now) ** 2
    )


def swing_target(params: BLIPMParams, x_now: float, energy: float) -> float:
    """Eq. 6: the swing-foot target x_T (m ahead of the mass) for the required change ``energy``,
    assuming touch-down now and double support to ``D_max = x_max - x_now``."""
    x_max = params.x_max
    d_max = x_max - x_now
    if d_max <= 0.0:  # past the leg's reach: nothing left but the farthest step
        return x_max
    mg, y0 = params.weight, params.height
    e_max = double_support_energy(params, x_now, 0.0, d_max)  # x_T = 0 (Fig. 3B, i)
    x_t_min = 2 * x_max - x_now - math.sqrt(x_max * d_max)  # d(Eq. 5)/dx_T = 0 (Fig. 3B, iii)
    e_min = double_support_energy(params, x_now, x_t_min, d_max)
    if energy > e_max:
        x_t = 0.0
    elif energy < e_min:
        x_t = x_t_min
    else:  # the root of the quadratic with the paper's constants a1, b1, c1
        a1 = mg * d_max
        b1 = mg * d_max * (-2 * x_max + x_now) + energy * y0
        c1 = mg * x_max * d_max**2 - energy * y0 * (2 * x_max - x_now)
        x_t = (-b1 - math.sqrt(max(b1 * b1 - 4 * a1 * c1, 0.0))) / (2 * a1)
    return min(max(x_t, 0.0), x_max)  # permitted range 0 <= x_T <= x_max (Fig. 3B)


def double_support_length(params: BLIPMParams, x_now: float, step: float, energy: float) -> float:
    """Eq. 8: the remaining double-support length D for the required change ``energy``."""
    x_max = params.x_max
    d_max = max(x_max - x_now, 0.0)
    if d_max == 0.0:
        return 0.0
    if energy < total_energy(params, x_now, step, 0.0):
        return 0.0
    if energy > total_energy(params, x_now, step, d_max):
        return d_max
    mg, y0 = params.weight, params.height
    a2 = -mg * step / (2 * y0 * (2 * x_max - step))
    b2 = mg * step * (x_max - x_now) / (y0 * (2 * x_max - step))
    c2 = mg / (2 * y0) * (x_max - x_now) * (x_max + x_now - 2 * step) - energy
    if a2 == 0.0:
        return d_max
    d = (-b2 + math.sqrt(max(b2 * b2 - 4 * a2 * c2, 0.0))) / (2 * a2)
    return min(max(d, 0.0), d_max)


def braking_aim(params: BLIPMParams, x_t: float) -> float:
    """The swing target to command for a braking placement ``x_t`` (Eq. 6 with ``energy < 0``):
    ``x_t`` turned one touch-down tolerance (1 deg) farther out, at most ``x_max``.

    The leg touches down as soon as it is within 1 deg of ``phi_ref`` (Sec. II), i.e. up to 1 deg
    short when it swings in from the mass's side. On the braking branch Eq. 6 needs
    ``L_step > x_max`` (Eq. 3 restoring), and near rest it gives ``L_step = x_max`` exactly, so a
    short landing makes the double support unstable and the model cannot stand. Aimed this way
    the foot lands between ``x_t`` and the aim point: at least the planned braking.
    """
    y0 = params.height
    return min(y0 * math.tan(math.atan(x_t / y0) + TOUCHDOWN_ANGLE_TOLERANCE), params.x_max)


class ReactiveBalanceController:
    """The paper's controller as a policy for the bLIPM envs: ``controller(obs) -> action``.

    The observation layout is :class:`bobgym.envs.blipm.BLIPMWalkEnv`'s; the action is the
    normalised (x_T, D) pair. In single support D is ``D_max`` (the planning assumption) and a
    braking x_T is commanded through :func:`braking_aim`; in double support x_T is irrelevant and
    left at its last value.
    """

    def __init__(self, params: BLIPMParams):
        self.params = params
        self._last_target = 0.0

    @classmethod
    def from_env(cls, env) -> ReactiveBalanceController:
        """The controller of a (wrapped) bLIPM env, with the env's model parameters."""
        return cls(env.unwrapped.params)

    def decide(
        self,
        x_now: float,
        v_now: float,
        v_target: float,
        step: float,
        double: bool,
        direction: float | None = None,
    ) -> tuple[float, float]:
        """(x_T, D) in metres from the controller's inputs (``direction`` of motion +1/-1)."""
        energy = required_energy_change(self.params, v_now, v_target, direction)
        d_max = max(self.params.x_max - x_now, 0.0)
        if double:
            return self._last_target, double_support_length(self.params, x_now, step, energy)
        target = swing_target(self.params, x_now, energy)
        self._last_target = braking_aim(self.params, target) if energy < 0.0 else target
        return self._last_target, d_max

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x_now, v_now, v_target, step, double, direction = (float(o) for o in obs[:6])
        x_t, d = self.decide(x_now, v_now, v_target, step, double > 0.5, direction)
        x_max = self.params.x_max
        d_max = x_max - x_now
        fraction = d / d_max if d_max > 0 else 0.0
        return np.array((2 * x_t / x_max - 1, 2 * fraction - 1), dtype=np.float64)
