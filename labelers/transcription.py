"""Direct transcription of one Boundary-of-Balance point (one extreme initial COM velocity).

Decision variables: generalized positions ``q``, velocities ``qd`` and accelerations ``qdd`` at
``N + 1`` uniform knots on ``[0, T]``. Between knots the acceleration is linear, so ``q(t)`` is a
C2 cubic spline and the knot equations

    qd[k+1] = qd[k] + h (qdd[k] + qdd[k+1]) / 2
    q[k+1]  = q[k] + h qd[k] + h^2 (2 qdd[k] + qdd[k+1]) / 6

integrate it exactly. Torques, ground reaction and COP follow from inverse dynamics at any time,
so the dynamics hold everywhere on the spline; the path constraints (torque, COP, friction,
contact) are imposed at the knots and re-checked on a finer grid by :meth:`Transcription.recheck`.

The problem itself (the model's path, initial and final constraints) is a :class:`BobProblem`.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

DIRECTIONS = {"max": 1.0, "min": -1.0}


@dataclass
class Constraints:
    """Stacked CasADi constraint expressions with bounds (and re-check tolerances)."""

    expr: list[ca.SX] = field(default_factory=list)
    lb: list[float] = field(default_factory=list)
    ub: list[float] = field(default_factory=list)
    tol: list[float] = field(default_factory=list)
    names: list[str] = field(default_factory=list)

    def add(self, name: str, e: ca.SX, lb: float, ub: float, tol: float = 1e-6) -> None:
        """Append a scalar (or vector, same bounds) constraint ``lb <= e <= ub``."""
        e = ca.vec(ca.SX(e))
        n = e.shape[0]
        self.expr.append(e)
        self.lb += [lb] * n
        self.ub += [ub] * n
        self.tol += [tol] * n
        self.names += [name] * n

    def stacked(self) -> ca.SX:
        return ca.vertcat(*self.expr) if self.expr else ca.SX(0, 1)


class BobProblem(ABC):
    """What a model contributes to the BoB optimisation (see :class:`Transcription`)."""

    name: str
    nv: int
    horizon: float = 3.0

    @abstractmethod
    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Constraints:
        """Constraints at every time: torque limits, COP limits, friction, contact, coupling."""

    @abstractmethod
    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        """Initial constraints; ``par = [x, y, lean_sign]`` (sampled COM position, lean rule)."""

    @abstractmethod
    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Constraints:
        """Final rest constraints."""

    @abstractmethod
    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """``[x_C, y_C, xd_C, yd_C]`` in paper axes."""

    @abstractmethod
    def q_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Simple bounds on ``q`` (joint ranges; +-inf for the floating base)."""

    @abstractmethod
    def guess(self, x: float, y: float, n: int) -> np.ndarray:
        """Initial guess of the decision vector (``3 nv (n + 1)``) for a start at COM ``(x, y)``."""

    @abstractmethod
    def home_x(self) -> float:
        """COM x of the home (rest) posture: the lean rule's reference."""


@dataclass
class PointResult:
    """Outcome of one solve."""

    status: str  # ok | infeasible | max_iter | failed_check | failed:<ipopt status>
    value: float | None  # extreme initial COM x-velocity, only when status == "ok"
    objective_velocity: float  # the optimiser's velocity, whatever the status
    solve_s: float
    iterations: int
    violation: float  # re-check: max violation / tolerance (<= 1 passes)
    worst: str  # name of the worst re-checked constraint
    w: np.ndarray  # decision vector (for warm starts and the trajectory file)


