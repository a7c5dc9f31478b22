"""Balance indicators of a Boundary of Balance (paper "State-Space Characterization of Balanced
Regions", Tables 1-2) and their LIP closed forms (Eq. 14-15).

All lengths in m, velocities in m/s, slopes in 1/s, moments in N m. States are COM ``(x, xdot)``
at the BoB's sampled height. Every margin is signed so that **positive is balanced and negative
is unbalanced** (or, for the reachable and viable margins, a restriction of the COM workspace to
inside the footprint).

**Foot edges.** The heel is at ``-hl`` and the front edge at ``fl - hl`` (0.149 m): the COP limits
of contact mode 1, the LIP's foot (Eq. 11-12, 15) and
:class:`~bobgym.labelers.analysis.lip.LipParams`. The toe tip at ``al + tl`` (0.152 m) is 3 mm
further forward; it is not used, so that the LIP's reachable margin is exactly 0 and every model
is measured against the same footprint.

Indicators from a BoB (upper segment ``v_max(x)``, lower segment ``v_min(x)``):

* characteristic directions ``Omega_upper``, ``Omega_lower``: slopes of least-squares lines
  through the upper / lower segment on a window around x = 0 (default: ``[x_min / 2, x_max / 2]``,
  the inner half of the BoB's x-extent on each side of x = 0); the window and R^2 are kept. A
  balanced region has ``Omega < 0``; LIP: ``Omega = -omega``.
* modified LIP lengths ``y0' = g / Omega^2``.
* reachable margins: ``x_R-, x_R+`` are the outermost COM positions that are balanced at zero
  velocity (``v_min <= 0 <= v_max``), interpolated linearly where the boundary crosses zero;
  ``Delta_R+ = x_R+ - toe``, ``Delta_R- = heel - x_R-`` (positive beyond the foot). LIP: 0.
* viable margins: ``x_V-, x_V+`` are the outermost sampled COM positions with a valid BoB value;
  ``Delta_V+ = x_V+ - toe``, ``Delta_V- = heel - x_V-``. Resolved to the sampling spacing (the
  outermost valid sample, so a lower bound). LIP: ``mu y0`` (Eq. 11-12).
* stabilising moments at the reachable margins: ``Delta_R m g``. With the COP at the front edge,
  the COM at rest ``Delta_R+`` ahead of it can only decelerate if ``Hdot_z <= -Delta_R+ m g``
  (Eq. 3 with ``F_y = m g``); mirrored at the heel, ``Hdot_z >= Delta_R- m g``.

State margins (``margins``), with ``XCoM = x + xdot / omega`` (Eq. 14):

* ``MOS`` (Hof et al. 2005): front ``toe - XCoM``, rear ``XCoM - heel``, with the equivalent LIP's
  ``omega = sqrt(g / y0)``.
* ``MOS'``: the same with ``y0'`` of the segment on that side, i.e. ``XCoM' = x - xdot / Omega``.
* ``eMOS = MOS' + Delta_R`` on the same side: the margin to the BoB's straight-line model
  ``xdot = Omega (x - x_R)``.

The paper takes the front margin for ``xdot > 0`` and the rear margin otherwise. A state can also
be beyond the *other* boundary (e.g. the COM far behind the heel moving slowly forward); then the
paper's side would report a positive margin for an unbalanced state. Here the other side's margin
is reported whenever it is negative, so the paper's value holds for every balanced state and a
negative margin means unbalanced (for the LIP: exactly outside Eq. 15).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from bobgym.labelers.analysis.lip import LipParams, xcom
from bobgym.labelers.model.contact import FootParams, flat_limits
from bobgym.models import custom_numeric, load_model


@dataclass(frozen=True)
class Boundary:
    """A sampled BoB: COM positions ``x`` (sorted) and velocity extrema, NaN where not valid."""

    x: np.ndarray
    v_min: np.ndarray
    v_max: np.ndarray

    def __post_init__(self) -> None:
        if np.any(np.diff(self.x) <= 0):
            raise ValueError("BoB positions x must be strictly increasing")

    @classmethod
    def from_points(cls, points: Iterable[dict]) -> Boundary:
        """From ``run_bob(...)["points"]``: dicts ``x``, ``v_min``, ``v_max`` (None: no value)."""
        pts = sorted(points, key=lambda p: p["x"])
        val = lambda v: np.nan if v is None else float(v)  # noqa: E731
        return cls(
            np.array([float(p["x"]) for p in pts]),
            np.array([val(p["v_min"]) for p in pts]),
            np.array([val(p["v_max"]) for p in pts]),
        )

    @classmethod
    def from_rows(cls, rows: Iterable[dict], y: float) -> Boundary:
        """From dataset rows (:func:`bobgym.labelers.dataset.load_dataset`) at COM height ``y``."""
        points: dict[float, dict] = {}
        for r in rows:
            if round(r["y"], 4) != round(y, 4):
                continue
            p = points.setdefault(round(r["x"], 6), {"x": r["x"], "v_min": None, "v_max": None})
            if r["status"] == "ok":
                p[f"v_{r['direction']}"] = r["value"]
        if not points:
            raise ValueError(f"the dataset has no rows at COM height y = {y} m")
        return cls.from_points(points.values())


@dataclass(frozen=True)
class LineFit:
    """Least-squares line ``v = slope x + intercept`` over ``x_range``, with its R^2."""

    slope: float
    intercept: float
    r2: float
    x_range: tuple[float, float]


@dataclass(frozen=True)
class StateMargins:
    """Margins of one COM state; ``side`` is the foot edge each margin refers to."""

    x: float
    xdot: float
    xcom: float  # Eq. 14 with the equivalent LIP's omega
    mos: float
    mos_side: str  # "front" or "rear"
    xcom_prime: float  # x - xdot / Omega of the segment on `side`
    mos_prime: float
    emos: float  # mos_prime + Delta_R on `side`
    side: str


@dataclass(frozen=True)
class Indicators:
    """Balance indicators of one BoB, with the equivalent LIP (``lip``: y0, g, foot edges, mu)."""

    model: str
    lip: LipParams
    mass: float
    upper: LineFit
    lower: LineFit
    x_reach: tuple[float, float]  # (x_R-, x_R+): outermost balanced positions at zero velocity
    x_viable: tuple[float, float]  # (x_V-, x_V+): the BoB's x-extent

    @property
    def omega_upper(self) -> float:
        return self.upper.slope

    @property
    def omega_lower(self) -> float:
        return self.lower.slope

    @property
    def y0_upper(self) -> float:
        """Modified LIP length ``g / Omega_upper^2``."""
        return self.lip.g / self.upper.slope**2

    @property
    def y0_lower(self) -> float:
        return self.lip.g / self.lower.slope**2

    @property
    def dR_minus(self) -> float:
        """Rear reachable margin ``heel - x_R-`` (positive behind the heel)."""
        return self.lip.heel - self.x_reach[0]

    @property
    def dR_plus(self) -> float:
        """Front reachable margin ``x_R+ - toe`` (positive ahead of the front edge)."""
        return self.x_reach[1] - self.lip.toe

    @property
    def dV_minus(self) -> float:
        """Rear viable margin ``heel - x_V-``."""
        return self.lip.heel - self.x_viable[0]

    @property
    def dV_plus(self) -> float:
        """Front viable margin ``x_V+ - toe``."""
        return self.x_viable[1] - self.lip.toe

    @property
    def moment_minus(self) -> float:
        """Stabilising moment at the rear reachable margin: ``Hdot_z >= Delta_R- m g`` needed."""
        return self.dR_minus * self.mass * self.lip.g

    @property
    def moment_plus(self) -> float:
        """Stabilising moment at the front reachable margin: ``-Hdot_z >= Delta_R+ m g`` needed."""
        return self.dR_plus * self.mass * self.lip.g

    def margins(self, x: float, xdot: float) -> StateMargins:
        """XCoM, MOS, MOS' and eMOS of the COM state ``(x, xdot)`` (signs: module docstring)."""
        x, xdot = check_state(x, xdot)
        for name, fit in (("upper", self.upper), ("lower", self.lower)):
            if not fit.slope < 0:
                raise ValueError(
                    f"Omega_{name} = {fit.slope:.4g} 1/s is not negative: not a balanced region"
                )
        heel, toe = self.lip.heel, self.lip.toe
        front = xdot > 0
        xc = xcom(x, xdot, self.lip.omega)
        mos, mos_side = _pick(toe - xc, xc - heel, front)
        xc_up = xcom(x, xdot, -self.upper.slope)
        xc_lo = xcom(x, xdot, -self.lower.slope)
        emos, side = _pick(toe - xc_up + self.dR_plus, xc_lo - heel + self.dR_minus, front)
        xc_p = xc_up if side == "front" else xc_lo
        mos_p = toe - xc_up if side == "front" else xc_lo - heel
        return StateMargins(x, xdot, xc, mos, mos_side, xc_p, mos_p, emos, side)

    def to_json(self, state: tuple[float, float]) -> dict:
        """The ``bobgym indicators --json`` object (SI units)."""
        m = self.margins(*state)
        return {
            "model": self.model,
            "omega_upper": self.omega_upper,
            "omega_lower": self.omega_lower,
            "r2_upper": self.upper.r2,
            "r2_lower": self.lower.r2,
            "fit_range_upper": list(self.upper.x_range),
            "fit_range_lower": list(self.lower.x_range),
            "y0_upper": self.y0_upper,
            "y0_lower": self.y0_lower,
            "dR_minus": self.dR_minus,
            "dR_plus": self.dR_plus,
            "dV_minus": self.dV_minus,
            "dV_plus": self.dV_plus,
            "moment_minus": self.moment_minus,
            "moment_plus": self.moment_plus,
            "lip": {"y0": self.lip.y0, "omega": self.lip.omega, "mu": self.lip.mu},
            "foot": {"heel": self.lip.heel, "toe": self.lip.toe},
            "state": {
                "x": m.x,
                "xdot": m.xdot,
                "xcom": m.xcom,
                "mos": m.mos,
                "mos_side": m.mos_side,
                "xcom_prime": m.xcom_prime,
                "mos_prime": m.mos_prime,
                "emos": m.emos,
                "side": m.side,
            },
        }


