"""What keeps a stance, defined once: contact profiles, the stance verdict and upright rest.

A :class:`ContactProfile` says which contact modes of the foot (paper numbering,
:mod:`bobgym.models.contact_modes`) keep the stance and how much rotation of the foot and the toe
still counts as flat, how sharply the labeler's smooth COP limits switch between modes, and the
least normal force and most slip allowed. Two profiles exist:

* ``paper`` (Mummolo et al. 2021): the foot counts as flat for theta1 in [-0.012, 0.0628] rad (the
  heel pad's deformation) and the toe within +-0.01 rad: the profile of the paper reproduction.
* ``env``: what the MuJoCo models realise. Their feet are rigid: a foot rocked back on its heel
  carries its COP at the heel, there is no heel pad to roll on. The band only absorbs the soft
  contacts' penetration, measured in ``SegmentedFootStand-v0`` (MJCF ``solref`` 0.005 s): 0.13 mm
  at rest, up to 3.6 mm under the ball in a hard push-off, i.e. up to 0.018 rad over the 0.2 m
  heel-ball length. The band is +-0.012 rad (2.4 mm of heel or ball lift), the paper's own lower
  edge taken on both sides, so the 0.0628 rad heel-pad roll is gone. Everything scored or trained
  in an env uses it.

:meth:`ContactProfile.verdict` is the one stance rule: the standing envs' termination calls it
with MuJoCo's measured contact, and the labeler's re-check with its model's forces and angles.
:class:`RestRule` is the standing tasks' "upright rest", shared by the envs' scoring and the
labeler's final condition of a recovery from a given state; :data:`FALL_HEIGHTS` their fall.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from bobgym import catalogue
from bobgym.models.contact_modes import FEASIBLE_MODES, FOOT_FLAT, TOE_FLAT, contact_mode

#: a fall: the COM below this height (m), by model family; the standing envs end an episode
#: there and the labeler's recoveries from a given state keep above it
FALL_HEIGHTS = {catalogue.WHOLE_BODY: 0.7, catalogue.LIP: 0.9}
#: the stepping envs' fall: the COM below this fraction of its home height
#: (:func:`bobgym.models.posture.home_com`); the envs end an episode there and the stepping
#: problems keep above it
STEP_FALL_FRACTION = 0.6


@dataclass(frozen=True)
class ContactProfile:
    """Stance rules of one profile (module docstring); angles in rad, forces as fractions of
    the weight ``m g``, slip in m."""

    name: str
    foot_flat: tuple[float, float]  # theta1 band counted as flat (modes 1, 5)
    toe_flat: float  # |theta2| counted as flat (modes 1, 2)
    smoothing: float  # width of the labeler's tanh steps between modes
    modes: tuple[int, ...] = FEASIBLE_MODES  # contact modes that keep the stance
    fz_min: float = 0.0  # least normal force, fraction of m g (0: unilateral contact)
    max_slip: float = 0.02  # most slide of a sole point in contact from its place (env)

    def mode(
        self,
        theta_foot: float,
        theta_toe: float,
        touching: tuple[bool, bool, bool] | None = None,
        toe_link: bool = True,
    ) -> int:
        """Contact mode of the global foot and toe angles under this profile's bands.

        ``touching`` (heel, ball, toe tip in contact; a simulator's reading) makes a link with two
        sole points on the ground flat whatever its angle: what is left of the angle is the soft
        contacts' penetration (up to 4 mm under an impact, 50 mrad over the short toe), not a
        rotation. A rigid model (the labeler's) passes None. Without a ``toe_link`` (the flat
        foot) the sole points are one link and the toe angle is the foot's.
        """
        if touching is not None:
            heel, ball, tip = touching
            if not toe_link:
                theta_foot = 0.0 if sum(touching) >= 2 else theta_foot
            else:
                theta_foot = 0.0 if heel and ball else theta_foot
                theta_toe = 0.0 if ball and tip else theta_toe
        if not toe_link:  # one rigid link: its "toe" lies flat whenever the foot does
            f0, f1 = self.foot_flat
            theta_toe = 0.0 if f0 <= theta_foot <= f1 else theta_foot
        return contact_mode(theta_foot, theta_toe, self.foot_flat, self.toe_flat)

    @property
    def border_margin(self) -> float:
        """Angular distance from a mode border beyond which the smooth COP limits equal the
        piecewise-constant ones to 1 mm (``(fl + eps) exp(-2 d / smoothing)`` < 1 mm)."""
        return 2.8 * self.smoothing

    def verdict(
        self,
        mode: int,
        normal: float,
        tangential: float,
        mu: float,
        slip: float = 0.0,
        tol: float = 0.0,
    ) -> str | None:
        """Why the stance is lost (None: it is kept) at a contact ``mode`` with ground force
        ``(tangential, normal)`` as fractions of ``m g``, friction coefficient ``mu`` and the
        largest ``slip`` (m) of a sole point in contact; ``tol`` relaxes the force tests."""
        if normal <= max(self.fz_min - tol, 0.0):
            return "stance change: the foot lost ground contact"
        if abs(tangential) > mu * normal + tol:
            return "stance change: friction exceeded (the foot slides)"
        if slip > self.max_slip:
            return f"stance change: the foot slid more than {self.max_slip} m"
        if mode not in self.modes:
            return f"stance change: contact mode {mode} not in {self.modes}"
        return None

    def with_modes(self, modes: tuple[int, ...], max_slip: float | None = None) -> ContactProfile:
        """This profile for a foot whose stance allows only ``modes`` (the flat foot: mode 1),
        with another ``max_slip`` if given."""
        slip = self.max_slip if max_slip is None else max_slip
        return replace(self, modes=tuple(modes), max_slip=slip)


PAPER = ContactProfile("paper", FOOT_FLAT, TOE_FLAT, smoothing=0.005)
ENV = ContactProfile("env", (-0.012, 0.012), TOE_FLAT, smoothing=0.0025)
#: the contact profiles by name
PROFILES = {p.name: p for p in (PAPER, ENV)}


def profile(name: str) -> ContactProfile:
    """The profile ``name`` (a one-line ValueError naming the known ones otherwise)."""
    if name not in PROFILES:
        raise ValueError(f"unknown contact profile {name!r}; choose {', '.join(PROFILES)}")
    return PROFILES[name]


@dataclass(frozen=True)
class RestRule:
    """At rest: the COM slower than ``speed`` for ``duration`` s; upright: the COM at least
    ``height`` times its initial height."""

    speed: float = 0.02  # m/s
    duration: float = 0.3  # s
    height: float = 0.95  # fraction of the initial COM height
