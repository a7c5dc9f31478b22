"""Smooth COP limits of the segmented foot (paper Eq. 7-9) and foot parameters from the MJCF.

The mode borders and the steps' width come from a contact profile (:mod:`bobgym.models.stance`:
``paper`` for the reproduction, ``env`` for what the MuJoCo model realises). The paper
approximates the piecewise-constant, mode-dependent COP limits by tanh "step" surfaces of the
global foot and toe angles (theta1, theta2), but does not publish its ellipse parameters.
This module uses its own surfaces, built from three smooth indicators (s(z) = (1 + tanh(z))/2):

    b  = s((F0 - theta1) / D)   heel lifted (modes 2, 7)
    h  = s((theta1 - F1) / D)   front lifted, rocking on the heel (mode 4)
    t  = s((theta2 - T) / D)    toe lifted off the ground (modes 5, 7)

    LL = -hl + (al + hl) b                                                  (cf. Eq. 8)
    UL = (fl - hl) - (fl - hl - al - eps b) t (1 - h) - (fl - eps) h        (cf. Eq. 9)

Inside each mode the indicators are 0 or 1 up to exp(-2 d / DELTA), d the angular distance to the
nearest mode border, so the surfaces equal the piecewise-constant limits (modes 1, 2, 4, 5, 7 with
the paper's eps = 0.01 m relaxation of the upper bound in modes 4 and 7) to within
(fl + eps) exp(-2 d / D): below 1 mm for d >= the profile's ``border_margin``. ``[F0, F1]`` is
the profile's flat-foot band, ``T`` its toe tolerance and ``D`` its ``smoothing`` (the paper's
profile: [-0.012, 0.0628] rad, 0.01 rad, 0.005 rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import mujoco
import numpy as np

from bobgym.models import custom_numeric
from bobgym.models.stance import PAPER, ContactProfile

EPS = 0.01  # m, paper's relaxation of the upper bound in modes 4 and 7


@dataclass(frozen=True)
class FootParams:
    """Foot dimensions (m) and friction coefficient, read from the MJCF ``<custom>`` block."""

    fl: float
    hl: float
    al: float
    tl: float
    fh: float
    sh: float
    mu: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> FootParams:
        """Read ``foot_*`` and ``friction_mu`` numerics from a compiled model."""
        get = lambda n: custom_numeric(model, n)  # noqa: E731
        return cls(
            get("foot_fl"),
            get("foot_hl"),
            get("foot_al"),
            get("foot_tl"),
            get("foot_fh"),
            get("foot_sh"),
            get("friction_mu"),
        )


def smooth_step(z: Any) -> Any:
    """The smooth step ``s(z) = (1 + tanh z) / 2`` of a float, numpy array or CasADi expression."""
    tanh = ca.tanh if isinstance(z, (ca.SX, ca.MX, ca.DM)) else np.tanh
    return 0.5 * (1 + tanh(z))


def cop_limit_surfaces(
    theta1: Any, theta2: Any, foot: FootParams, profile: ContactProfile = PAPER
) -> tuple[Any, Any]:
    """Smooth lower and upper COP limits ``(LL, UL)`` in the ankle frame (paper Eq. 7-9) under
    a contact ``profile``. Works on floats, numpy arrays and CasADi expressions alike.
    """
    (f0, f1), toe, delta = profile.foot_flat, profile.toe_flat, profile.smoothing
    b = smooth_step((f0 - theta1) / delta)
    h = smooth_step((theta1 - f1) / delta)
    t = smooth_step((theta2 - toe) / delta)
    fl, hl, al = foot.fl, foot.hl, foot.al
    lower = -hl + (al + hl) * b
    upper = (fl - hl) - (fl - hl - al - EPS * b) * t * (1 - h) - (fl - EPS) * h
    return lower, upper


def piecewise_limits(mode: int, foot: FootParams) -> tuple[float, float]:
    """Piecewise-constant limits of a feasible mode, with the eps relaxation in modes 4 and 7."""
    from bobgym.models.contact_modes import cop_limits

    lo, hi = cop_limits(mode, foot.hl, foot.al, foot.fl)
    if mode in (4, 7):
        hi += EPS
    return lo, hi


def border_distance(theta1: float, theta2: float, profile: ContactProfile = PAPER) -> float:
    """Angular distance of (theta1, theta2) to the nearest border of the profile's surfaces."""
    (f0, f1), toe = profile.foot_flat, profile.toe_flat
    return float(min(abs(theta1 - f0), abs(theta1 - f1), abs(theta2 - toe)))


def flat_limits(foot: FootParams) -> tuple[float, float]:
    """COP limits of mode 1 (flat foot, and the LIP's finite foot): [-hl, fl - hl]."""
    return -foot.hl, foot.fl - foot.hl


__all__ = [
    "EPS",
    "FootParams",
    "border_distance",
    "cop_limit_surfaces",
    "flat_limits",
    "piecewise_limits",
    "smooth_step",
]
