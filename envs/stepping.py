"""Stepping push-recovery environments: a human and the DARwIn-OP humanoid, two legs each.

The model starts in double support (DS) or single support (SS, one foot lifted) and is pushed;
it may recover in place or by one step (Mummolo et al.'s steppability setting: SS, DS and the step
between them). One base class does the work; the public classes only pick the model.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from bobgym.envs.base import BobgymEnv, PushSchedule, validate_action
from bobgym.models import model_path
from bobgym.models.posture import pitch_coefficients
from bobgym.models.stance import STEP_FALL_FRACTION
from bobgym.models.strength import Strength, check_torque_model, default_torque_model

SIDES = ("r", "l")
LEG_JOINTS = ("hip", "knee", "ankle")
ROOT = ("rootx", "rootz", "rooty")
SUPPORTS = ("ds", "ss_r", "ss_l")
CONTACT_FRACTION = 0.01  # a foot is on the ground when its normal force exceeds this x m g
STEP_FRACTION = 0.25  # a touch-down counts as a step this many foot lengths from the lift-off
STANCE_SWITCH_FRACTION = 0.25  # in DS the stance is the rear foot once this many fl behind
SWING_GUESS = (0.3, 0.6, -0.3)  # rad: hip, knee, ankle (foot level) where a lifted leg's IK starts
POLISH = 20  # IK iterations on the feet alone, after the posture ones
IK_TOL = 1e-6  # m, rad: the feet are placed to this accuracy or the reset option is refused

_DOC = """
    ## Action space
    ``Box(-1, 1, ({nu},))``: one normalised torque per actuator ({actuators}). An action ``a``
    gives the torque ``a * hi`` for ``a >= 0`` and ``a * |lo|`` for ``a < 0``, ``[lo, hi]`` the
    actuator's ``ctrlrange``, so 0 is no torque (``env.torque(a)``, inverse ``env.action_of``).
    Each step that torque is clipped to the joint's strength at its angle and speed
    (``bobgym.models.strength.Strength`` with the model's default torque model, or
    ``torque_model``); ``info["torque"]`` holds the torques applied. An action with NaN or inf,
    or of the wrong shape, raises a one-line ValueError.

    ## Observation space
    ``Box(-inf, inf, ({nobs},), float64)``, in this order (``env.obs_slices`` names the slices).
    The *stance* foot is the one on the ground in SS; in DS the rear one (it changes once the
    other foot is {switch} foot lengths behind); in flight the last stance foot. The other foot
    is the *swing* foot (in DS the front one, as in the paper).

    | slice | entries | meaning | unit |
    |---|---|---|---|
    | ``qpos`` | {nh} | hinge angles in MJCF order: {hinges} | rad |
    | ``qvel`` | {nh} | hinge angular velocities, same order | rad/s |
    | ``pitch`` | 2 | world pitch of the pelvis (``rooty``) and of the ``trunk``, + forward | rad |
    | ``pitch_rate`` | 2 | their rates | rad/s |
    | ``com`` | 2 | whole-body COM (x, z) relative to the stance ankle (``ankle_*`` site) | m |
    | ``com_vel`` | 2 | COM velocity (x, z) in the world | m/s |
    | ``foot_force`` | 4 | ground force on the right foot (normal, tangential x), the left | N |
    | ``foot_contact`` | 2 | right, left foot on the ground (1.0, normal force > {cf} m g) | - |
    | ``swing`` | 2 | swing ankle (x, z) relative to the stance ankle | m |
    | ``stance`` | 1 | +1: the stance foot is the right one, -1: the left | - |

    Foot forces are MuJoCo's contact forces (``mj_contactForce``) between the floor and each
    foot's geoms, summed per foot, in the world frame.

    ## Rewards
    ``healthy_reward`` per step minus ``ctrl_cost_weight * |a|^2`` (``info``: ``reward_healthy``,
    ``reward_ctrl``).

    ## Starting state
    Reset option ``support``: ``"ds"`` (default) or ``"ss_r"`` / ``"ss_l"`` (standing on the right /
    left leg). The stance foot lies flat at its home height with its ankle at x = 0.
    - DS: ``step_length`` (m, >= 0, default 0) puts the front foot's ankle that far ahead, flat on
      the floor; ``lead`` (``"r"`` default, or ``"l"``) says which foot is in front. A small IK
      sets the legs with the pelvis upright and halfway between the ankles.
    - SS: ``swing`` = ``(dx, dz)`` (m, default {swing}) places the lifted foot's ankle at that
      offset from the stance ankle, the foot level (dz > 0); the IK keeps the pelvis upright and
      the COM over the stance ankle.
    - ``joints`` (``{{"shoulder_r": 0.3}}``, rad, clipped to the range) sets hinge angles first; the
      IK then moves only the root and the leg joints not named there. ``qvel``
      (``{{"hip_r": 1.0}}``, rad/s) sets hinge velocities. The root (rootx, rootz, rooty) is
      placed by the reset and cannot be named. Hinge velocities get uniform noise of
      ``reset_noise_scale`` rad/s.
    A bad option (unknown value, out of the legs' reach) raises a one-line ValueError naming it.

    ## Episode end
    *terminated* on a fall: a floor contact of any geom but the feet's, or the COM below
    ``{fall}`` x its home height ({fall_m} m here); or on a **second step**:
    ``info["reason"] = "second step"``, so episodes test recovery with at most one step.
    Stepping is allowed: a foot may leave and touch the ground; a *step* is a touch-down of a
    lifted foot more than {stepf} foot lengths from where it lifted off (a foot lifted at the
    reset: anywhere). *truncated* by the time limit (``max_episode_steps``).
    ``info["reason"]`` (also ``info["termination"]``) names the cause, None while it goes on.

    ## Success
    ``info["success"]`` turns True once the body is at upright rest after the episode's last push
    has ended, with at most one step taken: COM speed below ``rest_com_speed`` m/s and every
    hinge slower than ``rest_joint_speed`` rad/s for ``rest_duration`` s, both feet flat (heel and
    toe contacts loaded). It stays True unless the episode then terminates.
    ``info`` also reports ``support`` (``"ds"``, ``"ss_r"``, ``"ss_l"``, ``"flight"``), ``steps``,
    ``stance``, ``swing_foot`` (the swing ankle's world x, z), ``com`` (world), ``com_vel``,
    ``foot_force``, ``foot_contact``, ``feet_flat``, ``at_rest``, ``time`` and ``torque``.

    ## Pushes
    A horizontal force pulse on ``push_body`` (default the ``trunk``) at its COM: reset option
    ``{{"push": {{"magnitude": N, "direction": +-1, "duration": s, "onset": s}}}}`` (or a
    ``ForcePulse``, or a list), which turns the random push off for that episode. With
    ``random_pushes`` (default on) each episode has one pulse, drawn from ``self.np_random``:
    magnitude in ``push_magnitude_range`` (default {push} N), duration in
    ``push_duration_range`` (0.05, 0.15) s, random direction, onset in ``push_onset_range``
    (0.2, 1.0) s. ``info``: ``push_force`` (N) and ``push_active``.

    ## Arguments
    ``xml_file``, ``frame_skip`` (5: {hz:g} Hz control), ``torque_model``, ``reset_noise_scale``
    (0.01), ``healthy_reward`` (1), ``ctrl_cost_weight`` (1e-3), ``rest_com_speed`` (0.02),
    ``rest_joint_speed`` ({rest_joint}), ``rest_duration`` (0.3), ``random_pushes``, ``push_body``,
    ``push_magnitude_range``, ``push_duration_range``, ``push_onset_range``, ``render_mode``
    (``"human"``, ``"rgb_array"``: a side view tracking the COM), ``width``, ``height``,
    ``camera_name``, ``default_camera_config``.
"""


def _name_id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    return mujoco.mj_name2id(model, kind, name)


class FootIK:
    """A small damped least-squares IK over a planar model: the feet (ankle site x, z and level
    sole) exactly, then the pelvis pitch and a COM or pelvis x target, then closeness to the
    reference joint angles, each in the null space of the ones before."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.ankle_site = {s: model.site(f"ankle_{s}").id for s in SIDES}
        self.foot_pitch = {s: pitch_coefficients(model, f"foot_{s}") for s in SIDES}
        self.pelvis_pitch = pitch_coefficients(model, 1)
        self.rootx = int(model.joint("rootx").dofadr[0])
        hinge = model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE
        self.limited = model.jnt_limited.astype(bool) & hinge
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._jcom = np.zeros((3, model.nv))

    def _kinematics(self, data: mujoco.MjData) -> None:
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)

    def solve(
        self,
        data: mujoco.MjData,
        free: np.ndarray,
        feet: dict[str, tuple[float, float]],
        com_x: float | None = None,
        pelvis_x: float | None = None,
        reference: np.ndarray | None = None,
        iterations: int = 60,
    ) -> float:
        """Move ``data.qpos[free]`` (dof = qpos address: a planar model) so that each foot in
        ``feet`` has its ankle at ``(x, z)`` and its sole level; return the largest foot error."""
        m = self.model
        free = np.asarray(free)
        reference = np.zeros(m.nq) if reference is None else reference
        hinge_free = np.array([m.jnt_type[m.dof_jntid[i]] == 3 for i in free], dtype=float)
        lo = np.full(m.nq, -np.inf)
        hi = np.full(m.nq, np.inf)
        for j in np.flatnonzero(self.limited):
            lo[m.jnt_qposadr[j]], hi[m.jnt_qposadr[j]] = m.jnt_range[j]
        error = np.inf
        for k in range(iterations + POLISH):
            polish = k >= iterations  # the last iterations: the feet alone, the rest kept
            self._kinematics(data)
            rows, res = [], []
            for side, (x, z) in feet.items():
                mujoco.mj_jacSite(m, data, self._jacp, self._jacr, self.ankle_site[side])
                pos = data.site_xpos[self.ankle_site[side]]
                rows += [self._jacp[0].copy(), self._jacp[2].copy(), self.foot_pitch[side]]
                res += [pos[0] - x, pos[2] - z, self.foot_pitch[side] @ data.qpos]
            j1, r1 = np.array(rows)[:, free], np.array(res)
            error = float(np.abs(r1).max()) if len(r1) else 0.0
            rows2, res2 = [self.pelvis_pitch], [self.pelvis_pitch @ data.qpos]
            if com_x is not None:
                mujoco.mj_jacSubtreeCom(m, data, self._jcom, 1)
                rows2.append(self._jcom[0].copy())
                res2.append(data.subtree_com[1, 0] - com_x)
            if pelvis_x is not None:
                row = np.zeros(m.nv)
                row[self.rootx] = 1.0
                rows2.append(row)
                res2.append(data.xpos[1, 0] - pelvis_x)
            w = 0.03
            j2 = np.vstack([np.array(rows2)[:, free], w * np.diag(hinge_free)])
            r2 = np.concatenate([res2, w * hinge_free * (data.qpos[free] - reference[free])])
            q = data.qpos[free]
            active = np.ones(len(free), dtype=bool)  # dofs not held at a joint limit
            for _ in range(len(free)):
                cols = np.where(active, 1.0, 0.0)
                dq1, null = _damped_step(j1 * cols, -r1)
                dq = dq1 * cols
                if not polish:
                    dq2, _ = _damped_step(j2 @ null * cols, -r2 - j2 @ dq1)
                    dq = (dq1 + null @ dq2) * cols
                blocked = active & (((q <= lo[free]) & (dq < 0)) | ((q >= hi[free]) & (dq > 0)))
                if not blocked.any():
                    break
                active &= ~blocked
            scale = max(1.0, float(np.abs(dq).max()) / 0.2)
            data.qpos[free] = np.clip(data.qpos[free] + dq / scale, lo[free], hi[free])
            if polish and error < IK_TOL * 1e-3:
                break
        self._kinematics(data)
        return error if not feet else self.foot_error(data, feet)

    def foot_error(self, data: mujoco.MjData, feet: dict) -> float:
        err = 0.0
        for side, (x, z) in feet.items():
            pos = data.site_xpos[self.ankle_site[side]]
            pitch = float(self.foot_pitch[side] @ data.qpos)
            err = max(err, abs(pos[0] - x), abs(pos[2] - z), abs(pitch))
        return err


def _damped_step(jac: np.ndarray, err: np.ndarray, damping: float = 1e-6):
    """``(dq, N)``: the damped least-squares step and the null-space projector of ``jac``."""
    n = jac.shape[1]
    if jac.shape[0] == 0:
        return np.zeros(n), np.eye(n)
    pinv = jac.T @ np.linalg.inv(jac @ jac.T + damping * np.eye(jac.shape[0]))
    return pinv @ err, np.eye(n) - pinv @ jac


class SteppingEnv(BobgymEnv):
    """Base of the stepping push-recovery envs; subclasses set the model and its sizes."""

    MODEL = ""
    DEFAULT_PUSH_BODY = "trunk"
    DEFAULT_PUSH_MAGNITUDE = (50.0, 400.0)  # N, over 0.05 to 0.15 s
    DEFAULT_SWING = (0.0, 0.05)  # m: the lifted ankle's offset from the stance ankle
    REST_JOINT_SPEED = 0.2  # rad/s
    CAMERA_DISTANCE = 3.0  # m
    RESET_OPTIONS = ("support", "swing", "step_length", "lead", "joints", "qvel")

    def __init__(
        self,
        xml_file: str | None = None,
        frame_skip: int = 5,
        torque_model: str | None = None,
        reset_noise_scale: float = 0.01,
        healthy_reward: float = 1.0,
        ctrl_cost_weight: float = 1e-3,
        rest_com_speed: float = 0.02,
        rest_joint_speed: float | None = None,
        rest_duration: float = 0.3,
        random_pushes: bool = True,
        push_body: str | None = None,
        push_magnitude_range: tuple[float, float] | None = None,
        push_duration_range: tuple[float, float] = (0.05, 0.15),
        push_onset_range: tuple[float, float] = (0.2, 1.0),
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_name: str | None = None,
        default_camera_config: dict | None = None,
        **kwargs,
    ):
        EzPickle.__init__(
            self, xml_file=xml_file, frame_skip=frame_skip, torque_model=torque_model,
            reset_noise_scale=reset_noise_scale, healthy_reward=healthy_reward,
            ctrl_cost_weight=ctrl_cost_weight, rest_com_speed=rest_com_speed,
            rest_joint_speed=rest_joint_speed, rest_duration=rest_duration,
            random_pushes=random_pushes, push_body=push_body,
            push_magnitude_range=push_magnitude_range, push_duration_range=push_duration_range,
            push_onset_range=push_onset_range, render_mode=render_mode, width=width,
            height=height, camera_name=camera_name, default_camera_config=default_camera_config,
            **kwargs,
        )  # fmt: skip
        magnitude = (
            self.DEFAULT_PUSH_MAGNITUDE if push_magnitude_range is None else push_magnitude_range
        )
        self._init_pushes(
            random_pushes,
            PushSchedule(magnitude=magnitude, duration=push_duration_range, onset=push_onset_range),
        )
        checked = {"reset_noise_scale": reset_noise_scale, "rest_com_speed": rest_com_speed,
                   "rest_duration": rest_duration}  # fmt: skip
        for name, value in checked.items():
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        self._reset_noise_scale = float(reset_noise_scale)
        self._healthy_reward = float(healthy_reward)
        self._ctrl_cost_weight = float(ctrl_cost_weight)
        self._rest_com_speed = float(rest_com_speed)
        self._rest_joint_speed = float(
            self.REST_JOINT_SPEED if rest_joint_speed is None else rest_joint_speed
        )
        self._rest_duration = float(rest_duration)
        self._torque_model_arg = torque_model
        camera = {"distance": self.CAMERA_DISTANCE, "elevation": -5.0, "azimuth": 90.0,
                  "lookat": np.array([0.0, 0.0, 0.5 * self.CAMERA_DISTANCE / 3.0])}  # fmt: skip
        BobgymEnv.__init__(
            self,
            xml_file or str(model_path(self.MODEL)),
            frame_skip,
            observation_space=None,
            render_mode=render_mode,
            width=width,
            height=height,
            camera_name=camera_name,
            default_camera_config=default_camera_config or camera,
            **kwargs,
        )
        self._setup(push_body or self.DEFAULT_PUSH_BODY)
        nobs = 2 * len(self.hinges) + 17
        self.observation_space = spaces.Box(-np.inf, np.inf, (nobs,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (self.model.nu,), np.float32)

    # --- model bookkeeping ----------------------------------------------------------------------
    def _setup(self, push_body: str) -> None:
        m = self.model
        if m.nq != m.nv:
            raise ValueError("a stepping model must be planar (slides and hinges only)")
        if _name_id(m, mujoco.mjtObj.mjOBJ_BODY, push_body) < 0:
            raise ValueError(f"push_body {push_body!r} is not a body of {self.MODEL}")
        self._push_body = m.body(push_body).id
        self._floor = m.geom("floor").id
        self.hinges = [m.joint(j).name for j in range(m.njnt) if m.joint(j).name not in ROOT]
        self._hinge_qpos = np.array([m.joint(j).qposadr[0] for j in self.hinges])
        self._root_qpos = np.array([m.joint(j).qposadr[0] for j in ROOT])
        self._foot_body = {s: m.body(f"foot_{s}").id for s in SIDES}
        self._foot_of_geom = {
            g: s for s in SIDES for g in range(m.ngeom) if m.geom_bodyid[g] == self._foot_body[s]
        }
        self._sole = {s: (m.geom(f"heel_{s}").id, m.geom(f"toe_{s}").id) for s in SIDES}
        self._leg_qpos = {s: np.array([m.joint(f"{j}_{s}").qposadr[0] for j in LEG_JOINTS])
                          for s in SIDES}  # fmt: skip
        self.ik = FootIK(m)
        self._ankle_site = self.ik.ankle_site
        self.mass = float(m.body_subtreemass[1])
        self.gravity = float(-m.opt.gravity[2])
        self.foot_length = float(_numeric(m, "foot_fl"))
        self._contact_force = CONTACT_FRACTION * self.mass * self.gravity
        self._torque_lo = -m.actuator_ctrlrange[:, 0]
        self._torque_hi = m.actuator_ctrlrange[:, 1]
        torque_model = self._torque_model_arg or default_torque_model(m)
        self.strength = Strength(m, check_torque_model(torque_model))
        self._trunk_pitch = pitch_coefficients(m, "trunk")
        self._pelvis_pitch = pitch_coefficients(m, 1)
        home = mujoco.MjData(m)
        home.qpos[:] = self._home_qpos()
        mujoco.mj_forward(m, home)
        self.home_com = home.subtree_com[1, ::2].copy()
        self.ankle_height = float(home.site_xpos[self._ankle_site["r"], 2])
        self.fall_height = STEP_FALL_FRACTION * float(self.home_com[1])
        self._wrench = np.zeros(6)
        self._applied = np.zeros(m.nu)
        self.obs_slices = self._obs_slices()
        self._options = {"support": "ds", "swing": None, "step_length": 0.0, "lead": "r",
                         "joints": [], "qvel": []}  # fmt: skip
        self._step_count = 0

    def _home_qpos(self) -> np.ndarray:
        m = self.model
        if _name_id(m, mujoco.mjtObj.mjOBJ_KEY, "home") >= 0:
            return m.key("home").qpos.copy()
        return m.qpos0.copy()

    def _obs_slices(self) -> dict[str, slice]:
        sizes = {"qpos": len(self.hinges), "qvel": len(self.hinges), "pitch": 2,
                 "pitch_rate": 2, "com": 2, "com_vel": 2, "foot_force": 4, "foot_contact": 2,
                 "swing": 2, "stance": 1}  # fmt: skip
        out, start = {}, 0
        for name, size in sizes.items():
            out[name] = slice(start, start + size)
            start += size
        return out

    def torque(self, action: np.ndarray) -> np.ndarray:
        """Joint torques (N m) of a normalised action in [-1, 1]."""
        return np.where(action >= 0, action * self._torque_hi, action * self._torque_lo)

    def action_of(self, torque: np.ndarray) -> np.ndarray:
        """The normalised action (clipped to [-1, 1]) of joint torques ``torque`` (N m)."""
        return np.clip(
            np.where(torque >= 0, torque / self._torque_hi, torque / self._torque_lo), -1.0, 1.0
        )

    def torque_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)``: each actuator's torque range (N m) at the current state."""
        return self.strength.limits(self.data.qpos, self.data.qvel)

    # --- reset ----------------------------------------------------------------------------------
    def _read_options(self, options: dict) -> None:
        support = options.get("support", "ds")
        if support not in SUPPORTS:
            raise ValueError(f"reset option 'support' must be one of {SUPPORTS}, got {support!r}")
        out = {"support": support, "swing": None, "step_length": 0.0, "lead": "r"}
        if "swing" in options:
            if support == "ds":
                raise ValueError("reset option 'swing' needs support 'ss_r' or 'ss_l'")
            out["swing"] = _pair("swing", options["swing"])
            if out["swing"][1] <= 0:
                raise ValueError(f"reset option 'swing' needs dz > 0 m, got {options['swing']!r}")
        for name in ("step_length", "lead"):
            if name in options and support != "ds":
                raise ValueError(f"reset option {name!r} needs support 'ds', got {support!r}")
        if "step_length" in options:
            value = _number("step_length", options["step_length"])
            if value < 0:
                raise ValueError(f"reset option 'step_length' must be >= 0 m, got {value}")
            out["step_length"] = value
        if "lead" in options:
            if options["lead"] not in SIDES:
                raise ValueError(f"reset option 'lead' must be 'r' or 'l', got {options['lead']!r}")
            out["lead"] = options["lead"]
        out["joints"] = self._joint_option("joints", options.get("joints") or {}, clip=True)
        out["qvel"] = self._joint_option("qvel", options.get("qvel") or {}, clip=False)
        self._options = out

    def _joint_option(self, option: str, joints, clip: bool) -> list[tuple[int, float]]:
        m, out = self.model, []
        if not hasattr(joints, "items"):
            raise ValueError(f"reset option {option!r} must be a dict of joint: value")
        for name, value in joints.items():
            if name in ROOT:
                raise ValueError(
                    f"reset option {option!r}: {name!r} is the root, placed by the reset"
                )
            if _name_id(m, mujoco.mjtObj.mjOBJ_JOINT, name) < 0:
                raise ValueError(f"unknown joint {name!r} in reset option {option!r}")
            value = _number(f"{option}[{name!r}]", value)
            j = m.joint(name)
            if clip and m.jnt_limited[j.id]:
                value = float(np.clip(value, *j.range))
            out.append((int(j.qposadr[0]), value))
        return out

    def reset_model(self):
        m, d, opts = self.model, self.data, self._options
        d.qpos[:] = self._home_qpos()
        for address, value in opts["joints"]:
            d.qpos[address] = value
        fixed = {a for a, _ in opts["joints"]}
        legs = [a for s in SIDES for a in self._leg_qpos[s] if a not in fixed]
        free = np.array([*self._root_qpos, *legs])
        z = self.ankle_height
        support = opts["support"]
        if support == "ds":
            lead, step = opts["lead"], opts["step_length"]
            rear = "l" if lead == "r" else "r"
            feet = {rear: (0.0, z), lead: (step, z)}
            error = self.ik.solve(d, free, feet, pelvis_x=0.5 * step)
            names = "'step_length'" + (" and 'joints'" if fixed else "")
            stance, places = rear, {rear: 0.0, lead: step}
        else:
            stance = support[-1]
            other = "l" if stance == "r" else "r"
            dx, dz = opts["swing"] or self.DEFAULT_SWING
            feet = {stance: (0.0, z), other: (dx, z + dz)}
            for joint, angle in zip(LEG_JOINTS, SWING_GUESS):  # off the straight leg's singularity
                address = self._leg_qpos[other][LEG_JOINTS.index(joint)]
                if address not in fixed:
                    d.qpos[address] = angle
            error = self.ik.solve(d, free, feet, com_x=0.0)
            names = "'swing'" + (" and 'joints'" if fixed else "")
            places = {stance: 0.0, other: None}
        if error > IK_TOL:
            raise ValueError(
                f"reset option {names}: the feet cannot be placed as asked ({feet}; "
                f"off by {error:.2g} m or rad)"
            )
        d.qvel[:] = 0.0
        noise = self._reset_noise_scale
        d.qvel[self._hinge_qpos] = self.np_random.uniform(-noise, noise, len(self.hinges))
        for address, value in opts["qvel"]:
            d.qvel[address] = value
        mujoco.mj_forward(m, d)
        self._draw_random_pushes()
        self._step_count = 0
        self._applied = np.zeros(m.nu)
        self._stance = stance
        self._places = places
        self._on_ground = {s: places[s] is not None for s in SIDES}
        self._steps = 0
        self._still = 0
        self._success = False
        state = self.measure()
        self._support = support  # the feet just touch the floor: no contact force yet
        self._reset_state = state
        return self._obs(state)

    def _get_reset_info(self):
        return self._info(self._reset_state, {}, None, False)

    # --- simulation -----------------------------------------------------------------------------
    def step(self, action):
        action = validate_action(action, self.action_space.shape)
        clipped = np.clip(action, -1.0, 1.0)
        self._applied = self.strength.clip(self.torque(clipped), self.data.qpos, self.data.qvel)
        self._simulate(self._applied)
        state = self.measure()
        self._update_gait(state)
        reason = self.termination(state)
        at_rest = self._update_rest(state)
        if reason is not None:
            self._success = False
        terms = {
            "reward_healthy": self._healthy_reward,
            "reward_ctrl": -self._ctrl_cost_weight * float(clipped @ clipped),
        }
        info = self._info(state, terms, reason, at_rest)
        if self.render_mode == "human":
            self.render()
        return self._obs(state), sum(terms.values()), reason is not None, False, info

    def _simulate(self, torque: np.ndarray) -> None:
        self.data.ctrl[:] = torque
        dt = self.model.opt.timestep
        start = self._step_count
        t0, t1 = start * dt, (start + self.frame_skip) * dt
        if not any(p.onset < t1 and p.end > t0 for p in self._pulses):
            self.data.xfrc_applied[self._push_body, 0] = 0.0
            mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        else:
            for k in range(self.frame_skip):
                self.data.xfrc_applied[self._push_body, 0] = self.push_force((start + k) * dt)
                mujoco.mj_step(self.model, self.data)
        self._step_count += self.frame_skip
        self._extend_random_pushes(self._step_count * dt)
        mujoco.mj_forward(self.model, self.data)

    # --- measurements ---------------------------------------------------------------------------
    def measure(self) -> dict:
        """The state of the current ``data``: ``com`` and ``com_vel`` (world x, z),
        ``foot_force`` (per side: normal, tangential x; N), ``contact`` (per side: normal force
        above the contact threshold), ``flat`` (per side: heel and toe both loaded),
        ``other_contact`` (a non-foot geom touches the floor) and ``ankle`` (world x, z)."""
        m, d = self.model, self.data
        mujoco.mj_subtreeVel(m, d)
        force = {s: np.zeros(2) for s in SIDES}
        loaded = set()
        other = False
        contact = d.contact
        for i, (g0, g1) in enumerate(contact.geom.tolist()):
            if self._floor not in (g0, g1):
                continue
            geom = g1 if g0 == self._floor else g0
            side = self._foot_of_geom.get(geom)
            if side is None:
                other = True
                continue
            mujoco.mj_contactForce(m, d, i, self._wrench)
            f = contact.frame[i].reshape(3, 3).T @ self._wrench[:3]
            if g0 == geom:  # the force acts on geom[1]
                f = -f
            force[side] += (f[2], f[0])
            if f[2] > 0:
                loaded.add(geom)
        return {
            "com": d.subtree_com[1, ::2].copy(),
            "com_vel": d.subtree_linvel[1, ::2].copy(),
            "foot_force": force,
            "contact": {s: bool(force[s][0] > self._contact_force) for s in SIDES},
            "flat": {s: all(g in loaded for g in self._sole[s]) for s in SIDES},
            "other_contact": other,
            "ankle": {s: d.site_xpos[self._ankle_site[s], ::2].copy() for s in SIDES},
        }

    @staticmethod
    def _support_of(state: dict) -> str:
        right, left = state["contact"]["r"], state["contact"]["l"]
        return "ds" if right and left else "ss_r" if right else "ss_l" if left else "flight"

    def _update_gait(self, state: dict) -> None:
        """Support, stance foot and step count after a step."""
        for s in SIDES:
            on = state["contact"][s]
            x = float(state["ankle"][s][0])
            if on and not self._on_ground[s]:  # touch-down
                place = self._places[s]
                if place is None or abs(x - place) > STEP_FRACTION * self.foot_length:
                    self._steps += 1
                self._places[s] = x
            self._on_ground[s] = on
        self._support = self._support_of(state)
        if self._support in ("ss_r", "ss_l"):
            self._stance = self._support[-1]
        elif self._support == "ds":
            other = "l" if self._stance == "r" else "r"
            behind = state["ankle"][self._stance][0] - state["ankle"][other][0]
            if behind > STANCE_SWITCH_FRACTION * self.foot_length:
                self._stance = other

    def _update_rest(self, state: dict) -> bool:
        t = self._step_count * self.model.opt.timestep
        pushes_over = all(p.end <= t + 1e-9 for p in self._pulses)
        still = (
            pushes_over
            and self._steps <= 1
            and float(np.linalg.norm(state["com_vel"])) < self._rest_com_speed
            and float(np.abs(self.data.qvel[self._hinge_qpos]).max()) < self._rest_joint_speed
            and all(state["flat"].values())
        )
        self._still = self._still + 1 if still else 0
        at_rest = self._still * self.dt >= self._rest_duration - 1e-9
        self._success = self._success or at_rest
        return at_rest

    def termination(self, state: dict) -> str | None:
        """Why the episode ends in ``state`` (after the gait update): a fall or a second step."""
        if state["other_contact"]:
            return "fall: a body other than the feet touched the ground"
        if state["com"][1] < self.fall_height:
            return f"fall: COM below {self.fall_height:.3f} m"
        if self._steps >= 2:
            return "second step"
        return None

    def _obs(self, state: dict) -> np.ndarray:
        d = self.data
        stance = self._stance
        other = "l" if stance == "r" else "r"
        anchor = state["ankle"][stance]
        return np.concatenate(
            [
                d.qpos[self._hinge_qpos],
                d.qvel[self._hinge_qpos],
                [self._pelvis_pitch @ d.qpos, self._trunk_pitch @ d.qpos],
                [self._pelvis_pitch @ d.qvel, self._trunk_pitch @ d.qvel],
                state["com"] - anchor,
                state["com_vel"],
                state["foot_force"]["r"],
                state["foot_force"]["l"],
                [float(state["contact"]["r"]), float(state["contact"]["l"])],
                state["ankle"][other] - anchor,
                [1.0 if stance == "r" else -1.0],
            ]
        )

    def _info(self, state: dict, terms: dict, reason: str | None, at_rest: bool) -> dict:
        t = self._step_count * self.model.opt.timestep
        other = "l" if self._stance == "r" else "r"
        return {
            "time": t,
            "support": self._support,
            "stance": self._stance,
            "steps": self._steps,
            "swing_foot": state["ankle"][other].copy(),
            "com": state["com"],
            "com_vel": state["com_vel"],
            "foot_force": np.concatenate([state["foot_force"]["r"], state["foot_force"]["l"]]),
            "foot_contact": (state["contact"]["r"], state["contact"]["l"]),
            "feet_flat": (state["flat"]["r"], state["flat"]["l"]),
            "at_rest": at_rest,
            "success": self._success,
            "reason": reason,
            "termination": reason,
            "torque": self._applied.copy(),
            **self._push_info(self.push_force(t - self.model.opt.timestep)),
            **terms,
        }

    def render(self):
        """A side view whose free camera follows the COM (x, z)."""
        lookat = np.array([self.data.subtree_com[1, 0], 0.0, self.data.subtree_com[1, 2]])
        renderer = self.mujoco_renderer
        config = renderer.default_cam_config
        if config is not None and "lookat" in config:
            config["lookat"] = lookat
            if renderer.viewer is not None:
                renderer.viewer.cam.lookat[:] = lookat
        return super().render()


def _numeric(model: mujoco.MjModel, name: str) -> float:
    from bobgym.models import custom_numeric

    return custom_numeric(model, name)


def _number(name: str, value) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"reset option {name} must be a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"reset option {name} must be finite, got {value}")
    return value


def _pair(name: str, value) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"reset option {name!r} must be (dx, dz) in m, got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"reset option {name!r} must be finite, got {value!r}")
    return a, b


def _doc(cls: type[SteppingEnv]) -> str:
    try:
        m = mujoco.MjModel.from_xml_path(str(model_path(cls.MODEL)))
        hinges = [m.joint(j).name for j in range(m.njnt) if m.joint(j).name not in ROOT]
        actuators = ", ".join(m.actuator(i).name for i in range(m.nu))
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        fall_m = f"{STEP_FALL_FRACTION * d.subtree_com[1, 2]:.3f}"
        nu, hz = m.nu, 1.0 / (5 * m.opt.timestep)
    except Exception:  # the MJCF is not there yet: the doc without the model's numbers
        hinges, actuators, fall_m, nu, hz = ["(the model's hinges)"], "...", "?", "nu", 100.0
    lo, hi = cls.DEFAULT_PUSH_MAGNITUDE
    return _DOC.format(
        nu=nu, actuators=actuators, nobs=2 * len(hinges) + 17 if nu != "nu" else "2 nh + 17",
        nh=len(hinges), hinges=", ".join(hinges), switch=STANCE_SWITCH_FRACTION,
        cf=CONTACT_FRACTION, swing=cls.DEFAULT_SWING, fall=STEP_FALL_FRACTION, fall_m=fall_m,
        stepf=STEP_FRACTION, push=f"({lo:g}, {hi:g})", hz=hz, rest_joint=cls.REST_JOINT_SPEED,
    )  # fmt: skip


class HumanStepEnv(SteppingEnv):
    """The human subject (56.7 kg, two legs, arms, lumbar joint) recovering by at most one step.

    Default random push: 50 to 400 N on the trunk; the swing ankle of an SS start 5 cm up.
    """

    MODEL = "human_step"
    DEFAULT_PUSH_MAGNITUDE = (50.0, 400.0)
    DEFAULT_SWING = (0.0, 0.05)
    REST_JOINT_SPEED = 0.2
    CAMERA_DISTANCE = 3.0


class DarwinStepEnv(SteppingEnv):
    """The DARwIn-OP humanoid (about 3 kg, two legs, shoulders) recovering by at most one step.

    Default random push: 2 to 20 N on the trunk; the swing ankle of an SS start 1.5 cm up.
    """

    MODEL = "darwin"
    DEFAULT_PUSH_MAGNITUDE = (2.0, 20.0)
    DEFAULT_SWING = (0.0, 0.015)
    REST_JOINT_SPEED = 0.3
    CAMERA_DISTANCE = 1.0


for _cls in (HumanStepEnv, DarwinStepEnv):
    _cls.__doc__ += _doc(_cls)
