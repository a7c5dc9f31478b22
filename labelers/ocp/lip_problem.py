"""The footed LIP as a :class:`~bobgym.labelers.ocp.transcription.BobProblem` (same NLP code path).

Everything comes from the ``lip`` MJCF: the mass slides on ``lip_x`` at the ``com`` body height
y0; the ``ankle`` actuator (gear 1/y0) is the only control, so the ankle torque is
``tau = F / gear`` with ``F`` the inverse-dynamics force on ``lip_x``, and the COP is
``p = x - tau / (m g)`` (Eq. 10). Constraints: COP within the foot (mode 1, [-hl, fl - hl]),
the actuator range (which equals the friction limit mu m g y0 in the MJCF) and, independently,
the friction cone ``|Fx| <= mu Fy`` with ``Fy = m g`` (Eq. 6). Rest: zero velocity and
acceleration at T with the COM anywhere over the foot (the paper's LIP rest condition).
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.analysis.lip import lip_params_from_model
from bobgym.labelers.model.contact import FootParams, flat_limits
from bobgym.labelers.model.dynamics import RigidBodyModel, actuated_limits
from bobgym.labelers.ocp.transcription import BobProblem, Constraints


class LipProblem(BobProblem):
    """One-DOF (``lip_x``) BoB problem of the footed LIP; the foot is fixed flat (mode 1)."""

    nv = 1

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.params = lip_params_from_model(model)
        self.foot = FootParams.from_model(model)
        rb = RigidBodyModel(model)
        self.dof = int(model.joint("lip_x").dofadr[0])
        com_body = model.body("com").id
        self.mass = float(model.body_subtreemass[com_body])
        self.y0 = self.params.y0
        self.g = self.params.g
        act = model.actuator("ankle").id
        self.gear = float(model.actuator_gear[act, 0])
        self.tau_lim = actuated_limits(model)[self.dof]
        # inverse dynamics of the full model with the foot at rest at home: F(x, xd, xdd)
        x, xd, xdd = ca.SX.sym("x"), ca.SX.sym("xd"), ca.SX.sym("xdd")
        qv = ca.SX.zeros(model.nv)
        qv[self.dof] = x
        vv = ca.SX.zeros(model.nv)
        vv[self.dof] = xd
        av = ca.SX.zeros(model.nv)
        av[self.dof] = xdd
        force = ca.substitute(
            rb.required_force[self.dof], ca.vertcat(rb.q, rb.qd, rb.qdd), ca.vertcat(qv, vv, av)
        )
        com_x = ca.substitute(rb.bodies[com_body].com[0], rb.q, qv)
        self._force = ca.Function("F", [x, xd, xdd], [force])
        self._comx = ca.Function("cx", [x], [com_x])

    def _cop(
        self, q: ca.SX, qd: ca.SX, qdd: ca.SX, push: ca.SX | float = 0.0
    ) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Ground force ``(fx, fy)`` and COP; a ``push`` (N) on the mass takes part of the
        inverse-dynamics force off the ankle."""
        fx = self._force(q[0], qd[0], qdd[0]) - push
        tau = fx / self.gear
        fy = self.mass * self.g
        return fx, fy, self._comx(q[0]) - tau / fy

    def path(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, shape: ca.SX | float = 0.0) -> Constraints:
        return self.stance_constraints(q, qd, qdd, 0.0)

    def stance_constraints(
        self, q: ca.SX, qd: ca.SX, qdd: ca.SX, push: ca.SX | float
    ) -> Constraints:
        """The path constraints with a horizontal force ``push`` (N) on the mass."""
        c = Constraints()
        fx, fy, p = self._cop(q, qd, qdd, push)
        lo, hi = flat_limits(self.foot)
        c.add("cop", p, lo, hi, tol=1e-4)
        scale = self.mass * self.g
        # actuated_limits gives generalized-force limits on lip_x (ctrlrange x gear)
        c.add(
            "ankle actuator", fx / scale, self.tau_lim[0] / scale, self.tau_lim[1] / scale, tol=1e-5
        )
        mu = self.foot.mu
        c.add("friction+", (fx - mu * fy) / scale, -np.inf, 0.0, tol=1e-5)
        c.add("friction-", (fx + mu * fy) / scale, 0.0, np.inf, tol=1e-5)
        return c

    def initial(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        c = Constraints()
        c.add("initial com x", self._comx(q[0]) - par[0], 0.0, 0.0, tol=1e-6)
        return c

    def final(self, q: ca.SX, qd: ca.SX, qdd: ca.SX, par: ca.SX) -> Constraints:
        c = Constraints()
        for name, expr, lb, ub, tol in self.rest(q, qd, qdd):
            c.add(name, expr, lb, ub, tol)
        return c

    def rest(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> list[tuple]:
        """Rest at the end: ``(name, expr, lb, ub, tol)`` rows (the COM anywhere over the foot,
        which the COP limits then impose)."""
        return [
            ("final velocity", qd[0], 0.0, 0.0, 1e-5),
            ("final acceleration", qdd[0], 0.0, 0.0, 1e-4),
        ]

    def com_state(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        return ca.vertcat(self._comx(q[0]), self.y0, qd[0], 0.0)

    def q_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([-np.inf]), np.array([np.inf])

    def guess(self, x: float, y: float, times: np.ndarray) -> np.ndarray:
        """Exponential approach from x to the nearest foot point, at LIP speed."""
        t = np.asarray(times)
        lo, hi = flat_limits(self.foot)
        target = float(np.clip(x, lo, hi))
        w = self.params.omega
        xs = target + (x - target) * np.exp(-w * t)
        vs = -w * (x - target) * np.exp(-w * t)
        acc = w**2 * (x - target) * np.exp(-w * t)
        return np.column_stack([xs, vs, acc]).ravel()
