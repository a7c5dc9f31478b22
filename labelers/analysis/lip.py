"""Analytic balance boundary of the footed linear inverted pendulum (paper Eq. 10-12, 14-15).

``xddot = omega^2 (x - p)`` (Eq. 10), ``omega = sqrt(g / y0)``, COP ``p`` in ``[-hl, fl - hl]``,
friction ``|xddot| <= mu g``. The XCoM limits (Eq. 15) hold where friction never binds; near the
friction x-limits (Eq. 11-12) the stopping COP must stay within ``mu y0`` of the COM, which caps the
deceleration at ``mu g`` until the COM is back within ``mu y0`` of the foot edge. That
friction-limited part follows from constant deceleration followed by the Eq. 15 limit:
``|v| = sqrt(g mu^2 y0 + 2 mu g (|x - x_s|))`` (continuous with Eq. 15 at ``x_s``).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from bobgym.models import custom_numeric


@dataclass(frozen=True)
class LipParams:
    """Footed-LIP parameters: COM height y0, gravity g, foot edges, friction mu."""

    y0: float
    g: float
    heel: float  # rear foot edge (-hl)
    toe: float  # front foot edge (fl - hl)
    mu: float

    @property
    def omega(self) -> float:
        """LIP natural frequency sqrt(g / y0) (Eq. 10)."""
        return float(np.sqrt(self.g / self.y0))

    @property
    def x_limits(self) -> tuple[float, float]:
        """Friction x-limits of the COM (Eq. 11-12): foot edges -/+ mu y0."""
        d = self.mu * self.y0
        return self.heel - d, self.toe + d


def xcom(x: float, v: float, omega: float) -> float:
    """Extrapolated COM x + v / omega (Eq. 14)."""
    return x + v / omega


def xcom_bounds(x: np.ndarray | float, p: LipParams) -> tuple[np.ndarray, np.ndarray]:
    """Velocity limits of Eq. 15: ``-omega (x - heel) <= v <= -omega (x - toe)``."""
    x = np.asarray(x, dtype=float)
    w = p.omega
    return -w * (x - p.heel), -w * (x - p.toe)


def lip_boundary(x: np.ndarray | float, p: LipParams) -> tuple[np.ndarray, np.ndarray]:
    """Exact (infinite-horizon) LIP boundary ``(v_min, v_max)`` with friction.

    NaN outside the friction x-limits of Eq. 11-12.
    """
    x = np.asarray(x, dtype=float)
    lo, hi = xcom_bounds(x, p)
    d = p.mu * p.y0
    base = p.g * p.mu**2 * p.y0
    xs_min = p.heel + d  # beyond this the rearward-stopping COP would exceed mu y0
    xs_max = p.toe - d
    vmin = np.where(x > xs_min, -np.sqrt(base + 2 * p.mu * p.g * np.abs(x - xs_min)), lo)
    vmax = np.where(x < xs_max, np.sqrt(base + 2 * p.mu * p.g * np.abs(x - xs_max)), hi)
    xmin, xmax = p.x_limits
    inside = (x >= xmin) & (x <= xmax)
    return np.where(inside, vmin, np.nan), np.where(inside, vmax, np.nan)


def lip_params_from_model(model: mujoco.MjModel) -> LipParams:
    """LIP parameters of the footed-LIP MJCF (COM body height, gravity, foot, friction)."""

    com = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "com")
    if com < 0:
        raise ValueError("model has no body named 'com': not a footed LIP")
    hl, fl = custom_numeric(model, "foot_hl"), custom_numeric(model, "foot_fl")
    return LipParams(
        y0=float(model.body_pos[com][2]),
        g=float(-model.opt.gravity[2]),
        heel=-hl,
        toe=fl - hl,
        mu=custom_numeric(model, "friction_mu"),
    )
