"""Standing push-recovery environments: the segmented-foot biped, the flat-foot biped, the LIP.

The agent must bring the model back to upright rest after pushes without changing its stance.
One base class does the work; the three public classes only pick the model and its rules.
"""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from bobgym import catalogue
from bobgym.envs.base import BobgymEnv, PushSchedule, validate_action
from bobgym.models import custom_numeric, model_path
from bobgym.models.posture import ROOT_JOINTS, foot_angles, foot_bodies, home_com
from bobgym.models.stance import ENV, FALL_HEIGHTS
from bobgym.models.strength import DEFAULT_TORQUE_MODEL, Strength, check_torque_model

SOLE_POINTS = ("heel", "ball", "toe")  # contact geoms, in observation order
SOLE_SITES = {"heel": "heel", "ball": "ball", "toe": "toe_tip"}
FORCE_TOL = 1e-6  # fraction of m g: round-off of the summed contact forces in the friction test

_DOC = """
    ## Action space
    ``Box(-1, 1, ({nu},))``: one normalised torque per actuated joint ({joints}). An action ``a``
    gives the torque ``a * hi`` for ``a >= 0`` and ``a * |lo|`` for ``a < 0``, where ``[lo, hi]``
    is the actuator's ``ctrlrange`` in the MJCF (asymmetric human strengths), so ``0`` is no
    torque (``env.torque(a)``; ``env.action_of(torque)`` inverts it). Each step that torque is
    then clipped to the joint's strength at its angle and angular velocity at the start of the
    step (``torque_model="anderson"``, the default: Anderson et al. 2007's maximum voluntary
    torque, ``bobgym.models.strength``; ``"constant"``: the ``ctrlrange`` only), the rule the
    labeler's torque constraints use; ``env.torque_limits()`` gives the current limits and
    ``info["torque"]`` the torques applied.

    ## Observation space
    ``Box(-inf, inf, ({nobs},), float64)``, in this order:

    | slice | meaning | unit |
    |---|---|---|
    | ``qpos`` ({nq}) | joint positions in MJCF order: {qpos} | m, rad |
    | ``qvel`` ({nv}) | joint velocities, same order | m/s, rad/s |
    | ``com`` (2) | whole-body COM x, z (subtree COM of the root body) | m |
    | ``com_vel`` (2) | COM velocity x, z | m/s |
    | ``contact`` ({ncontact}) | ground force (x, z) on each sole point: {sole} | N |

    World x = 0 is the ankle's ground projection at home; the heel is at x = -hl.

    ## Rewards
    ``healthy_reward`` per step minus ``com_position_weight * |com - com_home|^2``, minus
    ``com_velocity_weight * |com_vel|^2``, minus ``posture_weight * |q_joints - 0|^2`` and minus
    ``ctrl_cost_weight * |a|^2``. ``info`` reports each term (``reward_*``).

    ## Starting state
    The home posture (upright, foot flat, all joint angles 0) plus uniform noise of
    ``reset_noise_scale`` on the joint angles (the foot, the tree's root, kept flat at its home
    place) and on the joint velocities of the upper body.

    ## Episode end
    *terminated* on a fall (a floor contact of any geom but the sole points, or the COM below
    ``fall_height``) or a stance change (a sole point in contact has slid more than ``max_slip``
    from its home place, the foot has no ground contact, or the contact mode left the env's
    allowed modes, or the ground force left the friction cone); ``info["termination"]`` names
    the cause. These stance rules are the ``env`` contact profile of ``bobgym.models.stance``
    (``env.profile``), the same the labeler imposes on ground truth scored in this env: the contact
    mode comes from the foot and toe angles with the bands that the rigid MuJoCo foot realises
    (soft-contact penetration, no heel-pad roll), and a link with two sole points on the ground
    counts as flat. *truncated* by the time limit
    (``max_episode_steps`` = 1000, i.e. 10 s).

    ## Pushes (two kinds; they are not the same thing)
    - **Force pulse** (``push``): a horizontal force of ``magnitude`` N on ``push_body`` (at its
      COM, through ``xfrc_applied``), along ``direction`` (+1 forward, -1 backward), from
      ``onset`` s for ``duration`` s. The whole-body momentum changes by the impulse minus what
      the ground takes back during the pulse, and the pulse also rotates the body.
    - **Velocity kick** (``kick``): at ``onset`` s the whole body above the ankle is given a rigid
      rotation about the ankle (coordinate ``{lean}``) such that the COM x-velocity jumps by
      exactly ``dv`` m/s, with the foot at rest: the Boundary-of-Balance kind of initial
      condition.

    Reset options: ``{{"push": {{"magnitude": 80, "direction": -1, "duration": 0.1, "onset":
    0.5}}}}`` (or a ``bobgym.envs.base.ForcePulse``, or a list of either),
    ``{{"kick": {{"dv": 0.3, "onset": 0.0}}}}``, ``{{"joints": {{"hip": 0.1}}}}`` (initial joint
    angles, foot kept flat) and ``{{"random_pushes": False}}``. The ``push`` option (even an
    empty list) or a kick turns the random schedule off for that episode. With
    ``random_pushes`` on, pulses come one after another, each at a gap from
    ``push_interval_range`` s after the last one ended (the first after t = 0), with
    magnitudes from ``push_magnitude_range`` N, durations from ``push_duration_range`` s and
    random direction, all drawn from ``self.np_random`` (``bobgym.envs.base.PushSchedule``).
    ``info`` reports ``push_force`` (N, the pulses' force in the step's last physics step) and
    ``push_active``.

    ## Readouts
    ``measure()`` (COM, COM velocity, sole forces and contacts, COP, ground reaction, contact
    mode of the current ``data``), ``termination(state)`` (the episode-end rule on such a state:
    the cause, or None), ``torque(action)`` and its inverse ``action_of(torque)``,
    ``torque_limits()``, ``home_com``,
    ``mass``, ``gravity``, ``obs_slices``.

    ## Balance estimate
    ``bobgym.envs.wrappers.BalanceEstimate(env)`` adds the learned estimator's
    ``balance_class``, ``balance_margin`` (m/s) and ``balance_confidence`` to ``info`` at reset
    and every step, and with ``terminate_on_falling=True`` ends an episode whose state it judges
    falling (``docs/estimator.md``).

    ## Arguments
    ``xml_file``, ``frame_skip`` (5: 100 Hz control), ``torque_model``, ``reset_noise_scale``,
    ``healthy_reward``, ``com_position_weight``, ``com_velocity_weight``, ``posture_weight``,
    ``ctrl_cost_weight``, ``fall_height``, ``max_slip``, ``random_pushes``, ``push_body``,
    ``push_magnitude_range``, ``push_duration_range``, ``push_interval_range``, ``render_mode``,
    ``width``, ``height``, ``camera_name``, ``default_camera_config``.
"""


