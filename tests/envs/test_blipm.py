"""bLIPM environments: model parameters, Eq. 3/5/7 against the MuJoCo simulation, events, pushes
(the API, determinism, pickling and input checks: ``test_conformance.py``)."""

import math
import pickle

import numpy as np
import pytest

from bobgym.envs.base import ForcePulse
from bobgym.envs.blipm import BLIPMStandEnv, BLIPMWalkEnv
from bobgym.envs.blipm.controller import double_support_energy, total_energy
from bobgym.envs.blipm.model import (
    BLIPMParams,
    double_support_force,
    double_support_spring,
    load_blipm_model,
    single_support_force,
    single_support_spring,
)


def _env(**kwargs):
    return BLIPMWalkEnv(random_pushes=False, **kwargs)


def _double_state(x, v, feet):
    return {"phase": "double", "x": x, "v": v, "feet": feet}


def test_parameters_come_from_the_mjcf():
    model = load_blipm_model()
    p = BLIPMParams.from_model(model)
    assert p.mass == pytest.approx(50.0)
    assert (p.gravity, p.height, p.leg_max_length) == pytest.approx((9.81, 0.8, 1.0))
    assert (p.swing_inertia, p.swing_stiffness, p.swing_damping_ratio) == (2.4, 726.0, 0.5)
    assert p.x_max == pytest.approx(0.6)
    r = 2 * 2.4 * math.sqrt(726 / 2.4) * 0.5  # Eq. 2: r = 2 J omega0 b
    assert model.dof_damping[model.joint("hip_left").dofadr[0]] == pytest.approx(r)
    limited = load_blipm_model(swing_torque_limit=300.0)
    assert tuple(limited.actuator_forcerange[0]) == (-300.0, 300.0)
    with pytest.raises(ValueError, match="swing_torque_limit"):
        load_blipm_model(swing_torque_limit=-1.0)


def test_leg_forces_are_eq1_and_eq3():
    p = BLIPMParams.from_model(load_blipm_model())
    step = 0.9
    total = 2 * p.x_max - step
    stiffness, reference = double_support_spring(p, 0.2, 0.2 + step)
    for x in np.linspace(step - p.x_max, p.x_max, 7):
        eq3 = p.weight / p.height * (1 - step / total) * (x - step / 2)
        assert double_support_force(p, x, 0.0, step) == pytest.approx(eq3, abs=1e-9)
        assert double_support_force(p, -x, 0.0, -step) == pytest.approx(-eq3, abs=1e-9)
        assert -stiffness * (x + 0.2 - reference) == pytest.approx(eq3, abs=1e-9)
    stiffness, reference = single_support_spring(p, 0.3)
    assert -stiffness * (0.5 - reference) == pytest.approx(single_support_force(p, 0.5, 0.3))
    assert single_support_force(p, 0.5, 0.3) == pytest.approx(50 * 9.81 / 0.8 * 0.2)


def test_eq3_equilibrium_and_sway():
    env = _env(frame_skip=10)
    step = 0.9
    stay = np.array([0.0, 1.0])
    env.reset(
        seed=0, options={"push": [], "initial_state": _double_state(step / 2, 0.0, (0, step))}
    )
    for _ in range(100):
        _, _, terminated, _, info = env.step(stay)
    assert info["x"] == pytest.approx(step / 2, abs=1e-12)  # equilibrium at mid-stance
    amplitude = 0.05
    env.reset(
        seed=0,
        options={"push": [], "initial_state": _double_state(step / 2 + amplitude, 0, (0, step))},
    )
    xs, phases = [], []
    for _ in range(400):  # 4 s
        _, _, terminated, _, info = env.step(stay)
        xs.append(info["x"] - step / 2)
        phases.append(info["phase"])
        assert not terminated
    xs = np.array(xs)
    assert set(phases) == {"double"}  # swaying is standing: no lift-off
    assert xs.max() == pytest.approx(amplitude, rel=1e-2)
    assert xs.min() == pytest.approx(-amplitude, rel=1e-2)
    p = env.params
    omega = math.sqrt(p.gravity / p.height * (step / (2 * p.x_max - step) - 1))  # Eq. 3
    crossings = np.flatnonzero(np.diff(np.sign(xs)) != 0)
    half_period = np.diff(crossings).mean() * env.dt
    assert half_period == pytest.approx(math.pi / omega, rel=1e-2)


