"""The footed LIP with a massless swing leg: the stepping problems' check model, on the same NLP.

The LIP of :class:`~bobgym.labelers.ocp.lip_problem.LipProblem` (its ``lip`` MJCF, its COP,
friction and actuator constraints) gets a second, massless foot of the same sole: it can be placed
``step_length`` ahead of the stance ankle after a swing of at least ``min_swing_time``, and from
then on the COP may lie anywhere in the convex hull of both soles. Kinds as
:mod:`bobgym.labelers.ocp.stepping`: ``ss`` (the LIP's own BoB), ``ds`` (both feet down from the
start) and ``cb1`` (touch-down at :data:`~bobgym.labelers.ocp.stepping.TOUCHDOWN` of a free
horizon, then rest). With ``max_step_length`` the step length is free in [0, max] instead of set
(Koolen et al. 2012's bounded step). The massless leg has no swing dynamics, so the paper's SUB is
unbounded for this model (:func:`bobgym.labelers.analysis.capture.sub`).

Coordinates: ``[x, T, sl]``: the COM, the horizon and the step length (both held constant).
Parameters ``par = [x, y, lean_sign, 0, 0, step_length]`` as the stepping problems'.
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.model.contact import flat_limits
from bobgym.labelers.ocp.lip_problem import LipProblem
from bobgym.labelers.ocp.stepping import HORIZON, MAX_HORIZON, MIN_SWING_TIME, TOUCHDOWN
from bobgym.labelers.ocp.transcription import BobProblem, Constraints

LIP_KINDS = ("ss", "ds", "cb1")


class LipStepProblem(BobProblem):
    """A stepping problem (``kind`` in :data:`LIP_KINDS`) of the footed LIP."""

    horizon = 1.0
    n_par = 6
    nv = 3
    i_T = 1

    def __init__(
        self,
        model: mujoco.MjModel,
        kind: str,
        min_swing_time: float = MIN_SWING_TIME,
        max_step_length: float | None = None,
        max_horizon: float = MAX_HORIZON,
        fixed_horizon: float = HORIZON,
    ) -> None:
        if kind not in LIP_KINDS:
            raise ValueError(
                f"unknown LIP stepping problem {kind!r}; choose {', '.join(LIP_KINDS)}"
            )
        if not 0 < min_swing_time < TOUCHDOWN * max_horizon:
            raise ValueError(
                f"need 0 < min_swing_time < {TOUCHDOWN * max_horizon} s, got {min_swing_time}"
            )
        if max_step_length is not None and not max_step_length > 0:
            raise ValueError(f"max_step_length must be positive, got {max_step_length}")
        self.model, self.kind = model, kind
        self.lip = LipProblem(model)
        self.min_swing_time, self.max_horizon = min_swing_time, max_horizon
        self.fixed_horizon, self.max_step_length = fixed_horizon, max_step_length

    @property
    def coordinate_names(self) -> list[str]:
        return ["lip_x", "T", "sl"]

    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, shape: ca.SX | float = 0.0) -> Constraints:
        single = {"ss": 1.0, "ds": 0.0, "cb1": shape}[self.kind]
        T = q[1]
        lip = self.lip
        fx, fy, p = lip._cop(q[:1], qd[:1] / T, qdd[:1] / T**2)
        lo, hi = flat_limits(lip.foot)
        c = Constraints()
        c.add("cop >= heel", p - lo, 0.0, np.inf, tol=1e-4)
        # the front edge: the stance toe, or the placed foot's toe once it is down
        c.add("cop <= toe", hi + (1 - single) * q[2] - p, 0.0, np.inf, tol=1e-4)
        scale = lip.mass * lip.g
        mu = lip.foot.mu
        c.add("friction+", (fx - mu * fy) / scale, -np.inf, 0.0, tol=1e-5)
        c.add("friction-", (fx + mu * fy) / scale, 0.0, np.inf, tol=1e-5)
        return c

    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        c = Constraints()
        c.add("initial com x", self.lip._comx(q[0]) - par[0], 0.0, 0.0, tol=1e-6)
        if self.max_step_length is None:
            c.add("step length", q[2] - par[5], 0.0, 0.0, tol=1e-6)
        if self.kind in ("ss", "ds"):
            c.add("horizon", q[1] - self.fixed_horizon, 0.0, 0.0, tol=1e-6)
        return c

    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        c = Constraints()
        c.add("final velocity", qd[0], 0.0, 0.0, tol=1e-5)
        c.add("final acceleration", qdd[0], 0.0, 0.0, tol=1e-4)
        return c

    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        return ca.vertcat(self.lip._comx(q[0]), self.lip.y0, qd[0] / q[1], 0.0)

    def constant_coordinates(self) -> list[int]:
        return [1, 2]

    def q_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        if self.kind in ("ss", "ds"):
            t_lo, t_hi = 0.5 * self.fixed_horizon, 2 * self.fixed_horizon
        else:
            t_lo, t_hi = self.min_swing_time / TOUCHDOWN, self.max_horizon
        # a set step length is fixed by the initial constraints; a bounded one is free in [0, max]
        sl_lo, sl_hi = (
            (-np.inf, np.inf) if self.max_step_length is None else (0, self.max_step_length)
        )
        return np.array([-np.inf, t_lo, sl_lo]), np.array([np.inf, t_hi, sl_hi])

    def parameters(self, x: float, step_length: float = 0.0) -> np.ndarray:
        return np.array([x, self.lip.y0, self.lean_sign(x), 0.0, 0.0, step_length])

    def guess(
        self, x: float, y: float, times: np.ndarray, par: np.ndarray | None = None
    ) -> np.ndarray:
        """The LIP's guess (an exponential approach to the stance foot), in normalised time."""
        par = self.parameters(x) if par is None else np.asarray(par, dtype=float)
        T = self.fixed_horizon if self.kind in ("ss", "ds") else 0.5 * self.max_horizon
        knots = self.lip.guess(x, y, np.asarray(times) * T).reshape(-1, 3)
        n = knots.shape[0]
        sl = par[5] if self.max_step_length is None else 0.5 * self.max_step_length
        qs = np.column_stack([knots[:, 0], np.full(n, T), np.full(n, sl)])
        vs = np.column_stack([knots[:, 1] * T, np.zeros(n), np.zeros(n)])
        acc = np.column_stack([knots[:, 2] * T**2, np.zeros(n), np.zeros(n)])
        return np.hstack([qs, vs, acc]).ravel()
