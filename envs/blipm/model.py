"""The bipedal linear inverted pendulum model (bLIPM, Parietti & Geyer): its parameters, read
from the compiled MJCF (``models/mjcf/blipm.xml``), and its leg force laws (Eqs. 1-3, Fig. 2).

The env (:mod:`bobgym.envs.blipm.env`) integrates them; the reactive controller
(:mod:`bobgym.envs.blipm.controller`) plans with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from bobgym.models import custom_numeric, load_model

#: touch-down tolerance on the swing-leg angle (Sec. II), rad
TOUCHDOWN_ANGLE_TOLERANCE = math.radians(1.0)


@dataclass(frozen=True)
class BLIPMParams:
    """The bLIPM's physical parameters, read from the compiled model (the one source of truth).

    ``mass`` is the subtree mass of body ``mass`` (the slide's inertia), ``gravity`` the magnitude
    of ``opt.gravity``, ``height`` the body's height y0, ``leg_max_length`` and
    ``swing_damping_ratio`` custom numerics, ``swing_inertia`` the swing body's inertia J about
    its hinge, ``swing_stiffness`` the position actuator's gain k and ``swing_torque_limit`` its
    force range.
    """

    mass: float
    gravity: float
    height: float
    leg_max_length: float
    swing_inertia: float
    swing_stiffness: float
    swing_damping_ratio: float
    swing_torque_limit: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> BLIPMParams:
        """Read the parameters of a compiled ``blipm`` model."""
        body = model.body("mass").id
        actuator = model.actuator("swing_left").id
        return cls(
            mass=float(model.body_subtreemass[body]),
            gravity=float(-model.opt.gravity[2]),
            height=float(model.body_pos[body][2]),
            leg_max_length=custom_numeric(model, "leg_max_length"),
            swing_inertia=float(model.body_inertia[model.body("swing_left").id][1]),
            swing_stiffness=float(model.actuator_gainprm[actuator, 0]),
            swing_damping_ratio=custom_numeric(model, "swing_damping_ratio"),
            swing_torque_limit=float(model.actuator_forcerange[actuator, 1]),
        )

    @property
    def x_max(self) -> float:
        """Largest horizontal foot-to-mass distance, ``sqrt(l_max^2 - y0^2)`` (Fig. 2)."""
        return math.sqrt(self.leg_max_length**2 - self.height**2)

    @property
    def weight(self) -> float:
        """Body weight m g (N): the unit of pushes given in % bw."""
        return self.mass * self.gravity

    @property
    def omega0(self) -> float:
        """Swing-leg natural frequency ``sqrt(k / J)`` (Eq. 2)."""
        return math.sqrt(self.swing_stiffness / self.swing_inertia)

    @property
    def swing_damping(self) -> float:
        """Swing-leg damping ``r = 2 J omega0 b`` (Eq. 2), N m s/rad."""
        return 2.0 * self.swing_inertia * self.omega0 * self.swing_damping_ratio


def load_blipm_model(swing_torque_limit: float | None = None) -> mujoco.MjModel:
    """Compile ``blipm.xml``, set the hinge damping from J, k and b (Eq. 2) and, if given, the
    swing torque limit (N m) of both swing actuators."""
    model = load_model("blipm")
    params = BLIPMParams.from_model(model)
    for joint in ("hip_left", "hip_right"):
        model.dof_damping[model.joint(joint).dofadr[0]] = params.swing_damping
    if swing_torque_limit is not None:
        limit = float(swing_torque_limit)
        if not math.isfinite(limit) or limit <= 0:
            raise ValueError(f"swing_torque_limit must be a positive number, got {limit}")
        for actuator in ("swing_left", "swing_right"):
            model.actuator_forcerange[model.actuator(actuator).id] = (-limit, limit)
    return model


def single_support_force(params: BLIPMParams, x: float, foot: float) -> float:
    """Horizontal leg force on the mass at ``x`` over the stance foot at ``foot`` (Eq. 1)."""
    return params.weight / params.height * (x - foot)


def double_support_force(params: BLIPMParams, x: float, foot_a: float, foot_b: float) -> float:
    """Net horizontal force of both legs in double support (Fig. 2, Eq. 3), world frame.

    The vertical load of the rear foot falls linearly from 1 where the front leg is at l_max to
    0 where the rear leg is; each leg's horizontal force is its load times ``(x - foot) / y0``.
    """
    rear, front = (foot_a, foot_b) if foot_a <= foot_b else (foot_b, foot_a)
    x_max = params.x_max
    total = max(2.0 * x_max - (front - rear), 1e-12)  # L_tot
    share = min(max((rear + x_max - x) / total, 0.0), 1.0)
    return params.weight / params.height * (share * (x - rear) + (1.0 - share) * (x - front))


def single_support_spring(params: BLIPMParams, foot: float) -> tuple[float, float]:
    """Eq. 1 as a spring on the slide: (stiffness N/m, reference m) with
    ``-stiffness * (x - reference) = single_support_force``."""
    return -params.weight / params.height, foot


def double_support_spring(params: BLIPMParams, foot_a: float, foot_b: float) -> tuple[float, float]:
    """Eq. 3 as a spring on the slide: stiffness ``-(m g / y0)(1 - L_step / L_tot)``, reference
    the mid-stance ``x_mid``; equals :func:`double_support_force` inside the feasible range."""
    step = abs(foot_b - foot_a)
    total = max(2.0 * params.x_max - step, 1e-12)
    return -params.weight / params.height * (1.0 - step / total), 0.5 * (foot_a + foot_b)
