"""The replay tracker: rigid-contact inverse dynamics of the labeler's own model, as a QP."""

import mujoco
import numpy as np
import pytest

from bobgym.evaluation.tracking import COP_MARGIN, StanceTracker
from bobgym.labelers.bob import make_problem
from bobgym.labelers.model.contact import cop_limit_surfaces
from bobgym.labelers.model.stance import ROOT
from bobgym.models import load_model


@pytest.fixture(scope="module", params=["flat", "segmented"])
def setup(request):
    name = request.param
    problem = make_problem(name)
    model = load_model(name)
    return problem, model, StanceTracker(problem, model)


def sample(problem, model, tracker, seed):
    """A crouched stance state near home, a mild acceleration (COP near the ankle), and MuJoCo
    data in that state."""
    rng = np.random.default_rng(seed)
    r = np.zeros(problem.nv)
    r[problem.index("knee")], r[problem.index("ankle")] = 0.2, -0.1
    rd = 0.05 * rng.standard_normal(problem.nv)
    rdd = 0.2 * rng.standard_normal(problem.nv)
    if problem.segmented:  # foot and toe flat and at rest
        for name in ("theta1", "toe"):
            r[problem.index(name)] = rd[problem.index(name)] = rdd[problem.index(name)] = 0.0
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = tracker.mujoco_state(r, rd)
    mujoco.mj_forward(model, data)
    return r, rd, rdd, data


def test_on_the_reference_the_controls_are_the_labelers_torques(setup):
    problem, model, tracker = setup
    r, rd, rdd, data = sample(problem, model, tracker, seed=0)
    got_r, got_rd = tracker.state(data, (r, rd, rdd))
    np.testing.assert_allclose(got_r, r, atol=1e-12)
    np.testing.assert_allclose(got_rd, rd, atol=1e-12)
    o = problem.quantities(r=r, rd=rd, rdd=rdd)
    assert abs(float(o["px"])) < 0.05  # inside
    ctrl = tracker.control(data, (r, rd, rdd))
    tau = np.array(o["tau"]).ravel()[tracker.actuated]
    np.testing.assert_allclose(ctrl, tau / tracker.gear, atol=1e-6)
    np.testing.assert_allclose(tracker.rdd, rdd, atol=1e-8)


def test_a_far_reference_gets_the_nearest_acceleration_with_the_cop_inside(setup):
    problem, model, tracker = setup
    r, rd, rdd, data = sample(problem, model, tracker, seed=1)
    far = r.copy()
    far[problem.index("ankle")] += 0.5  # a 0.5 rad ankle error asks for a huge ankle torque
    tracker.control(data, (far, rd, rdd))
    o = problem.quantities(r=r, rd=rd, rdd=tracker.rdd)
    px, fz = float(o["px"]), float(o["fy"])
    lo, hi = -problem.foot.hl, problem.foot.fl - problem.foot.hl
    if problem.segmented:  # the foot is flat: its limits are the flat ones up to the toe
        lo, hi = (float(v) for v in cop_limit_surfaces(0.0, float(o["t2"]), problem.foot))
    assert lo + COP_MARGIN - 1e-6 <= px <= hi - COP_MARGIN + 1e-6
    assert fz > 0 and tracker.rdd[problem.index("ankle")] > 0  # it still turns the right way


def test_the_toe_presses_only_on_the_ground_and_lifts_no_more_than_its_weight(setup):
    problem, model, tracker = setup
    r, rd, rdd, data = sample(problem, model, tracker, seed=2)
    root_z = int(model.joint(ROOT[1]).qposadr[0])
    data.qpos[root_z] -= 1e-4  # the sole 0.1 mm into the ground: every sole point touches
    mujoco.mj_forward(model, data)
    lo, hi = tracker.torque_limits(data)
    want_lo, want_hi = problem.strength.limits(data.qpos, data.qvel)
    np.testing.assert_array_equal(lo, want_lo)
    if not problem.segmented:
        np.testing.assert_array_equal(hi, want_hi)
        return
    toe = [model.actuator(a).name for a in range(model.nu)].index("toe")
    body = model.body("toe")
    weight = body.mass[0] * 9.81 * np.hypot(body.ipos[0], body.ipos[2])  # 7.3e-3 N m
    assert want_hi[toe] > 1.0 and hi[toe] == pytest.approx(weight, rel=1e-6)
    np.testing.assert_array_equal(np.delete(hi, toe), np.delete(want_hi, toe))
    lift = r.copy()
    lift[problem.index("toe")] += 0.3  # a reference 0.3 rad above the toe asks to lift it
    ctrl = tracker.control(data, (lift, rd, rdd))
    assert ctrl[toe] * tracker.gear[toe] <= weight + 1e-12
    data.qpos[root_z] += 0.01  # 1 cm above the ground: the toe may not press any more
    mujoco.mj_forward(model, data)
    lo, _ = tracker.torque_limits(data)
    assert want_lo[toe] < -1.0 and lo[toe] == pytest.approx(-weight, rel=1e-6)