def check_state(x: float, xdot: float) -> tuple[float, float]:
    """The COM state ``(x, xdot)`` as floats; a ValueError unless both are finite."""
    x, xdot = float(x), float(xdot)
    if not (np.isfinite(x) and np.isfinite(xdot)):
        raise ValueError(f"the COM state must be finite, got x = {x}, xdot = {xdot}")
    return x, xdot


def _pick(front_margin: float, rear_margin: float, front: bool) -> tuple[float, str]:
    """The paper's side (front for xdot > 0), unless the other side's margin is negative."""
    ours, other = ("front", "rear") if front else ("rear", "front")
    margin = {"front": front_margin, "rear": rear_margin}
    side = other if margin[other] < 0 and margin[other] < margin[ours] else ours
    return margin[side], side


def equivalent_lip(model: mujoco.MjModel) -> LipParams:
    """The footed LIP of a model: ``y0 = lip_y0``, its gravity, the mode-1 foot edges, mu."""
    foot = FootParams.from_model(model)
    heel, toe = flat_limits(foot)
    g = float(-model.opt.gravity[2])
    return LipParams(y0=custom_numeric(model, "lip_y0"), g=g, heel=heel, toe=toe, mu=foot.mu)


def lip_closed_form(model_name: str = "lip") -> Indicators:
    """Indicators of the analytic region (Eq. 11-12, 15) of a model's equivalent LIP.

    Both segments are the exact lines ``xdot = -omega (x - edge)`` (``Omega = -omega``, R^2 = 1)
    over the x-range where friction never binds; ``Delta_R = 0`` (the lines cross zero velocity at
    the foot edges) and ``Delta_V = mu y0`` (the friction x-limits). Its :meth:`Indicators.margins`
    gives the LIP's XCoM and MOS (then ``MOS' = MOS = eMOS``).
    """
    model = load_model(model_name)
    p = equivalent_lip(model)
    w, d = p.omega, p.mu * p.y0
    upper = LineFit(-w, w * p.toe, 1.0, (p.toe - d, p.toe + d))
    lower = LineFit(-w, w * p.heel, 1.0, (p.heel - d, p.heel + d))
    mass = float(model.body_mass.sum())
    return Indicators(model_name, p, mass, upper, lower, (p.heel, p.toe), p.x_limits)


