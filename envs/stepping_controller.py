"""Baseline stepping controller: whole-body inverse dynamics with an ankle (capture-point)
strategy, and one capture-point step when the ankles cannot hold the push.

The reference any trained agent of ``HumanStep-v0`` / ``DarwinStep-v0`` must beat. It reads only
the observation (and the model's fixed parameters):

- **State.** The full MuJoCo state is rebuilt from the observation: the hinge angles and rates,
  the pelvis pitch, and the root placed so that the stance ankle lies at x = 0 on its home height
  and is at rest.
- **Tasks.** Each control step asks for joint accelerations ``qacc`` (weighted least squares):
  the support feet do not move (high weight); the whole-body COM x follows the linear inverted
  pendulum ``xdd = omega^2 (x - p)`` with the COP ``p = xi + k_xi (xi - x_ref)`` clipped to the
  support (``xi = x + xd / omega`` the capture point, ``omega = sqrt(g / z_com)``); the pelvis
  pitch, the knees (bent ``knee_bend``: a leg lifted off a near-straight knee is at its singularity,
  where the lift asks huge knee accelerations that spin DARwIn's light legs past its servos'
  speed within one 10 ms control period), the torso and the arms are held by PD at home; a swing
  foot follows its trajectory (ankle x, z and a level sole).
- **Torques.** ``tau = M qacc + bias - J_c^T f`` (MuJoCo's mass matrix and bias forces, so
  gravity and the light links' couplings are compensated exactly), the contact wrenches ``f`` of
  the support feet balancing the floating root, split between two feet by a regularised least
  squares that keeps each foot's COP inside its sole; then clipped to the joints' strength.
- **Gains.** The PD gains are accelerations (``kp = w^2``, ``kd = 2 w``, critical damping), the
  mass matrix scales them to torques for each model; ``w = min(4 / T, 0.25 / dt)`` with ``T =
  sqrt(l / g)`` the leg's pendulum time and ``dt`` the control period (so the 100 Hz zero-order
  hold stays stable on DARwIn's light links).
- **Step.** When ``xi`` leaves the reachable COP range by a margin (or at once from a
  single-support start) the controller lifts the swing foot (the lifted one, else the rear one for
  a forward fall / the front one for a backward fall, the less loaded when side by side), moves its
  ankle along a smooth arc to ``xi`` plus a margin (at most ``max_step`` from the stance ankle;
  the target follows ``xi`` during the first 60 % of the swing), lowers it until it touches down,
  then balances in double support over both feet: both stay supports (a heel or toe lifting a few
  mm does not drop one, which would move the COP reference to the other foot and back) and the
  knees are held at their touch-down angles (not pulled back to ``knee_bend`` while the body comes
  down onto the new foot). It takes at most one step.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from bobgym.envs.stepping import LEG_JOINTS, ROOT, SIDES, FootIK
from bobgym.models import custom_numeric
from bobgym.models.posture import pitch_coefficients

BALANCE, SWING, DOUBLE = "balance", "swing", "double"
FOOT_WEIGHT = 30.0  # weight of the support feet's rows (m/s^2 of error) against the other tasks


class SteppingController:
    """A policy ``action = controller(obs)`` for the stepping envs (``bobgym.envs.stepping``).

    It keeps a little state (the phase of its one step): call :meth:`reset` (or build a new
    one) at the start of each episode; a call while the env's clock is back at 0 (just after a
    reset) also resets it. ``allow_step=False`` keeps it in the ankle strategy (no step).
    """

    def __init__(
        self,
        env,
        k_xi: float = 1.0,
        step_trigger: float = 0.01,
        step_margin: float = 0.08,
        max_step: float = 0.6,
        swing_time: float = 1.2,
        lift: float = 0.06,
        knee_bend: float = 0.5,
        allow_step: bool = True,
    ):
        env = env.unwrapped
        self.env = env
        m = self.model = env.model
        self.data = mujoco.MjData(m)
        self.ik = FootIK(m)
        self.slices = env.obs_slices
        self.k_xi = k_xi
        self.allow_step = allow_step
        self.hinge_qpos = np.array([m.joint(j).qposadr[0] for j in env.hinges])
        self.root_qpos = np.array([m.joint(j).qposadr[0] for j in ROOT])
        self.act_dof = m.jnt_dofadr[m.actuator_trnid[:, 0]].copy()
        self.pelvis_c = float(m.jnt_axis[m.joint("rooty").id][1])
        self.leg = {s: np.array([m.joint(f"{j}_{s}").dofadr[0] for j in LEG_JOINTS]) for s in SIDES}
        self.knee = {s: int(m.joint(f"knee_{s}").dofadr[0]) for s in SIDES}
        legs = {int(i) for s in SIDES for i in self.leg[s]}
        self.upper = [int(i) for i in self.act_dof if int(i) not in legs]  # torso, arms
        self.pelvis_row = pitch_coefficients(m, 1)
        self.foot_row = {s: pitch_coefficients(m, f"foot_{s}") for s in SIDES}
        home = mujoco.MjData(m)
        home.qpos[:] = env._home_qpos()
        mujoco.mj_forward(m, home)
        self.home_q = home.qpos.copy()
        self.leg_length = float(home.xpos[1, 2] - env.ankle_height)
        self.com_offset = float(env.home_com[0])  # home COM x ahead of the ankles
        self.mg = env.mass * env.gravity
        self.ankle_z = env.ankle_height
        hl = custom_numeric(m, "foot_hl")
        toe = custom_numeric(m, "foot_fl") - hl
        self.sole_edge = (-hl, toe)
        margin = 0.15 * (toe + hl)
        self.sole = (-hl + margin, toe - margin)  # the COP range asked of a foot, about its ankle
        self.foot_size = toe + hl
        self.t_scale = math.sqrt(self.leg_length / env.gravity)
        self.omega = min(4.0 / self.t_scale, 0.25 / env.dt)  # task bandwidth, rad/s
        self.kp, self.kd = self.omega**2, 2.0 * self.omega
        self.step_trigger = step_trigger * self.leg_length
        self.step_margin = step_margin * self.leg_length
        self.max_step = max_step * self.leg_length
        self.swing_time = swing_time * self.t_scale
        self.lift = lift * self.leg_length
        self.knee_bend = knee_bend
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))
        self._jcom = np.zeros((3, m.nv))
        self._mass = np.zeros((m.nv, m.nv))
        self.last = {}  # diagnostics of the last call
        self.reset()

    def reset(self) -> None:
        self.phase = BALANCE
        self.t = 0.0
        self.swing = None
        self.stance_foot = None
        self.t0 = 0.0
        self.start = None
        self.target_x = None
        self.knee_ref = dict.fromkeys(SIDES, self.knee_bend)

    # --- the state from the observation ---------------------------------------------------------
    def _rebuild(self, obs: np.ndarray) -> dict:
        m, d, s = self.model, self.data, self.slices
        stance = "r" if obs[s["stance"]][0] > 0 else "l"
        other = "l" if stance == "r" else "r"
        d.qpos[:] = 0.0
        d.qpos[self.hinge_qpos] = obs[s["qpos"]]
        d.qpos[self.root_qpos[2]] = obs[s["pitch"]][0] / self.pelvis_c
        mujoco.mj_kinematics(m, d)
        ankle = d.site_xpos[self.ik.ankle_site[stance]]
        d.qpos[self.root_qpos[0]] -= ankle[0]
        d.qpos[self.root_qpos[1]] += self.ankle_z - ankle[2]
        d.qvel[:] = 0.0
        d.qvel[self.hinge_qpos] = obs[s["qvel"]]
        d.qvel[self.root_qpos[2]] = obs[s["pitch_rate"]][0] / self.pelvis_c
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.ik.ankle_site[stance])
        lin = self.root_qpos[:2]
        a = self._jacp[[0, 2]][:, lin]
        rest = self._jacp[[0, 2]] @ d.qvel
        d.qvel[lin] = np.linalg.solve(a, -rest)
        mujoco.mj_forward(m, d)
        feet = {stance: np.zeros(2), other: obs[s["swing"]].copy()}
        contact = dict(zip(SIDES, obs[s["foot_contact"]] > 0.5))
        force = dict(zip(SIDES, obs[s["foot_force"]][::2]))
        return {"stance": stance, "feet": feet, "contact": contact, "force": force,
                "com": obs[s["com"]], "com_vel": obs[s["com_vel"]]}  # fmt: skip

    # --- whole-body inverse dynamics ------------------------------------------------------------
    def _foot_rows(self, side: str):
        """Rows (ankle x, ankle z, foot pitch) over qvel, their bias accelerations and the
        velocities of ``side``'s foot in the rebuilt state."""
        m, d = self.model, self.data
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.ik.ankle_site[side])
        rows = np.array([self._jacp[0], self._jacp[2], self.foot_row[side]])
        jdot = np.zeros((3, m.nv))
        mujoco.mj_jacDot(m, d, jdot, None, d.site_xpos[self.ik.ankle_site[side]],
                         m.site_bodyid[self.ik.ankle_site[side]])  # fmt: skip
        bias = np.array([jdot[0] @ d.qvel, jdot[2] @ d.qvel, 0.0])
        return rows, bias, rows @ d.qvel

    def _solve(self, supports: list[str], tasks: list[tuple[np.ndarray, float, float]]):
        """Joint torques (per actuator) for the support feet held still and the weighted tasks
        ``(row, desired acceleration, weight)``: one weighted least squares over the joint
        accelerations and the feet's contact wrenches (Fx, Fz, My at each ankle), with the root's
        equations of motion, no pulling foot and each COP inside its sole (active set)."""
        m, d = self.model, self.data
        nv, n = m.nv, len(supports)
        mujoco.mj_fullM(m, d, self._mass)
        foot = [self._foot_rows(side) for side in supports]
        jc = np.vstack([r for r, _, _ in foot]) if n else np.zeros((0, nv))
        root = self.root_qpos
        scale = 1.0 / self._mass[root, root]  # the root rows in accelerations
        big = 100.0
        rows, rhs = [], []

        def add(row_q, row_f, value, weight):
            rows.append(weight * np.concatenate([row_q, row_f]))
            rhs.append(weight * value)

        for k, dof in enumerate(root):  # M_r qacc + h_r = J_c,r^T f
            add(self._mass[dof], -jc[:, dof], -d.qfrc_bias[dof], big * scale[k])
        zero_f = np.zeros(3 * n)
        for r, bias, vel in foot:  # the support feet stay where they are
            for k in range(3):
                add(r[k], zero_f, -bias[k] - self.kd * vel[k], FOOT_WEIGHT)
        for row, acc, w in tasks:
            add(row, zero_f, acc, w)
        for k in range(nv):
            e = np.zeros(nv)
            e[k] = 1.0
            add(e, zero_f, 0.0, 1e-3)
        share = self.mg / max(n, 1)
        reg = 0.05 / self.env.mass
        for i in range(n):  # near an even split, no ankle moment
            for k, (value, unit) in enumerate(
                ((0.0, 1.0), (share, 1.0), (0.0, 1.0 / self.foot_size))
            ):
                e = np.zeros(3 * n)
                e[3 * i + k] = 1.0
                add(np.zeros(nv), e, value * unit, reg * unit)
        base_rows, base_rhs = list(rows), list(rhs)
        fixed: dict[int, str] = {}
        for _ in range(2 * n + 1):
            rows, rhs = list(base_rows), list(base_rhs)
            for i, kind in fixed.items():
                if kind == "off":  # a foot cannot pull: unloaded
                    for k in range(3):
                        e = np.zeros(3 * n)
                        e[3 * i + k] = 1.0
                        add(np.zeros(nv), e, 0.0, big / self.env.mass)
                else:  # the COP at the sole's edge c: My + z_a Fx + c Fz = 0
                    e = np.zeros(3 * n)
                    e[3 * i : 3 * i + 3] = [self.ankle_z, float(kind), 1.0]
                    add(np.zeros(nv), e, 0.0, big / self.env.mass)
            x = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
            qacc, f = x[:nv], x[nv:]
            changed = False
            for i in range(n):
                if fixed.get(i) == "off":
                    continue
                fx, fz, my = f[3 * i : 3 * i + 3]
                loaded = [j for j in range(n) if fixed.get(j) != "off"]
                if fz < 0 and len(loaded) > 1:  # a foot cannot pull; the last one stays
                    fixed[i] = "off"
                    changed = True
                    continue
                if i in fixed:
                    continue
                cop = -(my + self.ankle_z * fx) / fz if fz > 1e-9 else 0.0
                lo, hi = self.sole_edge[0] * 0.9, self.sole_edge[1] * 0.9
                if not lo <= cop <= hi:
                    fixed[i] = hi if cop > hi else lo
                    changed = True
            if not changed:
                break
        need = self._mass @ qacc + d.qfrc_bias
        tau = (need - jc.T @ f)[self.act_dof]
        return tau, f, qacc

    # --- the policy -----------------------------------------------------------------------------
    def torques(self, obs: np.ndarray) -> np.ndarray:
        """Joint torques (N m, per actuator) for an observation."""
        st = self._rebuild(obs)
        m, d = self.model, self.data
        x, z = st["com"]
        xd = st["com_vel"][0]
        omega = math.sqrt(self.env.gravity / max(z, 0.05))
        xi = x + xd / omega
        feet = st["feet"]
        if self.phase == BALANCE:
            self._maybe_step(st, xi)
        if self.phase == SWING:
            self._advance_swing(st, xi)
        if self.phase == SWING:
            supports = [self.stance_foot]
        elif self.phase == DOUBLE:
            supports = list(SIDES)
        else:
            supports = [s for s in SIDES if feet[s][1] < 0.2 * self.lift] or [st["stance"]]
        # COM x: the ankle strategy, the COP driven by the capture point
        xs = [feet[s][0] for s in supports]
        lo, hi = min(xs) + self.sole[0], max(xs) + self.sole[1]
        ref = float(np.clip(np.mean(xs) + self.com_offset, lo, hi))
        cop = float(np.clip(xi + self.k_xi * (xi - ref), lo, hi))
        mujoco.mj_jacSubtreeCom(m, d, self._jcom, 1)
        tasks = [(self._jcom[0].copy(), omega**2 * (x - cop), 3.0)]
        pitch, rate = self.pelvis_row @ d.qpos, self.pelvis_row @ d.qvel
        tasks.append((self.pelvis_row, -self.kp * pitch - self.kd * rate, 3.0))
        for dof in self.upper:
            row = np.zeros(m.nv)
            row[dof] = 1.0
            tasks.append((row, self._pd(dof, self.home_q[dof]), 1.0))
        for s in supports:
            row = np.zeros(m.nv)
            row[self.knee[s]] = 1.0
            tasks.append((row, self._pd(self.knee[s], self.knee_ref[s]), 0.3))
        if self.phase == SWING:
            tasks += self._swing_tasks(st)
        else:  # a lifted foot (e.g. a single-support start without a step) is put down flat
            for side in SIDES:
                if side not in supports:
                    tasks += self._put_down(side)
        tau, f, qacc = self._solve(supports, tasks)
        lo_t, hi_t = self.env.strength.limits(d.qpos, d.qvel)
        self.last = {"xi": xi, "cop": cop, "supports": supports, "wrench": f, "tau": tau,
                     "phase": self.phase, "saturated": (tau < lo_t) | (tau > hi_t)}  # fmt: skip
        return np.clip(tau, lo_t, hi_t)

    def _pd(self, dof: int, target: float) -> float:
        d = self.data
        return self.kp * (target - d.qpos[dof]) - self.kd * d.qvel[dof]

    def _other(self, side: str) -> str:
        return "l" if side == "r" else "r"

    def _maybe_step(self, st: dict, xi: float) -> None:
        feet, contact = st["feet"], st["contact"]
        lifted = [s for s in SIDES if not contact[s] and feet[s][1] >= 0.2 * self.lift]
        single = len(lifted) == 1 and self.t < 0.05  # a single-support start: step at once
        on = [s for s in SIDES if s not in lifted] or [st["stance"]]
        lo = min(feet[s][0] for s in on) + self.sole[0] - self.step_trigger
        hi = max(feet[s][0] for s in on) + self.sole[1] + self.step_trigger
        if not single and lo <= xi <= hi:
            return
        if not self.allow_step and not single:
            return
        if lifted:
            swing = lifted[0]
        elif abs(feet["r"][0] - feet["l"][0]) > 0.02 * self.leg_length:
            rear = min(SIDES, key=lambda s: feet[s][0])
            swing = rear if xi > hi else self._other(rear)
        else:
            swing = min(SIDES, key=lambda s: (st["force"][s], s != "r"))
        self.phase, self.swing, self.t0 = SWING, swing, self.t
        self.stance_foot = self._other(swing)
        self.start = feet[swing] - feet[self.stance_foot]
        self.target_x = self._target(xi - feet[self.stance_foot][0], self.start[0])

    def _target(self, xi_rel: float, current: float) -> float:
        if self.sole[0] <= xi_rel <= self.sole[1]:
            goal = current
        else:
            goal = xi_rel + math.copysign(self.step_margin, xi_rel)
        return float(np.clip(goal, -self.max_step, self.max_step))

    def _advance_swing(self, st: dict, xi: float) -> None:
        feet = st["feet"]
        stance = self.stance_foot
        s = (self.t - self.t0) / self.swing_time
        if s < 0.6:
            self.target_x = self._target(xi - feet[stance][0], self.start[0])
        rel = feet[self.swing] - feet[stance]
        if s > 0.5 and st["contact"][self.swing] and rel[1] < 0.2 * self.lift:
            self.phase = DOUBLE
            self.knee_ref = {side: float(self.data.qpos[self.knee[side]]) for side in SIDES}

    def _swing_point(self):
        """The swing ankle's target (x, z) relative to the stance ankle, and its velocity and
        acceleration along the arc."""
        T = self.swing_time
        tau = self.t - self.t0
        s = min(1.0, tau / T)
        sm, dsm, ddsm = s * s * (3 - 2 * s), 6 * s * (1 - s) / T, (6 - 12 * s) / T**2
        dx = self.target_x - self.start[0]
        x, xd, xdd = self.start[0] + dx * sm, dx * dsm, dx * ddsm
        z0 = self.start[1]
        z = (1 - sm) * z0 + self.lift * math.sin(math.pi * s)
        zd = -z0 * dsm + self.lift * math.pi / T * math.cos(math.pi * s)
        zdd = -z0 * ddsm - self.lift * (math.pi / T) ** 2 * math.sin(math.pi * s)
        if s >= 1.0:  # press down until it touches
            z, zd, zdd = -0.1 * self.lift * (tau - T) / T, -0.1 * self.lift / T, 0.0
            xd = xdd = 0.0
        return np.array([x, z]), np.array([xd, zd]), np.array([xdd, zdd])

    def _put_down(self, side: str) -> list:
        d = self.data
        rows, bias, vel = self._foot_rows(side)
        z = d.site_xpos[self.ik.ankle_site[side], 2] - self.ankle_z
        down = -0.5 * self.lift / self.swing_time  # m/s, a gentle descent
        acc_x = -self.kd * vel[0] - bias[0]
        acc_z = self.kd * (down - vel[1]) - bias[1]
        pitch = self.foot_row[side] @ d.qpos
        acc_pitch = -self.kp * pitch - self.kd * vel[2]
        del z
        return [(rows[0], acc_x, 3.0), (rows[1], acc_z, 3.0), (rows[2], acc_pitch, 3.0)]

    def _swing_tasks(self, st: dict) -> list:
        d = self.data
        rows, bias, vel = self._foot_rows(self.swing)
        pos = d.site_xpos[self.ik.ankle_site[self.swing]][[0, 2]]
        base = d.site_xpos[self.ik.ankle_site[self.stance_foot]][[0, 2]]
        p, v, a = self._swing_point()
        err = base + p - pos
        acc = a + self.kp * err + self.kd * (v - vel[:2]) - bias[:2]
        pitch = self.foot_row[self.swing] @ d.qpos
        acc_pitch = -self.kp * pitch - self.kd * vel[2]
        return [(rows[0], acc[0], 3.0), (rows[1], acc[1], 3.0), (rows[2], acc_pitch, 3.0)]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self.env._step_count == 0 and self.t > 0:  # the env was reset: a new episode
            self.reset()
        action = self.env.action_of(self.torques(obs)).astype(np.float32)
        self.t += self.env.dt
        return action
