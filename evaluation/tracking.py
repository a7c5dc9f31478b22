"""Tracking of a planned whole-body recovery in MuJoCo: rigid-contact inverse dynamics as a QP.

The controller works in the labeler's stance coordinates ``r``
(:class:`~bobgym.labelers.model.stance.StanceModel`: the joint angles, and theta1 for the rocking
segmented foot). Every physics step it
projects MuJoCo's state onto them, asks for the acceleration

    rdd_want = rdd*(t) + w^2 (r*(t) - r) + 2 w (rd*(t) - rd)          (critically damped PD)

and takes the nearest ``rdd`` (in the stance-space mass metric) whose rigid-contact ground
reaction keeps the COP ``COP_MARGIN`` inside its limits, the normal force above ``FZ_MIN`` m g and
the friction within ``FRICTION_USE`` of the cone, with every joint torque within its strength at
the current angle and speed (the problem's torque model, :mod:`bobgym.models.strength`; the
segmented foot's toe presses the ground only while on it and lifts no more than its own weight,
:meth:`StanceTracker.torque_limits`). The reaction, COP and torques are the BoB problem's own
Newton-Euler expressions (affine in ``rdd``: exact constraints, linearised only through the
segmented foot's COP-on-toe blend), so the controller asks MuJoCo for nothing that the labeler's
model would not allow. COP limits are soft (a slack at a high price) so that a state already past
them still gets the closest torques. The joint torques of that ``rdd`` are the controls.
"""

from __future__ import annotations

import casadi as ca
import mujoco
import numpy as np

from bobgym.labelers.model.contact import cop_limit_surfaces, flat_limits
from bobgym.labelers.model.stance import ROOT
from bobgym.labelers.ocp.compiled import compiled

BANDWIDTH = 10.0  # rad/s, natural frequency of the PD on the stance coordinates
COP_MARGIN = 0.005  # m the COP is kept inside its limits
FZ_MIN = 0.05  # fraction of m g: the normal force floor
FRICTION_USE = 0.97  # fraction of the friction cone used
SLACK_PRICE = 1e6  # weight of a COP-limit violation (per m^2, in the metric's units)