def fit_line(x: np.ndarray, v: np.ndarray, x_range: tuple[float, float]) -> LineFit:
    """Least-squares line through the valid samples with ``x`` in ``x_range`` (at least 3)."""
    lo, hi = x_range
    sel = np.isfinite(v) & (x >= lo - 1e-9) & (x <= hi + 1e-9)
    if sel.sum() < 3:
        raise ValueError(
            f"only {int(sel.sum())} valid BoB points in the fit range [{lo:.3f}, {hi:.3f}] m; "
            "need at least 3 (use a finer spacing or another fit range)"
        )
    xs, vs = x[sel], v[sel]
    slope, intercept = np.polyfit(xs, vs, 1)
    ss_res = float(np.sum((vs - (slope * xs + intercept)) ** 2))
    ss_tot = float(np.sum((vs - vs.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return LineFit(float(slope), float(intercept), r2, (float(lo), float(hi)))


def _reach(b: Boundary) -> tuple[float, float]:
    """Outermost x balanced at zero velocity, interpolated where ``min(v_max, -v_min)`` hits 0."""
    both = np.isfinite(b.v_min) & np.isfinite(b.v_max)
    x, s = b.x[both], np.minimum(b.v_max[both], -b.v_min[both])  # s >= 0: (x, 0) is balanced
    inside = np.flatnonzero(s >= 0)
    if inside.size == 0:
        raise ValueError("no BoB point is balanced at zero velocity: no reachable margin")

    def edge(i: int, j: int) -> float:
        if not 0 <= j < x.size:  # the viable extent ends before the boundary reaches 0
            return float(x[i])
        return float(x[i] + (x[j] - x[i]) * s[i] / (s[i] - s[j]))

    return edge(inside[0], inside[0] - 1), edge(inside[-1], inside[-1] + 1)


def from_boundary(
    model_name: str, b: Boundary, fit_range: tuple[float, float] | None = None
) -> Indicators:
    """Indicators of a sampled BoB of model ``model_name`` (foot, mass, g from its MJCF)."""
    valid = np.isfinite(b.v_min) | np.isfinite(b.v_max)
    if not valid.any():
        raise ValueError(f"the BoB of {model_name!r} has no valid point")
    x_viable = (float(b.x[valid].min()), float(b.x[valid].max()))
    window = fit_range or (x_viable[0] / 2, x_viable[1] / 2)
    model = load_model(model_name)
    return Indicators(
        model=model_name,
        lip=equivalent_lip(model),
        mass=float(model.body_mass.sum()),
        upper=fit_line(b.x, b.v_max, window),
        lower=fit_line(b.x, b.v_min, window),
        x_reach=_reach(b),
        x_viable=x_viable,
    )
