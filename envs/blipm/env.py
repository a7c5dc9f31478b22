"""Bipedal linear inverted pendulum model (bLIPM) environments (Parietti & Geyer).

The model (``models/mjcf/blipm.xml``) is a point mass on a horizontal slide joint at height y0
with two massless telescopic legs. MuJoCo integrates the slide and the swing-leg hinges; this
module adds what MuJoCo has no element for, each physics step:

* the leg forces on the mass, applied as ``qfrc_applied`` on the slide: single support
  ``F = m g x / y0`` (Eq. 1), double support with the vertical load shared linearly between the
  legs over the feasible range (Fig. 2), which sums to Eq. 3;
* the gait events exactly as the paper states them (Sec. II): touch-down of the swing leg when
  ``|phi - phi_ref| < 1 deg``, the leg reaches the ground within ``l_max``, the mass has passed
  upright over the stance foot and the swing foot lands in front of it in the direction of
  motion; lift-off of the hind leg when the commanded remaining double-support length ``D`` is
  used up (or the hind leg reaches ``l_max``); a fall when the stance leg reaches ``l_max``
  before touch-down.

The swing leg is a MuJoCo hinge with inertia J, a position actuator of gain k (force-limited at
the swing torque limit) and joint damping ``r = 2 J omega0 b`` (Eq. 2). Stance legs are
kinematic: their hinge follows the foot. Positions in the observation and in the action are
measured, as in the paper, positive in the current direction of motion (Sec. III-C), so the same
controller walks forward and backward.

Every physical parameter is read from the compiled MjModel (:class:`BLIPMParams`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from bobgym.envs.base import BobgymEnv, PushSchedule, check_options, validate_action
from bobgym.envs.blipm.model import (
    TOUCHDOWN_ANGLE_TOLERANCE,
    BLIPMParams,
    double_support_spring,
    load_blipm_model,
    single_support_spring,
)
from bobgym.models import model_path

SINGLE, DOUBLE = 0, 1
LEGS = ("left", "right")

DEFAULT_CAMERA_CONFIG = {
    "trackbodyid": 1,
    "distance": 4.0,
    "lookat": np.array((0.0, 0.0, 0.5)),
    "elevation": -10.0,
}


#: the model's body weight m g (N) from the MJCF: the unit of the paper's pushes (% bw)
WEIGHT = BLIPMParams.from_model(load_blipm_model()).weight


def _finite(name: str, value) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


class BLIPMWalkEnv(BobgymEnv):
    r"""Walk the bipedal linear inverted pendulum at a commanded speed, under pushes.

    The bLIPM of Parietti & Geyer: a 50 kg point mass at constant height 0.8 m on two massless
    legs of at most 1 m. The agent makes the two decisions of the paper's balance controller:
    where to put the swing foot in single support, and how much longer to stay in double
    support. :class:`bobgym.envs.blipm.ReactiveBalanceController` is the paper's controller and
    a drop-in policy.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``; both entries are always given, each acts in its phase.

    | Num | Action | Mapping | Unit |
    |-----|--------|---------|------|
    | 0 | swing-foot target x_T ahead of the mass (single support) | ``(a+1)/2 * x_max`` | m |
    | 1 | remaining double-support length D | ``(a+1)/2 * D_max`` | m |

    ``D_max = x_max - x_now`` (Eq. 8's upper end).

    The swing leg tracks ``phi_ref = atan(x_T / y0)`` (Eq. 2). In double support the hind leg
    lifts off once the mass has covered D (from the start of the env step, or from touch-down
    if that happens inside it); ``a[1] = -1`` lifts off at once, ``+1`` stays to the limit.

    ## Observation Space
    ``Box(-inf, inf, (8,), float64)``; "ahead" means in the direction of motion.

    | Num | Observation | Unit |
    |-----|-------------|------|
    | 0 | x_now: mass ahead of the stance foot (single) or the hind foot (double support) | m |
    | 1 | v_now: horizontal speed of the mass (world, + forward) | m/s |
    | 2 | v*: commanded target speed (world) | m/s |
    | 3 | L_step: distance between the feet in double support, 0 in single support | m |
    | 4 | 1 in double support, 0 in single support | - |
    | 5 | direction of motion (+1 / -1) | - |
    | 6 | swing-leg angle phi from vertical (world, + forward), 0 in double support | rad |
    | 7 | swing-leg angular velocity, 0 in double support | rad/s |

    ## Rewards
    ``healthy_reward - speed_cost_weight * (v_now - v*)^2`` per step.

    ## Starting State
    ``v*`` from ``reset(options={"target_speed": v})`` or uniform in ``target_speed_range``. For
    ``v* != 0``: single support on the left foot (at x = 0), the mass upright over it at speed
    ``v*``, the right leg just lifted off ``x_max`` behind. For ``v* = 0``: standing in double
    support with the feet ``stance_length`` apart. Noise uniform in ``+-reset_noise_scale`` on the
    position (m) and the speed (m/s). ``options["initial_state"]`` sets the state exactly (keys
    ``phase`` "single"/"double", ``x``, ``v``, ``feet`` (left, right), ``stance`` "left"/"right",
    ``phi``, ``phi_dot``).

    ## Disturbances
    ``options["push"]``: a dict (``magnitude`` N, ``direction``, ``duration`` s, ``onset`` s), a
    :class:`bobgym.envs.base.ForcePulse` or a list of them, applied exactly (even an empty list
    replaces the random push); otherwise, with ``random_pushes`` (env argument, or reset option
    for one episode), one pulse per episode (:class:`bobgym.envs.base.PushSchedule`): magnitude
    in ``push_magnitude_range`` N, random sign, duration in ``push_duration_range`` s and onset
    in ``push_onset_range`` s. ``options["constant_force"]`` (N, + forward) acts throughout.
    ``options["speed_schedule"]``: ``[(time s, v*), ...]`` changes v* during the episode. Pushes
    act on the mass (``qfrc_applied`` on the slide).

    ## Episode End
    Terminated when the model falls: the stance leg reaches ``l_max`` before the swing leg has
    touched down (Sec. II). Truncated by the registered ``max_episode_steps``
    (``BLIPMWalk-v0``: 2000 steps = 20 s).

    ## Info
    ``time``, ``x`` (world), ``v``, ``target_speed``, ``phase`` ("single"/"double"),
    ``stance`` ("left"/"right"/"both"), ``step_count`` (touch-downs), ``feet`` (left, right
    ground positions; a swing foot's is where it points at the ground), ``x_now``, ``L_step``,
    ``push_force`` (N, the pulses' force in the last physics step; the constant force not
    included), ``push_active``, ``fell``, and ``events`` of this step (touchdown, liftoff,
    target_speed, fall) with their times.

    ## Arguments
    | Parameter | Default | Description |
    |-----------|---------|-------------|
    | ``frame_skip`` | 10 | physics steps (1 ms) per env step |
    | ``swing_torque_limit`` | None | N m; None keeps the MJCF's |
    | ``target_speed_range`` | (0.0, 1.5) | m/s, random v* at reset |
    | ``max_target_speed`` | 2.5 | m/s, larger ``|v*|`` is a ValueError |
    | ``stance_length`` | 0.9 | m, foot distance when starting to stand |
    | ``random_pushes`` | True | draw one push per episode unless ``push`` is given |
    | ``push_magnitude_range`` | (0.0, 294.3) | N; 0.6 x the MJCF's m g = 490.5 N (0.6 bw) |
    | ``push_duration_range`` | (0.1, 0.35) | s |
    | ``push_onset_range`` | (1.0, 10.0) | s |
    | ``healthy_reward`` | 1.0 | per step |
    | ``speed_cost_weight`` | 1.0 | on ``(v - v*)^2`` |
    | ``reset_noise_scale`` | 0.01 | m and m/s |
    | ``render_mode`` | None | "human" or "rgb_array" |
    """

    RESET_OPTIONS = ("target_speed", "speed_schedule", "constant_force", "initial_state")
    DEFAULT_FRAME_SKIP = 10  # physics steps (1 ms) per env step
    MAX_TARGET_SPEED = 2.5  # m/s, the default ``max_target_speed``

    def __init__(
        self,
        frame_skip: int = DEFAULT_FRAME_SKIP,
        swing_torque_limit: float | None = None,
        target_speed_range: tuple[float, float] = (0.0, 1.5),
        max_target_speed: float = MAX_TARGET_SPEED,
        stance_length: float = 0.9,
        random_pushes: bool = True,
        push_magnitude_range: tuple[float, float] = (0.0, 0.6 * WEIGHT),
        push_duration_range: tuple[float, float] = (0.1, 0.35),
        push_onset_range: tuple[float, float] = (1.0, 10.0),
        healthy_reward: float = 1.0,
        speed_cost_weight: float = 1.0,
        reset_noise_scale: float = 0.01,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        default_camera_config: dict | None = None,
    ):
        EzPickle.__init__(
            self, frame_skip=frame_skip, swing_torque_limit=swing_torque_limit,
            target_speed_range=target_speed_range, max_target_speed=max_target_speed,
            stance_length=stance_length, random_pushes=random_pushes,
            push_magnitude_range=push_magnitude_range, push_duration_range=push_duration_range,
            push_onset_range=push_onset_range, healthy_reward=healthy_reward,
            speed_cost_weight=speed_cost_weight, reset_noise_scale=reset_noise_scale,
            render_mode=render_mode, width=width, height=height,
            default_camera_config=default_camera_config,
        )  # fmt: skip
        self._swing_torque_limit = swing_torque_limit
        self._max_target_speed = _finite("max_target_speed", max_target_speed)
        self._target_speed_range = tuple(float(v) for v in target_speed_range)
        for v in self._target_speed_range:
            self._check_speed(v)
        self._stance_length = _finite("stance_length", stance_length)
        self._init_pushes(
            random_pushes,
            PushSchedule(
                magnitude=push_magnitude_range,
                duration=push_duration_range,
                onset=push_onset_range,
            ),
        )
        self._healthy_reward = float(healthy_reward)
        self._speed_cost_weight = float(speed_cost_weight)
        self._reset_noise_scale = float(reset_noise_scale)
        super().__init__(
            str(model_path("blipm")),  # _initialize_simulation compiles it via load_blipm_model
            frame_skip,
            observation_space=spaces.Box(-np.inf, np.inf, shape=(8,), dtype=np.float64),
            render_mode=render_mode,
            width=width,
            height=height,
            default_camera_config=default_camera_config or DEFAULT_CAMERA_CONFIG,
        )
        self.params = BLIPMParams.from_model(self.model)
        p = self.params
        if not p.x_max < self._stance_length < 2.0 * p.x_max:
            raise ValueError(
                f"stance_length must lie in (x_max, 2 x_max) = ({p.x_max:.3f}, "
                f"{2 * p.x_max:.3f}) m to stand, got {self._stance_length}"
            )
        self._slide = self.model.joint("x").id
        self._slide_qpos = self.model.joint("x").qposadr[0]
        self._hinge_qpos = [self.model.joint(f"hip_{leg}").qposadr[0] for leg in LEGS]
        self._hinge_dof = [self.model.joint(f"hip_{leg}").dofadr[0] for leg in LEGS]
        self._actuator = [self.model.actuator(f"swing_{leg}").id for leg in LEGS]
        self._mocap = [self.model.body(f"foot_{leg}").mocapid[0] for leg in LEGS]
        self._init_episode_state()

    # --- MujocoEnv hooks -------------------------------------------------------------------
    def _initialize_simulation(self):
        model = load_blipm_model(self._swing_torque_limit)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def _set_action_space(self):
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        return self.action_space

    # --- state -----------------------------------------------------------------------------
    def _init_episode_state(self) -> None:
        self._phase = DOUBLE
        self._feet = [-self._stance_length / 2, self._stance_length / 2]
        self._stance = 0
        self._direction = 1.0
        self._liftoff_at: float | None = None
        self._liftoff_direction = 1.0
        self._phi_ref = 0.0
        self._target_speed = 0.0
        self._schedule: list[tuple[float, float]] = []
        self._constant_force = 0.0
        self._step_count = 0
        self._fell = False
        self._events: list[dict] = []
        self._push = 0.0

    def _check_speed(self, v: float) -> float:
        v = _finite("target speed v*", v)
        if abs(v) > self._max_target_speed:
            raise ValueError(
                f"target speed v* = {v} m/s is out of range [-{self._max_target_speed}, "
                f"{self._max_target_speed}] m/s (env argument max_target_speed)"
            )
        return v

    @property
    def target_speed(self) -> float:
        """The commanded speed v* (m/s)."""
        return self._target_speed

    def set_target_speed(self, v: float) -> None:
        """Command a new target speed now (ValueError if out of range)."""
        self._target_speed = self._check_speed(v)

    # --- reset -----------------------------------------------------------------------------
    def _read_options(self, options: dict) -> None:
        self._options = options

    def reset_model(self) -> np.ndarray:
        options = self._options
        self._init_episode_state()
        rng = self.np_random
        if "target_speed" in options:
            self._target_speed = self._check_speed(options["target_speed"])
        else:
            self._target_speed = self._check_speed(float(rng.uniform(*self._target_speed_range)))
        self._schedule = self._parse_schedule(options.get("speed_schedule", ()))
        self._constant_force = _finite("constant_force", options.get("constant_force", 0.0))
        self._draw_random_pushes()
        if "initial_state" in options:
            self._set_initial_state(options["initial_state"])
        else:
            self._default_initial_state(rng)
        mujoco.mj_forward(self.model, self.data)
        self._sync_visual()
        return self._get_obs()

    def _parse_schedule(self, schedule) -> list[tuple[float, float]]:
        out = []
        for item in schedule:
            try:
                time, speed = item
            except (TypeError, ValueError):
                raise ValueError(f"speed_schedule entries are (time, v*), got {item!r}") from None
            out.append((_finite("schedule time", time), self._check_speed(speed)))
        return sorted(out)

    def _default_initial_state(self, rng: np.random.Generator) -> None:
        noise = self._reset_noise_scale
        dx, dv = (float(u) for u in rng.uniform(-noise, noise, size=2))
        v_target = self._target_speed
        if v_target == 0.0:
            half = self._stance_length / 2
            self._set_initial_state({"phase": "double", "x": dx, "v": dv, "feet": (-half, half)})
        else:
            s = math.copysign(1.0, v_target)
            self._set_initial_state(
                {
                    "phase": "single",
                    "x": dx,
                    "v": v_target + dv,
                    "feet": (0.0, -s * self.params.x_max),
                    "stance": "left",
                }
            )

    def _set_initial_state(self, state: Mapping) -> None:
        state = check_options(state, ("phase", "x", "v", "feet", "stance", "phi", "phi_dot"))
        phase = state.get("phase", "double")
        if phase not in ("single", "double"):
            raise ValueError(f"initial_state phase must be 'single' or 'double', got {phase!r}")
        x = _finite("initial x", state.get("x", 0.0))
        v = _finite("initial v", state.get("v", 0.0))
        feet = state.get("feet", (-self._stance_length / 2, self._stance_length / 2))
        if len(feet) != 2:
            raise ValueError(f"initial_state feet must be (left, right), got {feet!r}")
        self._feet = [_finite("foot position", f) for f in feet]
        self.data.qpos[0] = x
        self.data.qvel[0] = v
        if v != 0.0:
            self._direction = math.copysign(1.0, v)
        elif self._target_speed != 0.0:
            self._direction = math.copysign(1.0, self._target_speed)
        x_max = self.params.x_max
        if phase == "double":
            self._phase = DOUBLE
            lo, hi = sorted(self._feet)
            if not (hi - x_max <= x <= lo + x_max):
                raise ValueError(f"initial double support at x = {x} overstretches a leg")
            for leg in (0, 1):
                self._set_stance_hinge(leg, x, v)
        else:
            self._phase = SINGLE
            stance = state.get("stance", "left")
            if stance not in LEGS:
                raise ValueError(f"initial_state stance must be 'left' or 'right', got {stance!r}")
            self._stance = LEGS.index(stance)
            if abs(x - self._feet[self._stance]) >= x_max:
                raise ValueError(f"initial single support at x = {x} overstretches the leg")
            self._set_stance_hinge(self._stance, x, v)
            swing = 1 - self._stance
            self._set_stance_hinge(swing, x, v)  # as if it just left its foot
            if "phi" in state:
                self.data.qpos[self._hinge_qpos[swing]] = _finite("phi", state["phi"])
            if "phi_dot" in state:
                self.data.qvel[self._hinge_dof[swing]] = _finite("phi_dot", state["phi_dot"])
            self._feet[swing] = x + self.params.height * math.tan(
                self.data.qpos[self._hinge_qpos[swing]]
            )
            self._phi_ref = float(self.data.qpos[self._hinge_qpos[swing]])

    # --- physics ---------------------------------------------------------------------------
    def _set_stance_hinge(self, leg: int, x: float, v: float) -> None:
        """Kinematic stance leg: its angle follows the foot, its rate the mass's motion."""
        y0 = self.params.height
        phi = math.atan((self._feet[leg] - x) / y0)
        self.data.qpos[self._hinge_qpos[leg]] = phi
        self.data.qvel[self._hinge_dof[leg]] = -v / y0 * math.cos(phi) ** 2
        self.data.ctrl[self._actuator[leg]] = phi

    def _set_leg_spring(self, stiffness: float, reference: float) -> None:
        """The legs' horizontal force is linear in x in each phase (Eqs. 1, 3): MuJoCo applies it
        as the slide's passive spring, so its integrator (RK4) sees it at every stage."""
        self.model.jnt_stiffness[self._slide] = stiffness
        self.model.qpos_spring[self._slide_qpos] = reference

    def _hind_leg(self) -> int:
        """The rear foot's leg in the direction of motion (double support)."""
        left_behind = self._direction * (self._feet[0] - self._feet[1]) <= 0
        return 0 if left_behind else 1

    def _event(self, kind: str, **fields) -> None:
        self._events.append({"type": kind, "t": round(float(self.data.time), 9), **fields})

    def _liftoff(self, hind: int, x: float, v: float) -> None:
        self._phase = SINGLE
        self._stance = 1 - hind
        self._set_stance_hinge(hind, x, v)  # the swing leg starts where the stance leg was
        self._liftoff_at = None
        self._event("liftoff", leg=LEGS[hind], x=x, v=v)

    def _touchdown(self, leg: int, foot: float, x: float, v: float) -> None:
        self._phase = DOUBLE
        self._feet[leg] = foot
        self._step_count += 1
        self._event("touchdown", leg=LEGS[leg], foot=foot, x=x, v=v)

    def _command_liftoff(self, fraction: float) -> None:
        """Place the lift-off point D = fraction * D_max ahead (Eq. 8's output)."""
        x = float(self.data.qpos[0])
        hind = self._hind_leg()
        x_now = self._direction * (x - self._feet[hind])
        d_max = max(self.params.x_max - x_now, 0.0)
        self._liftoff_at = x + self._direction * fraction * d_max
        self._liftoff_direction = self._direction

    def _physics_step(self, x_target: float, fraction: float) -> None:
        data, p = self.data, self.params
        x, v = float(data.qpos[0]), float(data.qvel[0])
        t = float(data.time)
        if v != 0.0:
            self._direction = math.copysign(1.0, v)
        s = self._direction
        while self._schedule and self._schedule[0][0] <= t + 1e-9:
            _, self._target_speed = self._schedule.pop(0)
            self._event("target_speed", value=self._target_speed)
        x_max = p.x_max
        if self._phase == DOUBLE:
            hind = self._hind_leg()
            passed = (
                self._liftoff_at is not None
                and self._liftoff_direction == s
                and s * (x - self._liftoff_at) >= 0.0
            )
            if passed or s * (x - self._feet[hind]) >= x_max:
                self._liftoff(hind, x, v)
        if self._phase == SINGLE:
            swing = 1 - self._stance
            stance_foot = self._feet[self._stance]
            phi = float(data.qpos[self._hinge_qpos[swing]])
            self._phi_ref = math.atan(s * x_target / p.height)
            reach = p.height * math.tan(phi)
            foot = x + reach
            if (
                abs(phi - self._phi_ref) < TOUCHDOWN_ANGLE_TOLERANCE
                and abs(reach) <= x_max
                and s * (x - stance_foot) > 0.0
                and s * (foot - stance_foot) > 0.0
            ):
                self._touchdown(swing, foot, x, v)
                self._command_liftoff(fraction)
            elif abs(x - stance_foot) >= x_max:
                self._fell = True
                self._event("fall", x=x, v=v)
                return
        self._push = self.push_force(t)
        external = self._constant_force + self._push
        if self._phase == SINGLE:
            self._set_leg_spring(*single_support_spring(p, self._feet[self._stance]))
            self._set_stance_hinge(self._stance, x, v)
            swing = 1 - self._stance
            data.ctrl[self._actuator[swing]] = self._phi_ref
        else:
            self._set_leg_spring(*double_support_spring(p, self._feet[0], self._feet[1]))
            self._set_stance_hinge(0, x, v)
            self._set_stance_hinge(1, x, v)
        data.qfrc_applied[0] = external
        mujoco.mj_step(self.model, data)
        if self._phase == SINGLE:  # the swing foot's ground point, for info and drawing
            swing = 1 - self._stance
            self._feet[swing] = float(data.qpos[0]) + p.height * math.tan(
                float(data.qpos[self._hinge_qpos[swing]])
            )

    # --- gymnasium API ---------------------------------------------------------------------
    def step(self, action):
        action = validate_action(action, (2,))
        if self._fell:
            raise RuntimeError("the model has fallen: call reset() before step()")
        a = np.clip(action, -1.0, 1.0)
        x_target = float(a[0] + 1.0) / 2.0 * self.params.x_max
        fraction = float(a[1] + 1.0) / 2.0
        self._events = []
        if self._phase == DOUBLE:
            self._command_liftoff(fraction)
        for _ in range(self.frame_skip):
            self._physics_step(x_target, fraction)
            if self._fell:
                break
        v = float(self.data.qvel[0])
        reward = self._healthy_reward - self._speed_cost_weight * (v - self._target_speed) ** 2
        if self._fell:
            reward -= self._healthy_reward
        self._sync_visual()
        if self.render_mode == "human":
            self.render()
        return self._get_obs(), reward, self._fell, False, self._get_info()

    def controller_input(self) -> tuple[float, float, float, float, bool]:
        """The balance controller's inputs (x_now, v_now, v*, L_step, double_support), with
        positions positive in the direction of motion (Sec. III)."""
        x = float(self.data.qpos[0])
        s = self._direction
        if self._phase == DOUBLE:
            x_now = s * (x - self._feet[self._hind_leg()])
            step = abs(self._feet[0] - self._feet[1])
        else:
            x_now = s * (x - self._feet[self._stance])
            step = 0.0
        return x_now, float(self.data.qvel[0]), self._target_speed, step, self._phase == DOUBLE

    def _get_obs(self) -> np.ndarray:
        x_now, v, v_target, step, double = self.controller_input()
        if double:
            phi = phi_dot = 0.0
        else:
            swing = 1 - self._stance
            phi = float(self.data.qpos[self._hinge_qpos[swing]])
            phi_dot = float(self.data.qvel[self._hinge_dof[swing]])
        return np.array(
            (x_now, v, v_target, step, float(double), self._direction, phi, phi_dot),
            dtype=np.float64,
        )

    def _get_info(self) -> dict:
        x_now, v, v_target, step, double = self.controller_input()
        return {
            "time": float(self.data.time),
            "x": float(self.data.qpos[0]),
            "v": v,
            "target_speed": v_target,
            "phase": "double" if double else "single",
            "stance": "both" if double else LEGS[self._stance],
            "step_count": self._step_count,
            "feet": (self._feet[0], self._feet[1]),
            "x_now": x_now,
            "L_step": step,
            **self._push_info(self._push),
            "fell": self._fell,
            "events": list(self._events),
        }

    def _get_reset_info(self) -> dict:
        return self._get_info()

    def _sync_visual(self) -> None:
        for leg in (0, 1):
            self.data.mocap_pos[self._mocap[leg]] = (self._feet[leg], 0.0, 0.0)
        lifted = None if self._phase == DOUBLE else 1 - self._stance
        if lifted is not None:  # draw the swing foot a little off the ground
            self.data.mocap_pos[self._mocap[lifted]][2] = 0.05

    def render(self):
        self._sync_visual()
        mujoco.mj_forward(self.model, self.data)  # positions only change through mj_step
        return super().render()


class BLIPMStandEnv(BLIPMWalkEnv):
    r"""Stand (v* = 0) in double support and recover from pushes by stepping.

    Same model, action, observation, events and info as :class:`BLIPMWalkEnv`, with v* fixed at
    0: the model starts standing in double support with the feet ``stance_length`` apart
    (default 0.9 m), the mass near mid-stance; swaying about mid-stance counts as standing
    (Sec. II). One random push per episode (``push_magnitude_range`` default (0, 735.75) N, i.e.
    (0, 1.5) bw of the MJCF's m g = 490.5 N; duration 0.1 s, onset in (0.5, 3) s) unless
    ``options["push"]`` gives them exactly.

    ## Rewards
    ``healthy_reward - speed_cost_weight * v_now^2`` per step.

    ## Episode End
    Terminated on a fall; truncated by ``max_episode_steps`` (``BLIPMStand-v0``: 1000 steps =
    10 s). Reset options: ``push``, ``random_pushes``, ``constant_force``, ``initial_state``.
    """

    RESET_OPTIONS = ("constant_force", "initial_state")

    def __init__(
        self,
        push_magnitude_range: tuple[float, float] = (0.0, 1.5 * WEIGHT),
        push_duration_range: tuple[float, float] = (0.1, 0.1),
        push_onset_range: tuple[float, float] = (0.5, 3.0),
        **kwargs,
    ):
        if "target_speed_range" in kwargs:
            raise ValueError("BLIPMStandEnv has no argument 'target_speed_range': v* is 0")
        super().__init__(
            target_speed_range=(0.0, 0.0),
            push_magnitude_range=push_magnitude_range,
            push_duration_range=push_duration_range,
            push_onset_range=push_onset_range,
            **kwargs,
        )
        EzPickle.__init__(
            self,
            push_magnitude_range=push_magnitude_range,
            push_duration_range=push_duration_range,
            push_onset_range=push_onset_range,
            **kwargs,
        )

    def set_target_speed(self, v: float) -> None:
        if v != 0.0:
            raise ValueError(f"BLIPMStandEnv stands: v* is 0, got {v}")
