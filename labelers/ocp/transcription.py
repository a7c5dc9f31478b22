"""Direct transcription of one Boundary-of-Balance point (one extreme initial COM velocity).

Decision variables: generalized positions ``q``, velocities ``qd`` and accelerations ``qdd`` at
``N + 1`` knots on ``[0, T]`` (interval ``h``). Between knots the acceleration is linear, so
``q(t)`` is a C2 cubic spline and the knot equations

    qd[k+1] = qd[k] + h (qdd[k] + qdd[k+1]) / 2
    q[k+1]  = q[k] + h qd[k] + h^2 (2 qdd[k] + qdd[k+1]) / 6

integrate it exactly. Torques, ground reaction and COP follow from inverse dynamics at any time,
so the dynamics hold everywhere on the spline; the path constraints (torque, COP, friction,
contact) are imposed at the knots and re-checked on a finer grid by :meth:`Transcription.recheck`.

The problem itself (the model's path, initial and final constraints) is a :class:`BobProblem`.
A known external pulse (a force on from t = 0 for ``pulse`` s) reaches the problem's path
constraints as a per-point ``shape``: 1 while it is on, 0 after, and in between a linear ramp of
:data:`PULSE_RAMP` s centred on its end (the same impulse), between two knots placed there. The
spline's accelerations are continuous, so a step in the force could only be followed with a
torque that jumps; over the ramp the accelerations change with the force.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.ocp import ipopt_options
from bobgym.labelers.ocp.compiled import compiled
from bobgym.models.posture import home_com

DIRECTIONS = {"max": 1.0, "min": -1.0}
JOINT_RANGE_TOL = 1e-4  # rad, re-check tolerance on the joint ranges between knots
JOINT_RANGE_MARGIN = 5e-4  # rad, the NLP keeps the knots this far inside the joint ranges
# An optimum that fails the re-check between knots is polished: a recovery from a state POLISH
# of the way to the optimum's (1 % inwards), the smoothness objective alone; its value is then the
# label (a bound within 1 %, on the safe side)
POLISH = 0.99
PULSE_RAMP = 2e-3  # s, the pulse's ramp down at its end: one physics step of the envs
# a knots-only row's band at the interior points, in its re-check tolerances (without one the
# human's touched-down foot slid 8.75 mm between two knots; docs/stepping.md)
KNOTS_ONLY_BAND = 0.5
# s: a given initial state may hold a joint at its range's end (the knee straight); over the
# first RANGE_RELAX_S the knots and the spline keep to the range itself, not its margin
RANGE_RELAX_S = 0.02

Pair = tuple[np.ndarray, np.ndarray]  # lower and upper bounds, or IPOPT's (lam_x, lam_g)


@dataclass
class Constraints:
    """Stacked CasADi constraint expressions with bounds, re-check tolerances and NLP margins.

    The NLP imposes ``lb + margin <= e <= ub - margin`` (a margin keeps the knot solution clear of
    a limit that the spline could cross between knots); the re-check tests ``lb <= e <= ub`` to
    within ``tol``. A ``relax`` widens both bounds by ``relax * shape`` where the schedule's shape
    (:func:`pulse_shape`) is on: a constraint that holds only after the pulse (a touch-down) is an
    equality there and inactive before it. A ``knots_only`` row holds as given at the knots only
    (an equality that fixes a direction of the spline: at the interior points it would
    over-determine the spline), within ``KNOTS_ONLY_BAND`` of its tolerance at the interior
    points (so that the spline cannot drift between the knots), and is re-checked between them to
    its tolerance.
    """

    expr: list[ca.SX] = field(default_factory=list)
    lb: list[float] = field(default_factory=list)
    ub: list[float] = field(default_factory=list)
    tol: list[float] = field(default_factory=list)
    margin: list[float] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    relax: list[float] = field(default_factory=list)
    knots_only: list[bool] = field(default_factory=list)

    def add(
        self, name: str, e: ca.SX, lb: float, ub: float, tol: float = 1e-6, margin: float = 0.0,
        relax: float = 0.0, knots_only: bool = False,
    ) -> None:  # fmt: skip
        """Append a scalar (or vector, same bounds) constraint ``lb <= e <= ub``."""
        e = ca.vec(ca.SX(e))
        n = e.shape[0]
        self.expr.append(e)
        self.lb += [lb] * n
        self.ub += [ub] * n
        self.tol += [tol] * n
        self.margin += [margin] * n
        self.names += [name] * n
        self.relax += [relax] * n
        self.knots_only += [knots_only] * n

    def stacked(self) -> ca.SX:
        return ca.vertcat(*self.expr) if self.expr else ca.SX(0, 1)

    def nlp_bounds(self) -> Pair:
        """Bounds the NLP imposes: tightened by the margins."""
        m = np.array(self.margin)
        return np.array(self.lb) + m, np.array(self.ub) - m


class BobProblem(ABC):
    """What a model contributes to the BoB optimisation (see :class:`Transcription`)."""

    model: mujoco.MjModel
    nv: int
    horizon: float = 3.0
    #: the horizon's coordinate where the horizon is free (the spline then runs over tau in
    #: [0, 1]); None: the horizon is fixed, the spline in seconds
    i_T: int | None = None
    #: size of the problem's parameters ``par`` (a BoB point's: ``[x, y, lean_sign]``)
    n_par: int = 3

    @abstractmethod
    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, shape: ca.SX | float = 0.0) -> Constraints:
        """Constraints at every time: torque limits, COP limits, friction, contact, coupling;
        ``shape`` is the known pulse's on/off value there (a BoB problem has no pulse)."""

    @abstractmethod
    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        """Initial constraints; ``par = [x, y, lean_sign]`` (sampled COM position, lean rule)."""

    @abstractmethod
    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        """Final rest constraints (``par`` as in :meth:`initial`)."""

    def value(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """What the NLP extremises, at t = 0: the initial COM x-velocity (a BoB point)."""
        return self.com_state(q, qd)[2]

    def constant_coordinates(self) -> list[int]:
        """Coordinates held constant over the horizon (their rates are bounded to 0): none."""
        return []

    def seconds(self, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The times ``t`` of a solution's spline ``q`` (rows: times) in seconds."""
        return t if self.i_T is None else t * q[0, self.i_T]

    @abstractmethod
    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """``[x_C, y_C, xd_C, yd_C]`` in paper axes."""

    @abstractmethod
    def q_bounds(self) -> Pair:
        """Simple bounds on ``q`` (joint ranges; +-inf for the floating base)."""

    @abstractmethod
    def guess(self, x: float, y: float, times: np.ndarray) -> np.ndarray:
        """Initial guess of the decision vector (knot ``q, qd, qdd`` at ``times``)."""

    @property
    def coordinate_names(self) -> list[str]:
        """Names of the coordinates ``q`` (for reports)."""
        return [f"q{i}" for i in range(self.nv)]

    def pinned_bounds(self, x: float, y: float) -> Pair | None:
        """Tighter ``q`` bounds for the first stage of a cold start from COM ``(x, y)`` (None:
        single stage)."""
        return None

    def home_x(self) -> float:
        """COM x of the model's home posture (:func:`~bobgym.models.posture.home_com`): the
        BoB grid's anchor and the lean rule's reference."""
        return float(home_com(self.model)[0])

    def lean_sign(self, x: float) -> float:
        """The lean rule: +1 (trunk pitched forward) for a COM x at or ahead of home, else -1."""
        return 1.0 if x >= self.home_x() else -1.0


@dataclass
class PointResult:
    """Outcome of one solve."""

    status: str  # ok | infeasible | max_iter | max_time | failed_check | failed:<ipopt status>
    value: float | None  # extreme initial COM x-velocity, only when status == "ok"
    objective_velocity: float  # the optimiser's velocity, whatever the status
    solve_s: float
    iterations: int
    violation: float  # re-check: max violation / tolerance (<= 1 passes)
    worst: str  # name of the worst re-checked constraint
    w: np.ndarray  # decision vector (for warm starts and the trajectory file)
    multipliers: Pair | None = None  # (lam_x, lam_g) for warm starts

    def after(self, before: PointResult) -> PointResult:
        """This result with the time and iterations of an earlier attempt ``before`` added."""
        self.solve_s += before.solve_s
        self.iterations += before.iterations
        return self


class Transcription:
    """The NLP of one BoB point, built once per problem and mesh, solved for many points.

    Knot times are ``t_k = T (k / N) ** mesh_power``: a power above 1 packs knots into the first
    part of the horizon, where the extreme initial velocity is arrested. With
    ``block_derivatives`` IPOPT gets the constraint Jacobian and the exact Lagrangian Hessian
    assembled from compiled per-point blocks (:meth:`_jacobian`, :meth:`_hessian`) instead of
    CasADi's sweeps over the whole graph: 2x and 20x faster for the whole-body models. IPOPT's
    options are those of :mod:`~bobgym.labelers.ocp.ipopt_options`, ``ipopt`` merged last.
    """

    def __init__(
        self,
        problem: BobProblem,
        n_intervals: int = 30,
        recheck_substeps: int = 8,
        max_iter: int = 1000,
        regularization: float = 1e-6,
        interior_points: int = 0,
        mesh_power: float = 1.0,
        tol: float = 1e-8,
        expand: bool = False,
        ipopt: dict | None = None,
        block_derivatives: bool = False,
        pulse: float | None = None,
    ) -> None:
        if n_intervals < 2 or mesh_power < 1.0 or interior_points < 0:
            raise ValueError("need n_intervals >= 2, mesh_power >= 1 and interior_points >= 0")
        if pulse is not None and not PULSE_RAMP < pulse < problem.horizon / 2:
            raise ValueError(
                f"a pulse must last {PULSE_RAMP} to {problem.horizon / 2} s, got {pulse}"
            )
        self.problem = problem
        self.n = n_intervals
        self.mesh_power = mesh_power
        self.pulse = pulse
        self.t = knot_times(problem.horizon, n_intervals, mesh_power, pulse)
        self.h = np.diff(self.t)
        self.substeps = recheck_substeps
        self.interior_points = interior_points
        self._point_functions()
        # The NLP is an MX graph of calls to the SX functions of one point, mapped over the knots:
        # it builds in well under a second whatever the model size (``expand`` inlines it as SX,
        # which evaluates faster for small models).
        nv = problem.nv
        w = ca.MX.sym("w", 3 * nv * (self.n + 1))
        knots = ca.reshape(w, 3 * nv, self.n + 1)  # one column (q, qd, qdd) per knot
        states = knots[:nv, :], knots[nv : 2 * nv, :], knots[2 * nv :, :]
        # the problem's parameters (a BoB point: x, y, lean sign), then the direction (+1 max,
        # -1 min, 0: feasibility only)
        self.n_par = problem.n_par
        par = ca.MX.sym("par", self.n_par + 1)
        g = self._constraints(knots, states, par)
        objective = self._objective(w, states, par, regularization)
        nlp = {"x": w, "p": par, "f": objective, "g": ca.vertcat(*g)}
        extra = dict(ipopt or {})
        if block_derivatives:
            extra.update(jac_g=self._jacobian(w, par, g), hess_lag=self._hessian(regularization))
        self._nlp = nlp
        self._options = ipopt_options.base(max_iter, tol, expand, extra)
        self.solver = ca.nlpsol("bob", "ipopt", nlp, self._options)
        self._solvers: dict[str, ca.Function] = {}

    def _point_functions(self) -> None:
        """The problem's constraints and COM state at one point as SX functions of
        ``(q, qd, qdd)``, with their bounds, tolerances and names, and the NLP's bounds on ``w``."""
        problem, nv = self.problem, self.problem.nv
        q, qd, qdd = ca.SX.sym("q", nv), ca.SX.sym("qd", nv), ca.SX.sym("qdd", nv)
        shape = ca.SX.sym("shape")
        pc = problem.path(q, qd, qdd, shape)
        # common-subexpression elimination shrinks the model expressions (and their Hessians) ~7x
        self._path = ca.Function("path", [q, qd, qdd, shape], [ca.cse(pc.stacked())])
        self.path_lb, self.path_ub = np.array(pc.lb), np.array(pc.ub)
        self.path_relax = np.array(pc.relax)
        self.path_knots_only = np.array(pc.knots_only, dtype=bool)
        self.path_tol = np.array(pc.tol)
        self._path_nlp_bounds = pc.nlp_bounds()
        self.path_names = pc.names
        self._com = ca.Function("com", [q, qd], [ca.cse(problem.com_state(q, qd))])
        self._value = ca.Function("value", [q, qd], [problem.value(q, qd)])
        pin = ca.SX.sym("pin", problem.n_par)
        ic = problem.initial(q, qd, qdd, pin)
        fc = problem.final(q, qd, qdd, pin)
        self._ic = ca.Function("ic", [q, qd, qdd, pin], [ca.cse(ic.stacked())])
        self._fc = ca.Function("fc", [q, qd, qdd, pin], [ca.cse(fc.stacked())])
        self.ic_lb, self.ic_ub, self.ic_tol = np.array(ic.lb), np.array(ic.ub), np.array(ic.tol)
        self.fc_lb, self.fc_ub, self.fc_tol = np.array(fc.lb), np.array(fc.ub), np.array(fc.tol)
        self._ic_names, self._fc_names = ic.names, fc.names  # row_keys
        lbq, ubq = problem.q_bounds()
        self.limited = np.flatnonzero(np.isfinite(lbq) | np.isfinite(ubq))  # joints with ranges
        self._q_nlp_bounds = (lbq + JOINT_RANGE_MARGIN, ubq - JOINT_RANGE_MARGIN)
        self.lbw, self.ubw = self._bounds(*self._q_nlp_bounds)
        # the pulse's shape at the knots and at each interior point of every interval
        self.shape_knots = pulse_shape(self.t, self.pulse)
        fracs = [j / (self.interior_points + 1) for j in range(1, self.interior_points + 1)]
        self.shape_interior = [pulse_shape(self.t[:-1] + f * self.h, self.pulse) for f in fracs]

    def _constraints(
        self, knots: ca.MX, states: tuple[ca.MX, ca.MX, ca.MX], par: ca.MX
    ) -> list[ca.MX]:
        """The NLP's constraints, in the order :meth:`_jacobian` and :meth:`_hessian` assemble
        them: the knot equations (velocities, positions), the path constraints at the knots, per
        interior point of every interval its path constraints and joint ranges (the spline
        evaluated exactly), then the initial and final constraints. ``states``: the knots'
        ``(q, qd, qdd)`` rows. Sets ``lbg`` and ``ubg``."""
        nv, n, n1 = self.problem.nv, self.n, self.n + 1
        qs, qds, qdds = states
        h = ca.repmat(ca.DM(self.h).T, nv, 1)
        a0, a1 = qdds[:, :-1], qdds[:, 1:]
        g = [
            ca.vec(qds[:, 1:] - qds[:, :-1] - h * (a0 + a1) / 2),
            ca.vec(qs[:, 1:] - qs[:, :-1] - h * qds[:, :-1] - h**2 * (2 * a0 + a1) / 6),
        ]
        lbg = [np.zeros(2 * nv * n)]
        ubg = [np.zeros(2 * nv * n)]
        g.append(ca.vec(self._path.map(n1)(qs, qds, qdds, ca.DM(self.shape_knots).T)))
        lo, hi = self._scheduled(self._path_nlp_bounds, self.shape_knots)
        lbg.append(lo.T.ravel())
        ubg.append(hi.T.ravel())
        lbq, ubq = self._q_nlp_bounds
        # g rows of the joint ranges inside the intervals that start before RANGE_RELAX_S
        self._first_range_rows = []
        early = int(np.sum(self.t[:-1] < RANGE_RELAX_S))
        self._early_knots = early
        for j in range(1, self.interior_points + 1):
            zi = self._interior(knots, j / (self.interior_points + 1))
            qi, vi, ai = zi[:nv, :], zi[nv : 2 * nv, :], zi[2 * nv :, :]
            g.append(ca.vec(self._path.map(n)(qi, vi, ai, ca.DM(self.shape_interior[j - 1]).T)))
            lo, hi = self._scheduled(self._path_nlp_bounds, self.shape_interior[j - 1])
            band = KNOTS_ONLY_BAND * self.path_tol[self.path_knots_only, None]
            lo[self.path_knots_only] -= band
            hi[self.path_knots_only] += band
            lbg.append(lo.T.ravel())
            ubg.append(hi.T.ravel())
            offset = sum(int(np.size(b)) for b in lbg)
            self._first_range_rows += list(range(offset, offset + early * len(self.limited)))
            g.append(ca.vec(qi[self.limited, :]))
            lbg.append(np.tile(lbq[self.limited], n))
            ubg.append(np.tile(ubq[self.limited], n))
        pin = par[: self.n_par]
        g.append(self._ic(qs[:, 0], qds[:, 0], qdds[:, 0], pin))
        g.append(self._fc(qs[:, -1], qds[:, -1], qdds[:, -1], pin))
        lbg += [self.ic_lb, self.fc_lb]
        ubg += [self.ic_ub, self.fc_ub]
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        return g

    def row_keys(self) -> list[tuple]:
        """One key per NLP constraint row, in :meth:`_constraints`' order: where two
        transcriptions' keys are equal, the rows are the same constraint at the same point (the
        knot equations by index, the others by block, point, name and occurrence)."""
        n, nv = self.n, self.problem.nv

        def named(names: list[str], *where) -> list[tuple]:
            seen: dict[str, int] = {}
            out = []
            for name in names:
                seen[name] = seen.get(name, -1) + 1
                out.append((*where, name, seen[name]))
            return out

        keys = [("knot", i) for i in range(2 * nv * n)]
        for p in range(n + 1):
            keys += named(self.path_names, "path", p)
        limited = [self.problem.coordinate_names[i] for i in self.limited]
        for j in range(1, self.interior_points + 1):
            for p in range(n):
                keys += named(self.path_names, "interior", j, p)
            keys += [("range", j, p, name) for p in range(n) for name in limited]
        return keys + named(self._ic_names, "initial") + named(self._fc_names, "final")

    def carry_multipliers(self, other: Transcription, multipliers: Pair) -> Pair:
        """``other``'s multipliers (same decision vector) as this NLP's: its rows' where the
        rows are the same (:meth:`row_keys`), 0 for this NLP's other rows."""
        lam_x, lam_g = (np.asarray(m, dtype=float) for m in multipliers)
        if lam_x.shape != self.lbw.shape:
            raise ValueError(f"need {self.lbw.size} bound multipliers, got {lam_x.size}")
        index = {k: i for i, k in enumerate(other.row_keys())}
        src = np.array([index.get(k, -1) for k in self.row_keys()])
        return lam_x.copy(), np.where(src >= 0, lam_g[np.maximum(src, 0)], 0.0)

    def _scheduled(self, bounds: Pair, shape: np.ndarray) -> Pair:
        """Path bounds ``(ncon, npoints)`` at points of the given schedule shape: ``bounds``
        widened by each row's ``relax`` times the shape."""
        widen = self.path_relax[:, None] * np.asarray(shape, dtype=float)[None, :]
        return bounds[0][:, None] - widen, bounds[1][:, None] + widen

    def _objective(
        self, w: ca.MX, states: tuple[ca.MX, ca.MX, ca.MX], par: ca.MX, regularization: float
    ) -> ca.MX:
        """Minus the problem's value (a BoB point: the initial COM x-velocity) in ``par``'s
        direction, plus the acceleration regularisation; keeps that value as the function
        ``_v0`` of ``w``."""
        qs, qds, qdds = states
        v0 = self._value(qs[:, 0], qds[:, 0])
        reg = regularization * ca.sum2(ca.sum1(qdds[:, :-1] ** 2) * ca.DM(self.h).T)
        self._v0 = ca.Function("v0", [w], [v0])
        return -par[self.n_par] * v0 + reg

    def _jacobian(self, w: ca.MX, par: ca.MX, g: list[ca.MX]) -> ca.Function:
        """Constraints and their Jacobian, assembled from per-point blocks.

        ``g`` is the constructor's list: knot equations (two parts), path constraints at the
        knots, then per interior point its path constraints and joint ranges, then the initial
        and final constraints. Knot equations and joint ranges are linear (their Jacobian is a
        constant); a path block is compiled to C.
        """
        nv, n, n1, ip = self.problem.nv, self.n, self.n + 1, self.interior_points
        nz, nc = 3 * nv, self.path_lb.shape[0]
        z, sh = ca.SX.sym("z", nz), ca.SX.sym("shape")
        q, qd, qdd = z[:nv], z[nv : 2 * nv], z[2 * nv :]
        block = compiled(
            ca.Function("bob_jac_block", [z, sh], [ca.jacobian(self._path(q, qd, qdd, sh), z)])
        )
        pin = ca.SX.sym("pin", self.n_par)
        jic = ca.Function("jic", [z, pin], [ca.jacobian(self._ic(q, qd, qdd, pin), z)])
        jfc = ca.Function("jfc", [z, pin], [ca.jacobian(self._fc(q, qd, qdd, pin), z)])

        def constant(expr: ca.MX) -> ca.DM:
            return ca.Function("jl", [w], [ca.jacobian(expr, w)])(np.zeros(w.shape[0]))

        zs = ca.reshape(w, nz, n1)
        rows = [constant(g[0]), constant(g[1])]
        rows.append(ca.diagcat(*ca.horzsplit(block.map(n1)(zs, ca.DM(self.shape_knots).T), nz)))
        h = ca.DM(self.h).T
        hk, jb = ca.SX.sym("h"), ca.SX.sym("J", nc, nz)
        for j in range(1, ip + 1):
            frac = j / (ip + 1)
            project = ca.Function(
                f"proj{j}", [jb, hk], [ca.mtimes(jb, _interior_map(nv, hk, frac))]
            )
            shapes = ca.DM(self.shape_interior[j - 1]).T
            blocks = block.map(n)(self._interior(zs, frac), shapes)
            halves = ca.horzsplit(project.map(n)(blocks, h), nz)
            left = ca.horzcat(ca.diagcat(*halves[0::2]), ca.MX(nc * n, nz))
            right = ca.horzcat(ca.MX(nc * n, nz), ca.diagcat(*halves[1::2]))
            rows += [left + right, constant(g[2 + 2 * j])]
        pin_mx = par[: self.n_par]
        rows.append(ca.horzcat(jic(zs[:, 0], pin_mx), ca.MX(g[-2].shape[0], nz * n)))
        rows.append(ca.horzcat(ca.MX(g[-1].shape[0], nz * n), jfc(zs[:, -1], pin_mx)))
        return ca.Function(
            "jac_g", [w, par], [ca.vertcat(*g), ca.vertcat(*rows)], ["x", "p"], ["g", "jac_g_x"]
        )

    def _hessian(self, regularization: float) -> ca.Function:
        """Upper triangle of the Lagrangian's exact Hessian, assembled from per-point blocks.

        The knot equations and joint ranges are linear, so the Hessian is the sum of one
        ``3 nv`` block per knot (path constraints, regularisation, and the initial or final
        constraints and objective at the ends) and one ``6 nv`` block per interval (path
        constraints at its interior points, which are linear in the interval's two knots). The
        per-point block is compiled to C (:func:`~bobgym.labelers.ocp.compiled.compiled`).
        """
        nv, n, n1, ip = self.problem.nv, self.n, self.n + 1, self.interior_points
        nz, nc = 3 * nv, self.path_lb.shape[0]
        z, lam, c, sig = ca.SX.sym("z", nz), ca.SX.sym("lam", nc), ca.SX.sym("c"), ca.SX.sym("s")
        sh = ca.SX.sym("shape")
        lag = ca.dot(lam, self._path(z[:nv], z[nv : 2 * nv], z[2 * nv :], sh))
        qdd2 = ca.diag(ca.vertcat(ca.DM.zeros(2 * nv), 2 * ca.DM.ones(nv)))
        block = ca.Function(
            "bob_hess_block", [z, lam, c, sig, sh], [ca.hessian(lag, z)[0] + sig * c * qdd2]
        )
        block = compiled(block)
        npar = self.n_par
        par = ca.SX.sym("par", npar + 1)
        lic, lfc = ca.SX.sym("lic", self.ic_lb.shape[0]), ca.SX.sym("lfc", self.fc_lb.shape[0])
        q, qd, qdd = z[:nv], z[nv : 2 * nv], z[2 * nv :]
        l0 = -sig * par[npar] * self._value(q, qd) + ca.dot(lic, self._ic(q, qd, qdd, par[:npar]))
        first = ca.Function("h0", [z, par, sig, lic], [ca.hessian(l0, z)[0]])
        lN = ca.dot(lfc, self._fc(q, qd, qdd, par[:npar]))
        last = ca.Function("hN", [z, lfc, par], [ca.hessian(lN, z)[0]])

        w = ca.MX.sym("w", nz * n1)
        par_mx, lam_f = ca.MX.sym("p", npar + 1), ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", self.lbg.shape[0])
        zs = ca.reshape(w, nz, n1)
        off = 2 * nv * n  # knot equations: linear
        lam_knots = ca.reshape(lam_g[off : off + nc * n1], nc, n1)
        off += nc * n1
        h, zero = ca.DM(self.h).T, ca.DM.zeros(1, n)
        hk, hb = ca.SX.sym("h"), ca.SX.sym("H", nz, nz)
        inter = ca.MX(2 * nz, 2 * nz * n)
        for j in range(1, ip + 1):
            lam_j = ca.reshape(lam_g[off : off + nc * n], nc, n)
            off += nc * n + len(self.limited) * n  # then the joint ranges there: linear
            frac = j / (ip + 1)
            p = _interior_map(nv, hk, frac)
            cong = ca.Function(f"cong{j}", [hb, hk], [ca.mtimes([p.T, hb, p])])
            shapes = ca.DM(self.shape_interior[j - 1]).T
            blocks = block.map(n)(self._interior(zs, frac), lam_j, zero, zero, shapes)
            inter += cong.map(n)(blocks, h)
        nic = self.ic_lb.shape[0]
        lam_ic, lam_fc = lam_g[off : off + nic], lam_g[off + nic :]
        weights = ca.DM(np.append(regularization * self.h, 0.0)).T
        shapes = ca.DM(self.shape_knots).T
        knots = block.map(n1)(zs, lam_knots, weights, ca.repmat(lam_f, 1, n1), shapes)
        knots = ca.horzsplit(knots, nz)
        knots[0] += first(zs[:, 0], par_mx, lam_f, lam_ic)
        knots[-1] += last(zs[:, -1], lam_fc, par_mx)
        hess = ca.diagcat(*knots)
        if ip:  # interval blocks overlap their neighbours: place even and odd ones apart
            blocks = ca.horzsplit(inter, 2 * nz)
            for start in (0, 1):
                part = blocks[start::2]
                rest = nz * n1 - nz * start - 2 * nz * len(part)
                pads = [ca.MX(nz, nz)] * start + part + ([ca.MX(rest, rest)] if rest else [])
                hess += ca.diagcat(*pads)
        return ca.Function(
            "hess_lag",
            [w, par_mx, lam_f, lam_g],
            [ca.triu(hess)],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        )

    def _interior(self, zs: ca.MX, frac: float) -> ca.MX:
        """Spline states ``(q, qd, qdd)`` at ``frac`` of every interval (columns)."""
        nv = self.problem.nv
        h = ca.repmat(ca.DM(self.h).T, nv, 1)
        q, qd, qdd = zs[:nv, :], zs[nv : 2 * nv, :], zs[2 * nv :, :]
        return ca.vertcat(*_spline_at(q[:, :-1], qd[:, :-1], qdd[:, :-1], qdd[:, 1:], h, frac))

    # ------------------------------------------------------------------ helpers
    def spline(self, w: np.ndarray, substeps: int) -> tuple[np.ndarray, ...]:
        """The solution's spline on a grid ``substeps`` times finer than the mesh (see
        :func:`spline`)."""
        return spline(self.t, w, self.problem.nv, substeps)

    def violations(self, w: np.ndarray, par: np.ndarray) -> dict[str, float]:
        """Independent check of a solution on a grid ``substeps`` times finer than the mesh.

        Every path constraint and the joint ranges are evaluated between the knots, initial and
        final constraints on the re-integrated spline. Returns, per constraint name, the largest
        violation divided by its tolerance (<= 1 passes).
        """
        t, q, qd, qdd = self.spline(w, self.substeps)
        out: dict[str, float] = {}

        def record(names: list[str], vals: np.ndarray, lo: Any, hi: Any, tol: Any) -> None:
            """Fold in the worst ratio of each row of ``vals`` (bounds: arrays or floats)."""
            ratio = np.max(np.maximum(lo - vals, vals - hi) / tol, axis=1)
            for name, r in zip(names, ratio):
                out[name] = max(out.get(name, -np.inf), float(r))

        vals = self._path_values(t, q, qd, qdd)  # (ncon, ntimes)
        lo, hi = self._scheduled((self.path_lb, self.path_ub), pulse_shape(t, self.pulse))
        record(self.path_names, vals, lo, hi, self.path_tol[:, None])
        if self.limited.size:
            lbq, ubq = self.problem.q_bounds()
            beyond = np.maximum(lbq - q, q - ubq)[:, self.limited]
            record(["joint range"], np.max(beyond, axis=1)[None, :], -np.inf, 0.0, JOINT_RANGE_TOL)
        pin = par[: self.n_par]
        ic = np.array(self._ic(q[0], qd[0], qdd[0], pin))
        fc = np.array(self._fc(q[-1], qd[-1], qdd[-1], pin))
        record(
            ["initial"] * ic.shape[0],
            ic,
            self.ic_lb[:, None],
            self.ic_ub[:, None],
            self.ic_tol[:, None],
        )
        record(
            ["final"] * fc.shape[0],
            fc,
            self.fc_lb[:, None],
            self.fc_ub[:, None],
            self.fc_tol[:, None],
        )
        return out

    def binding(self, w: np.ndarray, within: float = 2.0) -> dict[str, tuple[float, float]]:
        """The path constraints and joint ranges a solution rides on: per name, the first and
        last time (s) at which some row of it lies within ``within`` tolerances of a bound, on
        the re-check grid. What binds an optimum (the evidence for what limits the BoB)."""
        t, q, qd, qdd = self.spline(w, self.substeps)
        vals = self._path_values(t, q, qd, qdd)
        lo, hi = self._scheduled((self.path_lb, self.path_ub), pulse_shape(t, self.pulse))
        sec = self.problem.seconds(t, q)
        slack = np.minimum(vals - lo, hi - vals)
        near = slack <= within * self.path_tol[:, None]
        rows: dict[str, np.ndarray] = {}
        for name, hit in zip(self.path_names, near):
            rows[name] = rows.get(name, np.zeros(t.size, bool)) | hit
        if self.limited.size:
            lbq, ubq = self.problem.q_bounds()
            gap = np.minimum(q - lbq, ubq - q)[:, self.limited]
            names = [self.problem.coordinate_names[i] for i in self.limited]
            near_range = gap <= JOINT_RANGE_MARGIN + within * JOINT_RANGE_TOL  # the NLP's margin
            for name, hit in zip(names, near_range.T):
                rows[f"range {name}"] = hit
        return {k: (float(sec[v][0]), float(sec[v][-1])) for k, v in rows.items() if v.any()}

    def path_extreme(self, w: np.ndarray, name: str) -> float:
        """The largest magnitude of the path rows called ``name`` along the solution ``w`` on the
        re-check grid (a one-line ValueError where there are none)."""
        rows = [i for i, n in enumerate(self.path_names) if n == name]
        if not rows:
            raise ValueError(f"the transcription has no {name!r} rows")
        return float(np.abs(self._path_values(*self.spline(w, self.substeps))[rows]).max())

    def com(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The problem's ``[x_C, y_C, xd_C, yd_C]`` of one numeric state."""
        return np.array(self._com(q, qd)).ravel()

    def _path_values(
        self, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> np.ndarray:
        """The path constraints at the times ``t`` of spline samples: ``(ncon, ntimes)``."""
        shape = pulse_shape(t, self.pulse)[None, :]
        return np.array(self._path.map(q.shape[0])(q.T, qd.T, qdd.T, shape))

    def recheck(self, w: np.ndarray, par: np.ndarray) -> tuple[float, str]:
        """Worst re-checked violation ratio (<= 1 passes) and the constraint it belongs to."""
        v = self.violations(w, par)
        name = max(v, key=v.get)
        return v[name], name

    def solve(
        self,
        x: float,
        y: float,
        direction: str,
        w0: np.ndarray | None,
        multipliers: tuple[np.ndarray, np.ndarray] | None = None,
        monotone: bool = False,
    ) -> PointResult:
        """Extreme initial COM x-velocity (``direction`` 'max' or 'min') from COM ``(x, y)``.

        ``w0`` warm-starts the primal variables (default: the problem's guess); with
        ``multipliers`` too, IPOPT warm-starts from them (a neighbour's solution), with the
        adaptive barrier update unless ``monotone``.
        """
        if direction not in DIRECTIONS:
            raise ValueError(f"direction must be 'max' or 'min', not {direction!r}")
        par = np.array([x, y, self.problem.lean_sign(x), DIRECTIONS[direction]])
        if w0 is None:
            w0 = self.problem.guess(x, y, self.t)
            pinned = self.problem.pinned_bounds(x, y)
            if pinned is not None:  # two-stage cold start: a restricted problem first
                first = self._run(self.solver, par, w0, None, self._bounds(*pinned))
                second = self._run(self._warm_solver("restart"), par, first[0], first[1], None)
                w, lam, ret = second[:3]
                dt, iters = first[3] + second[3], first[4] + second[4]
                return self._result(par, w, lam, ret, dt, iters)
        if multipliers is None:
            solver = self.solver
        else:
            solver = self._warm_solver("restart" if monotone else "neighbour")
        w, lam, ret, dt, iters = self._run(solver, par, w0, multipliers, None)
        return self._result(par, w, lam, ret, dt, iters)

    def solve_from(self, q0: np.ndarray, qd0: np.ndarray, w0: np.ndarray) -> PointResult:
        """A recovery from the given initial state instead of an extreme one: knot 0 fixed to
        ``(q0, qd0)``, the path, initial and final constraints as in :meth:`solve`, and only the
        acceleration regularisation as objective. ``value`` is the initial COM x-velocity."""
        nv = self.problem.nv
        com = np.array(self._com(q0, qd0)).ravel()
        par = np.array([com[0], com[1], self.problem.lean_sign(com[0]), 0.0])
        lbw, ubw = self.lbw.copy(), self.ubw.copy()
        lbw[: 2 * nv] = ubw[: 2 * nv] = np.concatenate([q0, qd0])
        w0 = np.array(w0, dtype=float)
        w0[: 2 * nv] = lbw[: 2 * nv]
        w, lam, ret, dt, iters = self._run(self.solver, par, w0, None, (lbw, ubw))
        return self._result(par, w, lam, ret, dt, iters)

    def solve_state(
        self,
        par: np.ndarray,
        sign: float,
        knot0: Pair,
        w0: np.ndarray,
        multipliers: Pair | None = None,
        monotone: bool = False,
    ) -> PointResult:
        """Extremise the problem's value in the direction ``sign`` (+1, -1; 0: feasibility with
        the regularisation as objective) with knot 0's ``(q, qd, qdd)`` within ``knot0`` bounds
        and the problem's parameters ``par`` (a recovery from a given state,
        :mod:`bobgym.labelers.ocp.from_state`); warm starts as in :meth:`solve`."""
        full = np.append(np.asarray(par, dtype=float), sign)
        if full.shape != (self.n_par + 1,):
            raise ValueError(f"need {self.n_par} problem parameters, got {len(par)}")
        lbw, ubw = self.lbw.copy(), self.ubw.copy()
        nz = 3 * self.problem.nv
        # the given state replaces the NLP's own bounds on knot 0 (its joint-range margin too)
        lo0, hi0 = (np.asarray(b, dtype=float) for b in knot0)
        lbw[:nz] = np.where(np.isfinite(lo0), lo0, lbw[:nz])
        ubw[:nz] = np.where(np.isfinite(hi0), hi0, ubw[:nz])
        w0 = np.clip(np.asarray(w0, dtype=float), lbw, ubw)
        if multipliers is None:
            solver = self.solver
        else:
            solver = self._warm_solver("restart" if monotone else "neighbour")
        # a given joint at its range's end (the knee straight) may stay there a while: the early
        # knots and spline keep to the range itself (RANGE_RELAX_S)
        lbq, ubq = self.problem.q_bounds()
        nv = self.problem.nv
        for k in range(1, self._early_knots + 1):
            q = slice(k * nz, k * nz + nv)
            pinned = lbw[q] == ubw[q]
            lbw[q] = np.where(pinned, lbw[q], np.maximum(lbq, lbw[q] - JOINT_RANGE_MARGIN))
            ubw[q] = np.where(pinned, ubw[q], np.minimum(ubq, ubw[q] + JOINT_RANGE_MARGIN))
        lbg, ubg = self.lbg.copy(), self.ubg.copy()
        rows = self._first_range_rows
        lbg[rows] -= JOINT_RANGE_MARGIN
        ubg[rows] += JOINT_RANGE_MARGIN
        w, lam, ret, dt, iters = self._run(solver, full, w0, multipliers, (lbw, ubw), (lbg, ubg))
        return self._result(full, w, lam, ret, dt, iters)

    def _warm_solver(self, kind: str) -> ca.Function:
        """IPOPT warm-started with the monotone ('restart') or adaptive ('neighbour') barrier."""
        if kind not in self._solvers:
            options = ipopt_options.warm(self._options, kind)
            self._solvers[kind] = ca.nlpsol(f"bob_{kind}", "ipopt", self._nlp, options)
        return self._solvers[kind]

    def _bounds(self, lbq: np.ndarray, ubq: np.ndarray) -> Pair:
        """Decision-vector bounds with the given ``q`` bounds at every knot. The problem's
        constant coordinates get zero acceleration everywhere and zero velocity at knot 0 (the
        knot equations carry both on: fixing every rate would leave empty equality rows)."""
        nv, n1 = self.problem.nv, self.n + 1
        constant = self.problem.constant_coordinates()
        rate, acc = np.full(nv, np.inf), np.full(nv, np.inf)
        acc[constant] = 0.0
        lo = np.tile(np.concatenate([lbq, -rate, -acc]), n1)
        hi = np.tile(np.concatenate([ubq, rate, acc]), n1)
        lo[[nv + c for c in constant]] = hi[[nv + c for c in constant]] = 0.0
        return lo, hi

    def _run(
        self,
        solver: ca.Function,
        par: np.ndarray,
        w0: np.ndarray,
        multipliers: Pair | None,
        bounds: Pair | None,
        g_bounds: Pair | None = None,
    ) -> tuple[np.ndarray, Pair, str, float, int]:
        """One IPOPT run: ``(w, (lam_x, lam_g), return status, seconds, iterations)``."""
        lbw, ubw = bounds if bounds is not None else (self.lbw, self.ubw)
        lbg, ubg = g_bounds if g_bounds is not None else (self.lbg, self.ubg)
        args = dict(x0=w0, p=par, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
        if multipliers is not None:
            args.update(lam_x0=multipliers[0], lam_g0=multipliers[1])
        t0 = time.perf_counter()
        sol = solver(**args)
        dt = time.perf_counter() - t0
        stats = solver.stats()
        w = np.array(sol["x"]).ravel()
        lam = (np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel())
        return w, lam, stats.get("return_status", "unknown"), dt, int(stats.get("iter_count", -1))

    def _result(
        self, par: np.ndarray, w: np.ndarray, lam: Pair, ret: str, dt: float, iters: int
    ) -> PointResult:
        """The re-checked outcome of a run (:meth:`_run`)."""
        v = float(self._v0(w))
        viol, worst = self.recheck(w, par)
        if ret == "Solve_Succeeded":
            status = "ok" if viol <= 1.0 else "failed_check"
        elif ret == "Infeasible_Problem_Detected":
            status = "infeasible"
        elif ret == "Maximum_Iterations_Exceeded":
            status = "max_iter"
        elif ret == "Maximum_CpuTime_Exceeded":
            status = "max_time"
        else:
            status = f"failed:{ret}"
        value = v if status == "ok" else None
        return PointResult(status, value, v, dt, iters, viol, worst, w, lam)


def knot_times(
    horizon: float, n_intervals: int, mesh_power: float = 1.0, pulse: float | None = None
) -> np.ndarray:
    """Knot times ``t_k = horizon (k / N) ** mesh_power``; with a ``pulse`` (its duration), the
    inner knot nearest its end and the next one moved onto the ends of its ramp."""
    t = horizon * np.linspace(0.0, 1.0, n_intervals + 1) ** mesh_power
    if pulse is not None:
        k = 1 + int(np.argmin(np.abs(t[1:-2] - pulse)))
        t[k], t[k + 1] = pulse - PULSE_RAMP / 2, pulse + PULSE_RAMP / 2
    if np.any(np.diff(t) <= 0):
        raise ValueError(f"a pulse of {pulse} s does not fit a mesh of {n_intervals} intervals")
    return t


def pulse_shape(t: np.ndarray, pulse: float | None) -> np.ndarray:
    """The pulse's shape at the times ``t``: 1 until the ramp, 0 after it (no pulse: 0)."""
    t = np.asarray(t, dtype=float)
    if pulse is None:
        return np.zeros(t.shape)
    return np.clip((pulse + PULSE_RAMP / 2 - t) / PULSE_RAMP, 0.0, 1.0)


def unpack(w: np.ndarray, nv: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split a decision vector into knot ``(q, qd, qdd)`` arrays of shape ``(N + 1, nv)``."""
    mat = np.asarray(w, dtype=float).reshape(-1, 3 * nv)
    return mat[:, :nv], mat[:, nv : 2 * nv], mat[:, 2 * nv :]


def spline(times: np.ndarray, w: np.ndarray, nv: int, substeps: int) -> tuple[np.ndarray, ...]:
    """Re-integrate a solution's spline from ``q[0], qd[0]`` and its knot accelerations.

    Returns ``(t, q, qd, qdd)`` at ``N * substeps + 1`` times; the positions are integrated
    afresh (not read from the knots), so a knot-equation residual shows up as a difference.
    """
    q, qd, qdd = unpack(w, nv)
    h = np.diff(times)
    ts, qs, qds, qdds = [], [], [], []
    qk, vk = q[0].copy(), qd[0].copy()
    for k in range(len(h)):
        for j in range(substeps):
            out = _spline_at(qk, vk, qdd[k], qdd[k + 1], h[k], j / substeps)
            ts.append(times[k] + h[k] * j / substeps)
            qs.append(out[0])
            qds.append(out[1])
            qdds.append(out[2])
        qk, vk, _ = _spline_at(qk, vk, qdd[k], qdd[k + 1], h[k], 1.0)
    ts.append(times[-1])
    qs.append(qk)
    qds.append(vk)
    qdds.append(qdd[-1])
    return np.array(ts), np.array(qs), np.array(qds), np.array(qdds)


def _interior_map(nv: int, h: ca.SX, frac: float) -> ca.SX:
    """The (linear) map from an interval's two knot states ``(z_k, z_k+1)`` to its spline state
    at ``frac``, for an interval of length ``h``."""
    zz = ca.SX.sym("zz", 6 * nv)
    zi = ca.vertcat(*_spline_at(zz[:nv], zz[nv : 2 * nv], zz[2 * nv : 3 * nv], zz[-nv:], h, frac))
    return ca.jacobian(zi, zz)


def _spline_at(q: Any, qd: Any, a0: Any, a1: Any, h: Any, frac: float) -> tuple[Any, Any, Any]:
    """Position, velocity and acceleration at ``frac`` of an interval of linear acceleration
    (numpy arrays or CasADi expressions alike)."""
    tau = h * frac
    da = (a1 - a0) / h
    return (
        q + qd * tau + a0 * tau**2 / 2 + da * tau**3 / 6,
        qd + a0 * tau + da * tau**2 / 2,
        a0 + da * tau,
    )