class StandingEnv(BobgymEnv):
    """Base of the standing push-recovery envs; subclasses set the model and its rules."""

    MODEL = ""
    #: a rigid lean about the ankle: the evaluation's canonical lean and the velocity kick's axis
    LEAN_JOINT = "ankle"
    ALLOWED_MODES: tuple[int, ...] = (1,)
    DEFAULT_PUSH_BODY = "trunk"
    RESET_OPTIONS = ("kick", "joints")

    def __init__(
        self,
        xml_file: str | None = None,
        frame_skip: int = 5,
        torque_model: str = DEFAULT_TORQUE_MODEL,
        reset_noise_scale: float = 0.01,
        healthy_reward: float = 1.0,
        com_position_weight: float = 10.0,
        com_velocity_weight: float = 1.0,
        posture_weight: float = 0.1,
        ctrl_cost_weight: float = 1e-3,
        fall_height: float | None = None,
        max_slip: float = 0.02,
        random_pushes: bool = True,
        push_body: str | None = None,
        push_magnitude_range: tuple[float, float] = (20.0, 150.0),
        push_duration_range: tuple[float, float] = (0.05, 0.2),
        push_interval_range: tuple[float, float] = (1.0, 3.0),
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_name: str | None = None,
        default_camera_config: dict | None = None,
        **kwargs,
    ):
        EzPickle.__init__(
            self, xml_file=xml_file, frame_skip=frame_skip, torque_model=torque_model,
            reset_noise_scale=reset_noise_scale,
            healthy_reward=healthy_reward, com_position_weight=com_position_weight,
            com_velocity_weight=com_velocity_weight, posture_weight=posture_weight,
            ctrl_cost_weight=ctrl_cost_weight, fall_height=fall_height, max_slip=max_slip,
            random_pushes=random_pushes, push_body=push_body,
            push_magnitude_range=push_magnitude_range, push_duration_range=push_duration_range,
            push_interval_range=push_interval_range, render_mode=render_mode, width=width,
            height=height, camera_name=camera_name, default_camera_config=default_camera_config,
            **kwargs,
        )  # fmt: skip
        self._init_pushes(
            random_pushes,
            PushSchedule(
                magnitude=push_magnitude_range,
                duration=push_duration_range,
                onset=push_interval_range,
                interval=push_interval_range,
            ),
        )
        self._reset_noise_scale = reset_noise_scale
        self._weights = (com_position_weight, com_velocity_weight, posture_weight, ctrl_cost_weight)
        self._healthy_reward = healthy_reward
        default_fall = FALL_HEIGHTS[catalogue.model(self.MODEL).family]
        self._fall_height = default_fall if fall_height is None else fall_height
        self._max_slip = max_slip
        self._torque_model = check_torque_model(torque_model)
        BobgymEnv.__init__(
            self,
            xml_file or str(model_path(self.MODEL)),
            frame_skip,
            observation_space=None,
            render_mode=render_mode,
            width=width,
            height=height,
            camera_name=camera_name,
            default_camera_config=default_camera_config
            or {"trackbodyid": 1, "distance": 3.0, "lookat": np.array([0.0, 0.0, 0.8]),
                "elevation": -5.0, "azimuth": 90.0},
            **kwargs,
        )  # fmt: skip
        self._setup_indices(push_body or self.DEFAULT_PUSH_BODY)
        nobs = self.model.nq + self.model.nv + 4 + 2 * len(self._sole_geoms)
        self.observation_space = spaces.Box(-np.inf, np.inf, (nobs,), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (self.model.nu,), np.float32)

    # --- model bookkeeping ----------------------------------------------------------------------
    def _setup_indices(self, push_body: str) -> None:
        m = self.model
        if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, push_body) < 0:
            raise ValueError(f"push_body {push_body!r} is not a body of {self.MODEL}")
        self._push_body = m.body(push_body).id
        self._root = 1  # the root body of the model's tree
        self._floor = m.geom("floor").id
        self._sole_names = [g for g in SOLE_POINTS if _geom_id(m, g) >= 0]
        self._sole_geoms = np.array([m.geom(g).id for g in self._sole_names])
        self._sole_sites = [m.site(SOLE_SITES[g]).id for g in self._sole_names]
        self._sole_slot = {int(g): i for i, g in enumerate(self._sole_geoms)}
        slot_by_name = {n: i for i, n in enumerate(self._sole_names)}
        self._point_slots = tuple(slot_by_name.get(n) for n in SOLE_POINTS)  # heel, ball, toe
        self._foot_bodies = foot_bodies(m)
        self._toe_link = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "toe") >= 0
        self._wrench = np.zeros(6)
        self._torque_lo = -m.actuator_ctrlrange[:, 0]
        self._torque_hi = m.actuator_ctrlrange[:, 1]
        self.strength = Strength(m, self._torque_model)
        self.mu = custom_numeric(m, "friction_mu")
        #: the stance rules (``bobgym.models.stance``): the env profile, this foot's modes
        self.profile = ENV.with_modes(self.ALLOWED_MODES, self._max_slip)
        self._applied = np.zeros(m.nu)
        joints = m.actuator_trnid[:, 0]
        self._joint_qpos = m.jnt_qposadr[joints].copy()
        self._joint_dofs = m.jnt_dofadr[joints].copy()
        limited = m.jnt_limited[joints].astype(bool)[:, None]
        unlimited = np.array([-np.inf, np.inf])
        self._joint_range = np.where(limited, m.jnt_range[joints], unlimited).T.copy()
        self.obs_slices = self._obs_slices()
        self.mass = float(m.body_subtreemass[self._root])
        self.gravity = float(-m.opt.gravity[2])
        self.home_com = home_com(m)
        self._jac = np.zeros((3, m.nv))
        self._kick_axis = np.zeros(m.nv)
        self._kick_axis[m.joint(self.LEAN_JOINT).dofadr[0]] = 1.0
        self._step_count = 0
        self._kick = None

    def _obs_slices(self) -> dict[str, slice]:
        nq, nv = self.model.nq, self.model.nv
        n = nq + nv
        return {
            "qpos": slice(0, nq),
            "qvel": slice(nq, n),
            "com": slice(n, n + 2),
            "com_vel": slice(n + 2, n + 4),
            "contact": slice(n + 4, n + 4 + 2 * len(self._sole_geoms)),
        }

    def torque(self, action: np.ndarray) -> np.ndarray:
        """Joint torques (N m) of a normalised action in [-1, 1]: ``a * hi`` for ``a >= 0`` and
        ``a * |lo|`` below, ``[lo, hi]`` the actuator's ``ctrlrange``."""
        return np.where(action >= 0, action * self._torque_hi, action * self._torque_lo)

    def action_of(self, torque: np.ndarray) -> np.ndarray:
        """The normalised action (clipped to [-1, 1]) that gives joint torques ``torque`` (N m):
        the inverse of :meth:`torque`."""
        return np.clip(
            np.where(torque >= 0, torque / self._torque_hi, torque / self._torque_lo), -1.0, 1.0
        )

    def torque_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)``: each actuated joint's torque range (N m) at the current state (the
        env's torque model)."""
        return self.strength.limits(self.data.qpos, self.data.qvel)

    # --- the Gymnasium API ----------------------------------------------------------------------
    def step(self, action):
        action = validate_action(action, self.action_space.shape)
        clipped = np.clip(action, -1.0, 1.0)
        self._applied = self.strength.clip(self.torque(clipped), self.data.qpos, self.data.qvel)
        self._simulate(self._applied)
        state = self.measure()
        reward, terms = self._reward(state, clipped)
        termination = self.termination(state)
        info = self._info(state, terms, termination)
        if self.render_mode == "human":
            self.render()
        return self._obs(state), reward, termination is not None, False, info

    def _read_options(self, options: dict) -> None:
        kick = dict(options.get("kick") or {})
        if kick and (set(kick) - {"dv", "onset"} or "dv" not in kick):
            raise ValueError(f"kick needs {{'dv': m/s[, 'onset': s]}}, got {kick}")
        self._kick = (float(kick["dv"]), float(kick.get("onset", 0.0))) if kick else None
        if self._kick and not (np.isfinite(self._kick).all() and self._kick[1] >= 0):
            raise ValueError(f"kick dv and onset must be finite, onset >= 0, got {kick}")
        if self._kick:
            self._random_episode = False
        self._reset_joints = self._joint_option(options.get("joints") or {})

    def _joint_option(self, joints: dict) -> list[tuple[int, float]]:
        """The ``joints`` reset option as (qpos address, angle clipped to the joint's range)."""
        m, out = self.model, []
        for name, value in dict(joints).items():
            if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) < 0:
                raise ValueError(f"unknown joint {name!r} in reset option 'joints'")
            if name in ROOT_JOINTS:
                raise ValueError(f"reset option 'joints': {name!r} is the foot, kept flat at home")
            j = m.joint(name)
            value = float(np.clip(value, *j.range)) if m.jnt_limited[j.id] else float(value)
            out.append((int(j.qposadr[0]), value))
        return out

    def reset_model(self):
        """Home posture plus noise, clipped to the joint ranges (``mj_resetData`` has put
        ``qpos0`` and zero velocities), then the episode's random pushes, the home places of the
        sole points and a kick due at t = 0."""
        noise, rng, d = self._reset_noise_scale, self.np_random, self.data
        lo, hi = self._joint_range
        d.qpos[self._joint_qpos] = np.minimum(
            np.maximum(rng.uniform(-noise, noise, lo.size), lo), hi
        )
        for address, value in self._reset_joints:
            d.qpos[address] = value
        d.qvel[self._joint_dofs] = rng.uniform(-noise, noise, lo.size)
        mujoco.mj_forward(self.model, d)
        self._step_count = 0
        self._applied = np.zeros(self.model.nu)
        self._draw_random_pushes()
        self._home_sites = d.site_xpos[self._sole_sites, 0].copy()
        self._apply_kick_if_due(d.time)
        self._reset_state = self.measure()
        return self._obs(self._reset_state)

    def _get_reset_info(self):
        return self._info(self._reset_state, {}, None)

    # --- simulation -----------------------------------------------------------------------------
    def _simulate(self, torque: np.ndarray) -> None:
        self.data.ctrl[:] = torque
        dt = self.model.opt.timestep
        start = self._step_count
        t0, t1 = start * dt, (start + self.frame_skip) * dt
        busy = any(p.onset < t1 and p.end > t0 for p in self._pulses) or (
            self._kick is not None and self._kick[1] < t1
        )
        if not busy:
            self.data.xfrc_applied[self._push_body, 0] = 0.0
            mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        else:
            for k in range(self.frame_skip):
                t = (start + k) * dt
                self._apply_kick_if_due(t)
                self.data.xfrc_applied[self._push_body, 0] = self.push_force(t)
                mujoco.mj_step(self.model, self.data)
        self._step_count += self.frame_skip
        self._extend_random_pushes(self._step_count * dt)
        mujoco.mj_forward(self.model, self.data)

    def _apply_kick_if_due(self, t: float) -> None:
        if self._kick is None or t + 1e-9 < self._kick[1]:
            return
        mujoco.mj_forward(self.model, self.data)
        axis = self._kick_axis
        mujoco.mj_jacSubtreeCom(self.model, self.data, self._jac, self._root)
        self.data.qvel[:] += axis * (self._kick[0] / float(self._jac[0] @ axis))
        self._kick = None
        mujoco.mj_forward(self.model, self.data)

    # --- measurements ---------------------------------------------------------------------------
    def measure(self) -> dict:
        """The state of the current ``data`` (after ``mj_forward``): ``com``, ``com_vel`` (x, z),
        ``sole_force`` (x, z per sole point), ``in_contact``, ``other_contact``, ``cop``, ``grf``
        (the ground reaction) and the contact ``mode``."""
        m, d = self.model, self.data
        mujoco.mj_subtreeVel(m, d)
        sole_force = np.zeros((len(self._sole_geoms), 2))
        in_contact = np.zeros(len(self._sole_geoms), dtype=bool)
        other_contact = False
        cop_num = 0.0
        wrench = self._wrench
        contact = d.contact
        geoms, frames, positions = contact.geom.tolist(), contact.frame, contact.pos
        for i, (g0, g1) in enumerate(geoms):
            if self._floor not in (g0, g1):
                continue
            geom = g1 if g0 == self._floor else g0
            slot = self._sole_slot.get(geom)
            if slot is None:
                other_contact = True
                continue
            mujoco.mj_contactForce(m, d, i, wrench)
            # world frame; the force acts on geom[1], so flip it when the sole is geom[0]
            force = frames[i].reshape(3, 3).T @ wrench[:3]
            if g0 == geom:
                force = -force
            sole_force[slot] += force[::2]
            in_contact[slot] |= force[2] > 0
            cop_num += positions[i, 0] * force[2]
        fz = sole_force[:, 1].sum()
        theta_foot, theta_toe = foot_angles(m, d, self._foot_bodies)
        touching = tuple(slot is not None and bool(in_contact[slot]) for slot in self._point_slots)
        return {
            "com": d.subtree_com[self._root, ::2].copy(),
            "com_vel": d.subtree_linvel[self._root, ::2].copy(),
            "sole_force": sole_force,
            "in_contact": in_contact,
            "other_contact": other_contact,
            "cop": cop_num / fz if fz > 1e-6 else float("nan"),
            "grf": sole_force.sum(axis=0),
            "mode": self.profile.mode(theta_foot, theta_toe, touching, self._toe_link),
        }

    def _obs(self, state: dict) -> np.ndarray:
        d = self.data
        return np.concatenate(
            [d.qpos, d.qvel, state["com"], state["com_vel"], state["sole_force"].ravel()]
        )

    def _reward(self, state: dict, action: np.ndarray) -> tuple[float, dict]:
        w_pos, w_vel, w_posture, w_ctrl = self._weights
        terms = {
            "reward_healthy": self._healthy_reward,
            "reward_com_position": -w_pos * _sq(state["com"] - self.home_com),
            "reward_com_velocity": -w_vel * _sq(state["com_vel"]),
            "reward_posture": -w_posture * _sq(self.data.qpos[self._joint_qpos]),
            "reward_ctrl": -w_ctrl * _sq(action),
        }
        return sum(terms.values()), terms

    def termination(self, state: dict) -> str | None:
        """Why the episode ends in ``state`` (from :meth:`measure`): a fall or a stance change
        (sole slip is measured from the places of the last reset); None if it goes on."""
        if state["other_contact"]:
            return "fall: a body other than the foot touched the ground"
        if state["com"][1] < self._fall_height:
            return f"fall: COM below {self._fall_height} m"
        if not state["in_contact"].any():
            return "stance change: the foot lost ground contact"
        slip = np.abs(self.data.site_xpos[self._sole_sites, 0] - self._home_sites)
        fx, fz = state["grf"] / (self.mass * self.gravity)
        return self.profile.verdict(
            state["mode"], fz, fx, self.mu, float(slip[state["in_contact"]].max()), FORCE_TOL
        )

    def _info(self, state: dict, terms: dict, termination: str | None) -> dict:
        t = self._step_count * self.model.opt.timestep
        return {
            "time": t,
            "com": state["com"],
            "com_vel": state["com_vel"],
            "cop": state["cop"],
            "contact_mode": state["mode"],
            "ground_reaction": state["grf"],
            "torque": self._applied.copy(),
            **self._push_info(self.push_force(t - self.model.opt.timestep)),
            "termination": termination,
            **terms,
        }