@pytest.mark.parametrize(
    "x_now, x_t, v, fraction", [(0.2, 0.55, 1.0, 0.6), (0.3, 0.5, 1.3, 1.0), (0.1, 0.3, 0.5, 0.8)]
)
def test_eq5_energy_change_over_double_support(x_now, x_t, v, fraction):
    env = _env(frame_skip=2000)  # one env step: the lift-off point is fixed at its start
    p = env.params
    step = x_now + x_t
    env.reset(seed=0, options={"push": [], "initial_state": _double_state(x_now, v, (0, step))})
    d = fraction * (p.x_max - x_now)
    _, _, _, _, info = env.step(np.array([0.0, 2 * fraction - 1]))
    liftoff = next(e for e in info["events"] if e["type"] == "liftoff")
    simulated = 0.5 * p.mass * (liftoff["v"] ** 2 - v**2)
    expected = double_support_energy(p, x_now, x_t, liftoff["x"] - x_now)
    assert abs(liftoff["x"] - x_now - d) < 2e-3  # lifted off within a physics step of D
    assert simulated == pytest.approx(expected, rel=1e-2)
    assert abs(expected) > 1.0  # a real energy change, not 0 = 0


def test_eq7_energy_change_double_then_single_support():
    env = _env(frame_skip=1)
    p = env.params
    x_now, step, v, d = 0.3, 0.8, 1.2, 0.15
    env.reset(seed=0, options={"push": [], "initial_state": _double_state(x_now, v, (0, step))})
    fraction = d / (p.x_max - x_now)
    end = p.x_max  # D_max from the hind foot (behind the front foot: no touch-down)
    xs, vs = [x_now], [v]
    lifted = False
    while xs[-1] < end:
        obs, _, terminated, _, info = env.step(np.array([1.0, 2 * fraction - 1]))
        assert not terminated
        if not lifted:  # keep the commanded lift-off point fixed
            remaining = x_now + d - info["x"]
            fraction = max(remaining, 0.0) / (p.x_max - info["x"])
        lifted = lifted or info["phase"] == "single"
        xs.append(info["x"])
        vs.append(info["v"])
    assert lifted and info["step_count"] == 0
    v_end = np.interp(end, xs, vs)
    simulated = 0.5 * p.mass * (v_end**2 - v**2)
    expected = total_energy(p, x_now, step, d)
    assert simulated == pytest.approx(expected, rel=1e-2)
    assert abs(expected) > 1.0


def test_mirrored_run_is_the_mirror_image():
    def run(sign):
        env = _env(frame_skip=5)
        state = {"phase": "single", "x": 0.0, "v": sign * 1.1, "feet": (0.0, -sign * 0.6)}
        obs, _ = env.reset(
            seed=3,
            options={
                "target_speed": sign * 1.1,
                "push": [ForcePulse(200.0, sign, 0.1, 1.0)],
                "initial_state": dict(state, stance="left"),
            },
        )
        xs = []
        for k in range(600):
            action = np.array([math.sin(0.05 * k), math.cos(0.03 * k)])
            obs, _, terminated, _, info = env.step(action)
            xs.append((info["x"], info["v"], *info["feet"], obs[0], obs[3]))
            if terminated:
                break
        return np.array(xs), info["step_count"]

    forward, steps = run(1.0)
    backward, back_steps = run(-1.0)
    assert steps > 3 and back_steps == steps
    sign = np.array([-1, -1, -1, -1, 1, 1])  # world x, v, feet flip; x_now, L_step do not
    np.testing.assert_allclose(backward, forward * sign, atol=1e-9)