class StanceTracker:
    """Tracks a stance-coordinate reference ``(t, r, rd, rdd)`` on a MuJoCo whole-body model."""

    def __init__(self, problem, model: mujoco.MjModel) -> None:
        """``problem``: the BoB's whole-body problem (its stance coordinates and dynamics)."""
        self.problem, self.model = problem, model
        st = problem.stance
        n = st.nr
        self.n = n
        r, rd, rdd, push = st.r, st.rd, st.rdd, st.push
        o = problem.quantities(r=r, rd=rd, rdd=rdd, push=push)
        self.actuated = [int(model.jnt_dofadr[model.actuator_trnid[a, 0]]) for a in range(model.nu)]
        self.gear = model.actuator_gear[:, 0].copy()
        if problem.segmented:
            theta1 = r[problem.index("theta1")]
            lo, hi = cop_limit_surfaces(theta1, o["t2"], problem.foot, problem.profile)
        else:
            lo, hi = flat_limits(problem.foot)
        # fz, fx, moment (px fz) and the actuated torques: affine in rdd
        lin = ca.vertcat(o["fy"], o["fx"], o["px"] * o["fy"], o["tau"][self.actuated])
        dq_dr = ca.jacobian(st.qd, rd)  # MuJoCo velocities per unit stance rate
        fn = ca.Function(
            "tracking",
            [r, rd, rdd, push],
            [lin, ca.jacobian(lin, rdd), ca.vertcat(lo, hi), dq_dr],
        )
        self._fn = compiled(fn)
        self._mass = np.zeros((model.nv, model.nv))
        self.mg = problem.mg
        self._qp = ca.conic(
            "tracking_qp",
            "qrqp",  # CasADi's own active-set QP solver: dense, small, silent
            {"h": ca.Sparsity.dense(n + 2, n + 2), "a": ca.Sparsity.dense(5 + model.nu, n + 2)},
            {
                "print_iter": False,
                "print_header": False,
                "print_info": False,
                "error_on_fail": False,
            },  # fmt: skip
        )
        self._rocking = problem.segmented  # theta1 is r[0]
        self._joint_qpos = [int(model.jnt_qposadr[model.dof_jntid[d]]) for d in st.joint_dofs]
        self._foot_pitch = int(model.joint(ROOT[2]).dofadr[0])
        #: the segmented foot's toe actuator, its geoms, and the most torque that moves the toe
        #: off the ground: the one that holds the toe link up against its own weight
        self._toe, self._toe_hold, self._toe_geoms = None, 0.0, np.empty(0, dtype=int)
        if problem.segmented:
            toe, body = model.joint("toe"), model.body("toe")
            self._toe = self.actuated.index(int(toe.dofadr[0]))
            arm = np.linalg.norm((body.ipos - toe.pos)[[0, 2]])
            self._toe_hold = float(body.mass[0] * -model.opt.gravity[2] * arm)
            self._toe_geoms = np.arange(body.geomadr[0], body.geomadr[0] + body.geomnum[0])
        self._ankle = [model.joint(int(model.dof_jntid[d])).name for d in st.joint_dofs].index(
            "ankle"
        )

    def fold(self, r: np.ndarray, rd: np.ndarray) -> tuple[float, float]:
        """The part of a planned foot angle theta1 (and its rate) inside the problem's flat band
        (its contact profile's: the paper's heel-pad deformation, the env's soft-contact
        penetration), which MuJoCo's rigid foot shows as the ankle angle instead (the shank keeps
        its world angle); zero for the flat foot."""
        if not self._rocking:
            return 0.0, 0.0
        lo, hi = self.problem.profile.foot_flat
        return float(np.clip(r[0], lo, hi)), float(rd[0]) if lo < r[0] < hi else 0.0

    def state(
        self, data: mujoco.MjData, ref: tuple[np.ndarray, ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's state projected onto the stance coordinates ``(r, rd)`` of the reference."""
        r = data.qpos[self._joint_qpos].copy()
        rd = data.qvel[self._joint_qpos].copy()
        p, pd = data.qpos[self._foot_pitch], data.qvel[self._foot_pitch]
        if not self._rocking:  # the flat foot's soft-contact wobble is folded into the
            r[self._ankle] -= p  # ankle (the shank's world angle is what the rigid model's
            rd[self._ankle] -= pd  # ankle angle means)
            return r, rd
        f, fd = self.fold(ref[0], ref[1])
        a = self._ankle + 1
        r, rd = np.insert(r, 0, -p + f), np.insert(rd, 0, -pd + fd)  # theta1 = -MuJoCo pitch
        r[a] -= f
        rd[a] -= fd
        return r, rd

    def mujoco_state(self, r: np.ndarray, rd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo ``(qpos, qvel)`` of a planned stance state (the inverse of :meth:`state`)."""
        r, rd = np.array(r, dtype=float), np.array(rd, dtype=float)
        if self._rocking:
            f, fd = self.fold(r, rd)
            a = self._ankle + 1
            r[0], r[a], rd[0], rd[a] = r[0] - f, r[a] + f, rd[0] - fd, rd[a] + fd
        qpos, qvel, _ = self.problem.stance.full(r, rd)
        return qpos, qvel

    def torque_limits(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """The joint torques' range at the current angles and speeds (the problem's torque
        model), except the segmented foot's toe: it may press the ground (the COP on the toe),
        but only while it touches the ground, and it lifts no more than its own weight. Inside
        the rigid model's COP-on-toe blend a share of the reaction acts on the toe behind its
        joint, where balancing it asks for a lifting torque; MuJoCo's unloaded toe link flicks
        up under it and the next steps amplify the flick. Off the ground, a pressing torque
        bends the toe past its joint limit, under the foot (``docs/training.md``)."""
        lo, hi = self.problem.strength.limits(data.qpos, data.qvel)
        if self._toe is not None:
            hi = hi.copy()
            hi[self._toe] = min(hi[self._toe], self._toe_hold)
            if not self._toe_touches(data):
                lo = lo.copy()
                lo[self._toe] = max(lo[self._toe], -self._toe_hold)
        return lo, hi

    def _toe_touches(self, data: mujoco.MjData) -> bool:
        return bool(np.isin(data.contact.geom, self._toe_geoms).any())

    def control(
        self,
        data: mujoco.MjData,
        ref: tuple[np.ndarray, np.ndarray, np.ndarray],
        push: float = 0.0,
    ):
        """Actuator controls for the reference sample ``ref = (r*, rd*, rdd*)`` while a known
        horizontal force ``push`` (N) acts on the problem's push body."""
        r, rd = self.state(data, ref)
        r_ref, rd_ref, rdd_ref = ref
        w = BANDWIDTH
        want = rdd_ref + w**2 * (r_ref - r) + 2 * w * (rd_ref - rd)
        lin, jac, limits, dq_dr = (np.array(v) for v in self._fn(r, rd, rdd_ref, push))
        lin = lin.ravel() - jac @ rdd_ref  # the affine pieces at rdd = 0
        lo, hi = limits.ravel()
        tau_lo, tau_hi = self.torque_limits(data)
        mujoco.mj_fullM(self.model, data, self._mass)
        metric = dq_dr.T @ self._mass @ dq_dr  # stance-space mass matrix
        n = self.n
        h = np.zeros((n + 2, n + 2))
        h[:n, :n] = 2 * metric
        h[n:, n:] = 2 * SLACK_PRICE * self.mg * np.eye(2)
        g = np.zeros(n + 2)
        g[:n] = -2 * metric @ want
        fz, fx, mom, tau = lin[0], lin[1], lin[2], lin[3:]
        jz, jx, jm, jt = jac[0], jac[1], jac[2], jac[3:]
        mu = FRICTION_USE * self.problem.foot.mu
        lo_c, hi_c = lo + COP_MARGIN, hi - COP_MARGIN
        # rows: normal-force floor, friction both ways, COP >= lo (slack 1), COP <= hi (slack 2),
        # then the torque ranges; every contact row is ``a x >= lba``
        a = np.zeros((5 + self.model.nu, n + 2))
        a[:5, :n] = [jz, mu * jz - jx, mu * jz + jx, jm - lo_c * jz, hi_c * jz - jm]
        a[3, n], a[4, n + 1] = 1.0, 1.0
        a[5:, :n] = jt
        lba = np.concatenate([
            [FZ_MIN * self.mg - fz, fx - mu * fz, -fx - mu * fz, lo_c * fz - mom, mom - hi_c * fz],
            tau_lo - tau,
        ])  # fmt: skip
        uba = np.concatenate([np.full(5, np.inf), tau_hi - tau])
        lbx = np.concatenate([np.full(n, -np.inf), np.zeros(2)])
        sol = self._qp(h=h, g=g, a=a, lba=lba, uba=uba, lbx=lbx, ubx=np.full(n + 2, np.inf))
        rdd = np.array(sol["x"]).ravel()[:n]
        self.rdd = rdd  # the chosen stance acceleration (for diagnostics)
        torque = np.clip(tau + jt @ rdd, tau_lo, tau_hi)
        return torque / self.gear
