"""A recovery from a given state, optionally under a known pulse, as a
:class:`~bobgym.labelers.ocp.transcription.BobProblem` (issue 15).

The coordinates are those of a base problem (:class:`~bobgym.labelers.ocp.wholebody.
WholeBodyProblem` or :class:`~bobgym.labelers.ocp.lip_problem.LipProblem`) and two constants
held over the horizon (their rates bounded to 0): ``scale`` s and ``force`` F. The initial
velocities are ``qd(0) = s u`` for the given velocities ``u`` (a parameter), the initial posture is
fixed by the caller's bounds on knot 0 (:meth:`Transcription.solve_state`), and the base problem's
stance constraints hold with a push ``shape(t) F`` on its push body (``shape``: the pulse's
on/off value, :func:`~bobgym.labelers.ocp.transcription.pulse_shape`). The end is upright rest
(:class:`bobgym.models.stance.RestRule`: at rest, the foot flat, the COM at least ``height``
times its initial height, which is the second parameter), wherever the COM comes to rest, and the
whole-body COM never falls below the envs' fall height (:data:`bobgym.models.stance.FALL_HEIGHTS`).

What is extremised (``value``):

* ``scale``: s, with F fixed by bounds (a known pulse, or none): the ray margin's two ends;
* ``impulse``: the impulse ``F duration`` of the pulse, with s fixed to 1: the push-protocol
  boundary J*;
* with ``sign`` 0 either is a feasibility problem: does the state recover as it is?
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from bobgym.labelers.ocp.transcription import BobProblem, Constraints
from bobgym.models.stance import RestRule

VALUES = ("scale", "impulse")
UPRIGHT_MARGIN = 2e-3  # m
CONSTANTS = ("scale", "force")


def check_trunk_pitch(bound: float | None, whole_body: bool) -> float | None:
    """``bound`` (rad; None: none), or a one-line ValueError unless a whole-body model has it and
    it lies in (0, pi]."""
    if bound is not None and not whole_body:
        raise ValueError("a trunk-pitch bound needs a whole-body model; this one has no trunk")
    if bound is not None and not 0 < bound <= np.pi:
        raise ValueError(f"a trunk-pitch bound must be in (0, pi] rad, got {bound}")
    return bound


class StateProblem(BobProblem):
    """Recovery from a given state of ``base``'s model (module docstring)."""

    def __init__(
        self,
        base: BobProblem,
        value: str = "scale",
        duration: float = 0.0,
        fall_height: float | None = None,
        upright_margin: float = UPRIGHT_MARGIN,
        trunk_pitch: float | None = None,
    ) -> None:
        """``fall_height``: the COM stays above it (m; None: no such constraint);
        ``upright_margin``: the final COM this far (m) above the rest rule's least height;
        ``trunk_pitch``: the trunk's world pitch stays within +-this (rad; None: no bound, the
        joint ranges alone limit it)."""
        self.upright_margin = upright_margin
        self.trunk_pitch = check_trunk_pitch(trunk_pitch, hasattr(base, "stance"))
        if value not in VALUES:
            raise ValueError(f"unknown value {value!r}; choose {', '.join(VALUES)}")
        if value == "impulse" and not duration > 0:
            raise ValueError(f"an impulse needs a pulse duration > 0 s, got {duration}")
        self.base, self.kind, self.duration = base, value, float(duration)
        self.model, self.horizon = base.model, base.horizon
        self.nb = base.nv
        self.nv = base.nv + len(CONSTANTS)
        self.n_par = base.nv + 1  # the velocity direction u, the initial COM height
        self.rest_rule = RestRule()
        self.fall_height = fall_height
        self.base_q = ca.SX.sym("r", self.nb)

    @property
    def coordinate_names(self) -> list[str]:
        return list(self.base.coordinate_names) + list(CONSTANTS)

    def constant_coordinates(self) -> list[int]:
        return [self.nb, self.nb + 1]

    def _split(self, v: ca.SX) -> ca.SX:
        return v[: self.nb]

    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, shape: ca.SX | float = 0.0) -> Constraints:
        b = self._split
        c = self.base.stance_constraints(b(q), b(qd), b(qdd), shape * q[self.nb + 1])
        if self.fall_height is not None:  # the env's fall (a COM that low ends the episode)
            height = self.base.com_state(b(q), b(qd))[1]
            c.add("com above the fall height", height - self.fall_height, 0.0, np.inf, 1e-4)
        if self.trunk_pitch is not None:
            trunk = self.base.quantities(r=b(q), rd=b(qd), rdd=b(qdd))["trunk"]
            c.add("trunk pitch", trunk, -self.trunk_pitch, self.trunk_pitch, 1e-3)
        return c

    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        c = Constraints()
        c.add("initial velocity", qd[: self.nb] - q[self.nb] * par[: self.nb], 0.0, 0.0, 1e-6)
        return c

    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        c = Constraints()
        b = self._split
        for name, expr, lb, ub, tol in self.base.rest(b(q), b(qd), b(qdd)):
            c.add(name, expr, lb, ub, tol)
        height = self.base.com_state(b(q), b(qd))[1]
        # upright by the rest rule, kept UPRIGHT_MARGIN clear of it (a simulator's rest lands on
        # either side of an exact edge)
        upright = height - self.rest_rule.height * par[self.nb] - self.upright_margin
        c.add("final upright", upright, 0.0, np.inf, 1e-5)
        return c

    def value(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        if self.kind == "impulse":
            return q[self.nb + 1] * self.duration
        return q[self.nb]

    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        return self.base.com_state(self._split(q), self._split(qd))

    def q_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.base.q_bounds()
        free = np.full(len(CONSTANTS), np.inf)
        return np.concatenate([lo, -free]), np.concatenate([hi, free])

    def guess(self, x: float, y: float, times: np.ndarray) -> np.ndarray:
        """The base problem's guess from the COM ``(x, y)``, the constants 0 (the caller puts the
        given state on knot 0, :meth:`state_guess`)."""
        g = np.asarray(self.base.guess(x, y, times)).reshape(len(times), 3, self.nb)
        out = np.zeros((len(times), 3, self.nv))
        out[:, :, : self.nb] = g
        return out.ravel()

    def state_guess(
        self, r0: np.ndarray, rd0: np.ndarray, times: np.ndarray, scale: float, force: float
    ) -> np.ndarray:
        """A guess that starts at the state ``(r0, rd0)``: the base guess from its COM, its
        postures shifted to ``r0`` at t = 0 and fading to the base's by mid-horizon."""
        fn = ca.Function("com", [self.base_q], [self.base.com_state(self.base_q, 0 * self.base_q)])
        com = np.array(fn(r0)).ravel()
        g = self.guess(com[0], com[1], times).reshape(len(times), 3, self.nv)
        fade = np.clip(1 - 2 * np.asarray(times) / self.horizon, 0.0, 1.0)
        g[:, 0, : self.nb] += np.outer(fade, r0 - g[0, 0, : self.nb])
        g[0, 1, : self.nb] = rd0
        g[:, 0, self.nb], g[:, 0, self.nb + 1] = scale, force
        return g.ravel()