def _sq(vector: np.ndarray) -> float:
    """Squared Euclidean norm as a float."""
    return float(vector @ vector)


def _geom_id(model: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


def _doc(cls: type[StandingEnv]) -> str:
    model = mujoco.MjModel.from_xml_path(str(model_path(cls.MODEL)))
    sole = [g for g in SOLE_POINTS if _geom_id(model, g) >= 0]
    joints = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    qpos = [model.joint(j).name for j in range(model.njnt)]
    return _DOC.format(
        lean=cls.LEAN_JOINT, nu=model.nu, joints=", ".join(joints),
        nobs=model.nq + model.nv + 4 + 2 * len(sole),
        nq=model.nq, nv=model.nv, qpos=", ".join(qpos), ncontact=2 * len(sole),
        sole=", ".join(sole),
    )  # fmt: skip


class SegmentedFootStandEnv(StandingEnv):
    """The whole-body biped with segmented feet standing in double stance (paper's Fig. 1).

    The foot may rock on the heel, pivot on the ball and roll onto the toe: contact modes 1, 2, 4,
    5 and 7 all keep the stance.
    """

    MODEL = "segmented"
    ALLOWED_MODES = (1, 2, 4, 5, 7)


class FlatFootStandEnv(StandingEnv):
    """The whole-body biped with flat (rigid) feet: only contact mode 1 keeps the stance."""

    MODEL = "flat"
    ALLOWED_MODES = (1,)


class LIPStandEnv(StandingEnv):
    """The footed linear inverted pendulum: a point mass at constant height on a rigid foot.

    The ankle torque ``tau`` is the only control: it pushes the mass with ``tau / y0`` and puts the
    COP at ``x - tau / (m g)``. Pushes act on the point mass. The foot is flat by the LIP's own
    assumption (fixed in the MJCF); the ground reaction is the LIP's (``Fx = tau / y0``,
    ``Fz = m g``, shared by heel and toe by the lever rule), and the stance changes when the COP
    leaves the foot (it would tip) or ``|Fx| > mu Fz`` (it would slide).
    """

    MODEL = "lip"
    LEAN_JOINT = "lip_x"
    ALLOWED_MODES = (1,)
    DEFAULT_PUSH_BODY = "com"

    def _setup_indices(self, push_body: str) -> None:
        self.lip_height = custom_numeric(self.model, "lip_y0")
        super()._setup_indices(push_body)

    def measure(self) -> dict:
        m, d = self.model, self.data
        mujoco.mj_subtreeVel(m, d)
        heel, toe = self.data.site_xpos[self._sole_sites, 0]
        fx, fz = float(d.actuator_force[0]), self.mass * self.gravity
        com = d.subtree_com[self._root][[0, 2]].copy()
        cop = com[0] - fx * self.lip_height / fz
        share = np.array([toe - cop, cop - heel]) / (toe - heel)  # lever rule, heel and toe
        return {
            "com": com,
            "com_vel": d.subtree_linvel[self._root][[0, 2]].copy(),
            "sole_force": np.outer(share, [fx, fz]),
            "in_contact": share >= 0,
            "other_contact": False,
            "cop": cop,
            "grf": np.array([fx, fz]),
            "mode": 1,
        }

    def termination(self, state: dict) -> str | None:
        heel, toe = self.data.site_xpos[self._sole_sites, 0]
        if not heel <= state["cop"] <= toe:
            return "stance change: the COP left the foot (it tips)"
        fx, fz = state["grf"]
        if abs(fx) > self.mu * fz:
            return "stance change: friction exceeded (the foot slides)"
        return None


for _cls in (SegmentedFootStandEnv, FlatFootStandEnv, LIPStandEnv):
    _cls.__doc__ += _doc(_cls)