class Transcription:
    """The NLP of one BoB point, built once per problem and mesh, solved for many points."""

    def __init__(
        self,
        problem: BobProblem,
        n_intervals: int = 30,
        recheck_substeps: int = 8,
        max_iter: int = 1000,
        regularization: float = 1e-6,
        interior_points: int = 0,
    ) -> None:
        self.problem = problem
        self.n = n_intervals
        self.h = problem.horizon / n_intervals
        self.substeps = recheck_substeps
        nv = problem.nv
        q, qd, qdd = ca.SX.sym("q", nv), ca.SX.sym("qd", nv), ca.SX.sym("qdd", nv)
        pc = problem.path(q, qd, qdd)
        self._path = ca.Function("path", [q, qd, qdd], [pc.stacked()])
        self.path_lb = np.array(pc.lb)
        self.path_ub = np.array(pc.ub)
        self.path_tol = np.array(pc.tol)
        self.path_names = pc.names
        self._com = ca.Function("com", [q, qd], [problem.com_state(q, qd)])

        n1 = self.n + 1
        w = ca.SX.sym("w", 3 * nv * n1)
        mat = ca.reshape(w, 3 * nv, n1)
        qs, qds, qdds = mat[:nv, :], mat[nv : 2 * nv, :], mat[2 * nv :, :]
        par = ca.SX.sym("par", 4)  # x, y, lean sign, direction (+1 max, -1 min)
        g, lbg, ubg = [], [], []
        h = self.h
        for k in range(self.n):
            g.append(qds[:, k + 1] - qds[:, k] - h * (qdds[:, k] + qdds[:, k + 1]) / 2)
            g.append(
                qs[:, k + 1]
                - qs[:, k]
                - h * qds[:, k]
                - h**2 * (2 * qdds[:, k] + qdds[:, k + 1]) / 6
            )
            lbg += [0.0] * 2 * nv
            ubg += [0.0] * 2 * nv
        path_all = self._path.map(n1)(qs, qds, qdds)
        g.append(ca.vec(path_all))
        lbg += list(np.tile(self.path_lb, n1))
        ubg += list(np.tile(self.path_ub, n1))
        # optionally also at interior points of every interval (spline evaluated exactly)
        for j in range(1, interior_points + 1):
            tau = h * j / (interior_points + 1)
            a0, a1 = qdds[:, :-1], qdds[:, 1:]
            da = (a1 - a0) / h
            qi = qs[:, :-1] + qds[:, :-1] * tau + a0 * tau**2 / 2 + da * tau**3 / 6
            vi = qds[:, :-1] + a0 * tau + da * tau**2 / 2
            ai = a0 + da * tau
            g.append(ca.vec(self._path.map(self.n)(qi, vi, ai)))
            lbg += list(np.tile(self.path_lb, self.n))
            ubg += list(np.tile(self.path_ub, self.n))
        pin = ca.SX.sym("pin", 3)
        ic = problem.initial(q, qd, qdd, pin)
        fc = problem.final(q, qd, qdd)
        self._ic = ca.Function("ic", [q, qd, qdd, pin], [ic.stacked()])
        self._fc = ca.Function("fc", [q, qd, qdd], [fc.stacked()])
        self.ic_lb, self.ic_ub, self.ic_tol = np.array(ic.lb), np.array(ic.ub), np.array(ic.tol)
        self.fc_lb, self.fc_ub, self.fc_tol = np.array(fc.lb), np.array(fc.ub), np.array(fc.tol)
        g.append(self._ic(qs[:, 0], qds[:, 0], qdds[:, 0], par[:3]))
        g.append(self._fc(qs[:, -1], qds[:, -1], qdds[:, -1]))
        lbg += ic.lb + fc.lb
        ubg += ic.ub + fc.ub
        v0 = problem.com_state(qs[:, 0], qds[:, 0])[2]
        reg = regularization * h * ca.sumsqr(qdds)
        objective = -par[3] * v0 + reg
        self._v0 = ca.Function("v0", [w], [v0])
        lbq, ubq = problem.q_bounds()
        inf = np.full(nv, np.inf)
        self.lbw = np.tile(np.concatenate([lbq, -inf, -inf]), n1)
        self.ubw = np.tile(np.concatenate([ubq, inf, inf]), n1)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        nlp = {"x": w, "p": par, "f": objective, "g": ca.vertcat(*g)}
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.max_iter": max_iter,
            "ipopt.tol": 1e-8,
            "ipopt.sb": "yes",
        }
        self.solver = ca.nlpsol("bob", "ipopt", nlp, opts)

    # ------------------------------------------------------------------ helpers
    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Split a decision vector into ``(q, qd, qdd)`` arrays of shape ``(N + 1, nv)``."""
        nv = self.problem.nv
        mat = np.asarray(w, dtype=float).reshape(self.n + 1, 3 * nv)
        return mat[:, :nv], mat[:, nv : 2 * nv], mat[:, 2 * nv :]

    def times(self) -> np.ndarray:
        return np.linspace(0.0, self.problem.horizon, self.n + 1)

    def spline(self, w: np.ndarray, substeps: int) -> tuple[np.ndarray, ...]:
        """Re-integrate the spline from ``q[0], qd[0]`` and the accelerations on a finer grid.

        Returns ``(t, q, qd, qdd)`` at ``N * substeps + 1`` times; the positions are integrated
        afresh (not read from the knots), so a knot-equation residual shows up as a difference.
        """
        q, qd, qdd = self.unpack(w)
        h = self.h
        ts, qs, qds, qdds = [], [], [], []
        qk, vk = q[0].copy(), qd[0].copy()
        for k in range(self.n):
            a0, a1 = qdd[k], qdd[k + 1]
            da = (a1 - a0) / h
            for j in range(substeps):
                tau = h * j / substeps
                ts.append(k * h + tau)
                qdds.append(a0 + da * tau)
                qds.append(vk + a0 * tau + da * tau**2 / 2)
                qs.append(qk + vk * tau + a0 * tau**2 / 2 + da * tau**3 / 6)
            qk = qk + vk * h + a0 * h**2 / 2 + da * h**3 / 6
            vk = vk + a0 * h + da * h**2 / 2
        ts.append(self.problem.horizon)
        qs.append(qk)
        qds.append(vk)
        qdds.append(qdd[-1])
        return np.array(ts), np.array(qs), np.array(qds), np.array(qdds)

    def recheck(self, w: np.ndarray, par: np.ndarray) -> tuple[float, str]:
        """Independent check of a solution on a grid ``substeps`` times finer than the mesh.

        Every path constraint is evaluated between the knots; initial and final constraints are
        evaluated on the re-integrated spline. Returns the largest violation divided by its
        tolerance (the point passes when this is <= 1) and the name of that constraint.
        """
        _, q, qd, qdd = self.spline(w, self.substeps)
        vals = np.array(self._path.map(q.shape[0])(q.T, qd.T, qdd.T))  # (ncon, ntimes)
        lb, ub, tol = self.path_lb[:, None], self.path_ub[:, None], self.path_tol[:, None]
        viol = np.maximum(lb - vals, vals - ub) / tol
        worst = float(np.max(viol)) if viol.size else 0.0
        name = self.path_names[int(np.argmax(np.max(viol, axis=1)))] if viol.size else ""
        lbq, ubq = self.problem.q_bounds()
        qv = np.max(np.maximum(lbq - q, q - ubq) / 1e-4)
        if qv > worst:
            worst, name = float(qv), "joint range"
        for fun, args, lo, hi, tl, nm in (
            (
                self._ic,
                (q[0], qd[0], qdd[0], par[:3]),
                self.ic_lb,
                self.ic_ub,
                self.ic_tol,
                "initial",
            ),
            (self._fc, (q[-1], qd[-1], qdd[-1]), self.fc_lb, self.fc_ub, self.fc_tol, "final"),
        ):
            if lo.size:
                v = np.array(fun(*args)).ravel()
                r = float(np.max(np.maximum(lo - v, v - hi) / tl))
                if r > worst:
                    worst, name = r, nm
        return worst, name

    def solve(self, x: float, y: float, direction: str, w0: np.ndarray | None) -> PointResult:
        """Extreme initial COM x-velocity (``direction`` 'max' or 'min') from COM ``(x, y)``."""
        if direction not in DIRECTIONS:
            raise ValueError(f"direction must be 'max' or 'min', not {direction!r}")
        lean = 1.0 if x >= self.problem.home_x() else -1.0
        par = np.array([x, y, lean, DIRECTIONS[direction]])
        if w0 is None:
            w0 = self.problem.guess(x, y, self.n)
        t0 = time.perf_counter()
        sol = self.solver(x0=w0, p=par, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        dt = time.perf_counter() - t0
        stats = self.solver.stats()
        ret = stats.get("return_status", "unknown")
        iters = int(stats.get("iter_count", -1))
        w = np.array(sol["x"]).ravel()
        v = float(self._v0(w))
        viol, worst = self.recheck(w, par)
        if ret == "Solve_Succeeded":
            status = "ok" if viol <= 1.0 else "failed_check"
        elif ret == "Infeasible_Problem_Detected":
            status = "infeasible"
        elif ret == "Maximum_Iterations_Exceeded":
            status = "max_iter"
        else:
            status = f"failed:{ret}"
        return PointResult(status, v if status == "ok" else None, v, dt, iters, viol, worst, w)