def test_fall_is_detected():
    env = _env(frame_skip=10, swing_torque_limit=5.0)  # too weak to swing the leg in time
    env.reset(seed=0, options={"target_speed": 1.25, "push": []})
    for _ in range(300):
        _, reward, terminated, truncated, info = env.step(np.array([0.0, 1.0]))
        if terminated:
            break
    assert terminated and not truncated and info["fell"]
    assert any(e["type"] == "fall" for e in info["events"])
    assert abs(info["x_now"]) >= env.params.x_max - 0.02  # the stance leg at l_max
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))


def test_touchdown_rules():
    env = _env(frame_skip=1)
    p = env.params
    # behind upright: no touch-down even with the swing leg on target
    state = {"phase": "single", "x": -0.2, "v": 0.3, "feet": (0.0, -0.2 + 0.8 * 0.75)}
    env.reset(seed=0, options={"push": [], "target_speed": 0.3, "initial_state": state})
    _, _, _, _, info = env.step(np.array([2 * 0.6 / p.x_max - 1, 1.0]))
    assert info["phase"] == "single"
    # past upright with the leg within 1 deg of its target: touch-down at once
    state = {"phase": "single", "x": 0.1, "v": 1.0, "feet": (0.0, 0.1 + 0.4)}
    env.reset(seed=0, options={"push": [], "target_speed": 1.0, "initial_state": state})
    _, _, _, _, info = env.step(np.array([2 * 0.4 / p.x_max - 1, 1.0]))
    assert info["phase"] == "double" and info["step_count"] == 1
    assert info["L_step"] == pytest.approx(0.5, abs=1e-3)


def test_bad_input_is_a_clear_error():
    env = _env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="out of range"):
        env.reset(options={"target_speed": 7.0})
    with pytest.raises(ValueError, match="out of range"):
        env.reset(options={"speed_schedule": [(1.0, -9.0)]})
    with pytest.raises(ValueError, match="finite"):
        env.reset(options={"target_speed": float("nan")})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"target_sped": 1.0})
    with pytest.raises(ValueError, match="unknown reset option"):
        BLIPMStandEnv().reset(options={"target_speed": 1.0})
    with pytest.raises(ValueError, match="stance_length"):
        BLIPMWalkEnv(stance_length=0.3)


def test_push_defaults_are_body_weights_in_newtons():
    """The paper's pushes are in % bw; the env's are in N, converted with the MJCF's m g."""
    weight = BLIPMParams.from_model(load_blipm_model()).weight
    assert weight == pytest.approx(490.5)
    for cls, bw in ((BLIPMWalkEnv, 0.6), (BLIPMStandEnv, 1.5)):
        env = cls()
        assert env.push_schedule.magnitude == (0.0, bw * weight)
        assert f"{bw * weight:g}".rstrip("0") in cls.__doc__ and env.push_schedule.interval is None


def test_one_random_push_per_episode_and_exact_pushes_replace_it():
    env = BLIPMStandEnv(push_onset_range=(0.1, 0.2))
    _, info = env.reset(seed=1)
    assert info["push_force"] == 0.0 and not info["push_active"]
    (pulse,) = env.pulses
    assert 0.1 <= pulse.onset <= 0.2 and pulse.duration == 0.1
    forces = [env.step(np.array([0.0, 1.0]))[4]["push_force"] for _ in range(50)]
    assert len(env.pulses) == 1
    assert np.count_nonzero(forces) == 10 and {abs(f) for f in forces if f} == {pulse.magnitude}
    push = {"magnitude": 100.0, "direction": -1, "duration": 0.05, "onset": 0.0}
    _, info = env.reset(seed=1, options={"push": push})
    assert env.pulses == (ForcePulse(100.0, -1.0, 0.05, 0.0),)
    assert env.step(np.zeros(2))[4]["push_force"] == -100.0
    env.reset(seed=1, options={"push": []})
    assert env.pulses == ()
    env.reset(seed=1, options={"random_pushes": False})
    assert env.pulses == ()


def test_stand_env_pickles_with_its_arguments():
    env = BLIPMStandEnv(push_magnitude_range=(10.0, 20.0), stance_length=1.0)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.push_schedule.magnitude == (10.0, 20.0)
    assert clone.reset(seed=0)[1]["feet"] == env.reset(seed=0)[1]["feet"] == (-0.5, 0.5)
