"""The Parietti-Geyer controller (Eqs. 4-8), steady walking, the Fig. 5 runs and the CLI."""

import math

import numpy as np
import pytest

from bobgym.envs.blipm import BLIPMWalkEnv
from bobgym.envs.blipm.controller import (
    ReactiveBalanceController,
    double_support_energy,
    double_support_length,
    required_energy_change,
    swing_target,
    total_energy,
)
from bobgym.envs.blipm.model import BLIPMParams, double_support_force, load_blipm_model
from bobgym.evaluation import blipm_fig5 as ex

P = BLIPMParams.from_model(load_blipm_model())


def _quad(f, a, b, n=20001):
    xs = np.linspace(a, b, n)
    return np.trapezoid([f(x) for x in xs], xs)


def test_eq5_and_eq7_are_integrals_of_the_leg_forces():
    for x_now, x_t, d in [(0.2, 0.5, 0.3), (0.1, 0.2, 0.5), (0.35, 0.6, 0.25)]:
        step = x_now + x_t
        work = _quad(lambda x, s=step: double_support_force(P, x, 0.0, s), x_now, x_now + d)
        assert double_support_energy(P, x_now, x_t, d) == pytest.approx(work, rel=1e-6)
    x_now, step, d = 0.25, 0.8, 0.2
    ds = _quad(lambda x: double_support_force(P, x, 0.0, step), x_now, x_now + d)
    ss = _quad(lambda x: P.weight / P.height * (x - step), x_now + d, P.x_max)
    assert total_energy(P, x_now, step, d) == pytest.approx(ds + ss, rel=1e-6)


def test_required_energy_change_eq4():
    assert required_energy_change(P, 1.0, 1.5) == pytest.approx(0.5 * 50 * (2.25 - 1.0))
    assert required_energy_change(P, 1.0, -0.5) == pytest.approx(0.5 * 50 * (-0.25 - 1.0))
    assert required_energy_change(P, -1.0, -1.5) == pytest.approx(0.5 * 50 * (2.25 - 1.0))
    assert required_energy_change(P, 0.8, 0.0) == pytest.approx(-0.5 * 50 * 0.64)


@pytest.mark.parametrize("x_now", [0.05, 0.24, 0.4, 0.55])
def test_swing_target_eq6_root_and_clipping(x_now):
    d_max = P.x_max - x_now
    e_max = double_support_energy(P, x_now, 0.0, d_max)
    grid = np.linspace(0, P.x_max, 2001)
    e_min = min(double_support_energy(P, x_now, u, d_max) for u in grid)
    for energy in np.linspace(e_min, e_max, 9)[1:-1]:
        x_t = swing_target(P, x_now, energy)
        assert double_support_energy(P, x_now, x_t, d_max) == pytest.approx(energy, abs=1e-7)
    assert swing_target(P, x_now, e_max + 10) == 0.0  # max propulsion
    x_t_min = swing_target(P, x_now, e_min - 10)  # max braking
    assert double_support_energy(P, x_now, x_t_min, d_max) == pytest.approx(e_min, abs=1e-3)
    targets = [swing_target(P, x_now, e) for e in np.linspace(e_min, e_max, 20)]
    assert np.all(np.diff(targets) <= 1e-12)  # monotonic (Sec. III-A)


@pytest.mark.parametrize("x_now, step", [(0.1, 0.8 * 0.6), (0.3, 0.7), (0.2, 0.9)])
def test_double_support_length_eq8_root_and_clipping(x_now, step):
    d_max = P.x_max - x_now
    e_lo, e_hi = total_energy(P, x_now, step, 0.0), total_energy(P, x_now, step, d_max)
    assert e_lo < e_hi  # min at D = 0, max at D = D_max (Fig. 4B)
    for energy in np.linspace(e_lo, e_hi, 7)[1:-1]:
        d = double_support_length(P, x_now, step, energy)
        assert 0 < d < d_max
        assert total_energy(P, x_now, step, d) == pytest.approx(energy, abs=1e-7)
    assert double_support_length(P, x_now, step, e_lo - 1) == 0.0
    assert double_support_length(P, x_now, step, e_hi + 1) == pytest.approx(d_max)


def _walk(v_target, seconds=15.0):
    env = BLIPMWalkEnv(frame_skip=1, random_pushes=False)
    s = math.copysign(1.0, v_target)
    state = {"phase": "single", "x": 0.0, "v": v_target, "feet": (0.0, -s * P.x_max)}
    options = {"target_speed": v_target, "push": [], "initial_state": dict(state, stance="left")}
    return ex.run_controlled(env, seconds, options)


def test_steady_walking_at_target_speed_within_2_percent():
    traj = _walk(1.25)
    assert not traj.fell
    late = traj.time >= 5.0
    mean = (traj.x[late][-1] - traj.x[late][0]) / (traj.time[late][-1] - traj.time[late][0])
    assert mean == pytest.approx(1.25, rel=0.02)
    steps = [e for e in traj.events if e["type"] == "touchdown"]
    assert len(steps) > 20


def test_controller_mirrored_run_is_the_mirror_image():
    forward, backward = _walk(1.0, 5.0), _walk(-1.0, 5.0)
    np.testing.assert_allclose(backward.x, -forward.x, atol=1e-9)
    np.testing.assert_allclose(backward.v, -forward.v, atol=1e-9)
    np.testing.assert_array_equal(backward.double_support, forward.double_support)


def test_controller_action_is_normalised():
    controller = ReactiveBalanceController(P)
    obs = np.array([0.1, 1.0, 1.25, 0.0, 0.0, 1.0, 0.0, 0.0])
    action = controller(obs)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1)
    assert action[1] == 1.0  # single support plans with D = D_max
