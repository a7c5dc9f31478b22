"""Ground truth from a given state: the footed LIP's closed forms, the stance check, bad input."""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bobgym.cli import main
from bobgym.labelers.analysis.lip import lip_params_from_model
from bobgym.labelers.model.contact import FootParams
from bobgym.labelers.push_boundary import PushConfig, load_push_boundary, run_push
from bobgym.labelers.state import Pulse, StateLabeler
from bobgym.models import load_model
from bobgym.models.posture import stand

T = 0.1  # s, the protocol's pulse


@pytest.fixture(scope="module")
def lip():
    return StateLabeler("lip")


def _lip_constants():
    model = load_model("lip")
    p, foot = lip_params_from_model(model), FootParams.from_model(model)
    mass = float(model.body_subtreemass[model.body("com").id])
    return mass, p.omega, -foot.hl, foot.fl - foot.hl


def lip_impulse(x0: float, direction: int) -> float:
    """J* of the LIP at rest at x0: with the COP on the far edge p from t = 0 the pulse F gives
    x(T) - p + F/(m w^2) = (x0 - p + F/(m w^2)) cosh(w T), v(T) = w (...) sinh(w T); Eq. 15
    (the XCoM x + v / w on the edge) then bounds F: F* = m w^2 |p - x0| e^(wT) / (e^(wT) - 1)."""
    mass, w, lo, hi = _lip_constants()
    edge = hi if direction > 0 else lo
    e = math.exp(w * T)
    return mass * w**2 * abs(edge - x0) * e / (e - 1) * T


@pytest.mark.parametrize("x0", [0.0, 0.06, -0.04])
@pytest.mark.parametrize("direction", [1, -1])
def test_lip_push_boundary_is_its_closed_form(lip, x0, direction):
    res = lip.push_point(np.array([x0]), direction, T)
    assert res.status == "ok"
    assert direction * res.value == pytest.approx(lip_impulse(x0, direction), rel=1e-3)


def test_lip_ray_margin_is_its_closed_form(lip):
    """(x, s v) recovers iff its XCoM x + s v / w lies on the foot (Eq. 15)."""
    _, w, lo, hi = _lip_constants()
    x, v = 0.02, 0.2
    m = lip.margin(np.array([x]), np.array([v]))
    assert (m.status_min, m.status_max) == ("ok", "ok")
    assert m.s_max == pytest.approx((hi - x) * w / v, rel=1e-3)
    assert m.s_min == pytest.approx((lo - x) * w / v, rel=1e-3)
    assert m.balanced and m.com_velocity == pytest.approx(v)
    assert m.velocity_margin == pytest.approx(min(1 - m.s_min, m.s_max - 1) * v)


def test_a_ray_end_that_fails_the_recheck_is_polished_inwards(monkeypatch):
    """An optimum that fails the re-check gives way to a verified recovery 1 % of its scale
    inwards (a smaller interval: the label errs towards falling), status ok."""
    lab = StateLabeler("lip")
    solve = lab._solve

    def failing(tr, r0, rd0, sign, *args, **kwargs):
        res = solve(tr, r0, rd0, sign, *args, **kwargs)
        if sign != 0.0:  # the extreme's solves "fail" their re-check; the polish is real
            res.status, res.value = "failed_check", None
        return res

    monkeypatch.setattr(lab, "_solve", failing)
    _, w, lo, hi = _lip_constants()
    x, v = 0.02, 0.2
    m = lab.margin(np.array([x]), np.array([v]))
    s_hi, s_lo = (hi - x) * w / v, (lo - x) * w / v
    assert (m.status_min, m.status_max) == ("ok", "ok")
    assert m.s_max == pytest.approx(0.99 * s_hi, rel=1e-3)
    assert m.s_min == pytest.approx(s_lo + 0.01 * abs(s_lo), rel=1e-3)


def test_lip_known_pulse_decides_a_state_at_rest(lip):
    f_star = lip_impulse(0.0, 1) / T
    inside = lip.margin(np.array([0.0]), np.array([0.0]), Pulse(0.97 * f_star, T, "com"))
    outside = lip.margin(np.array([0.0]), np.array([0.0]), Pulse(1.03 * f_star, T, "com"))
    assert inside.at_rest and inside.balanced is True
    assert outside.balanced is not True


def test_push_dataset_round_trip(tmp_path):
    out = tmp_path / "lip.push.parquet"
    summary = run_push(PushConfig("lip", max_points=2), out=out)
    boundary = load_push_boundary(out, "lip")
    assert boundary.duration == T and boundary.body == "com" and boundary.lean_joint == "lip_x"
    j = boundary.impulse(0.0, 1)
    assert j == pytest.approx(lip_impulse(0.0, 1), rel=1e-3)
    assert len(boundary.points) == summary["solves"] == 8
    again = run_push(PushConfig("lip", max_points=2), out=out)  # resumes: nothing re-solved
    assert again["points"] == summary["points"]
    with pytest.raises(ValueError, match="another protocol"):
        run_push(PushConfig("lip", duration=0.2, max_points=2), out=out)
    with pytest.raises(ValueError, match="unknown body 'nose'"):
        PushConfig("lip", body="nose")


@pytest.fixture(scope="module")
def flat():
    return StateLabeler("flat")


def test_flat_recovers_from_home_and_bad_states_are_refused(flat):
    m = flat.mjmodel
    data = mujoco.MjData(m)
    stand(m, data)
    qpos, qvel = data.qpos.copy(), np.zeros(m.nv)
    assert flat.recover(qpos, qvel).status == "ok"
    with pytest.raises(ValueError, match="qpos of 7"):
        flat.stance_state(qpos[:-1], qvel)
    with pytest.raises(ValueError, match="non-finite"):
        flat.stance_state(np.where(np.arange(m.nq) == 3, np.nan, qpos), qvel)
    lifted = qpos.copy()
    lifted[m.joint("footz").qposadr[0]] += 0.02
    with pytest.raises(ValueError, match="outside the stance: the foot is 20.0 mm"):
        flat.stance_state(lifted, qvel)
    with pytest.raises(ValueError, match="contact mode 4 not in"):
        flat.stance_state(qpos, qvel, mode=4)
    with pytest.raises(ValueError, match="acts on 'trunk', not 'head'"):
        flat.recover(qpos, qvel, Pulse(10.0, 0.1, "head"))
    with pytest.raises(ValueError, match="unknown body 'nose'"):
        StateLabeler("flat", body="nose")


def test_label_command_writes_margins_and_refuses_bad_states(tmp_path, capsys):
    states = tmp_path / "states.parquet"
    pq.write_table(pa.table({"qpos": [[0.02], [0.0]], "qvel": [[0.2], [0.0]]}), states)
    out = tmp_path / "margins.parquet"
    assert main(["label", "--model", "lip", "--states", str(states), "--out", str(out),
                 "--json"]) == 0  # fmt: skip
    rows = pq.read_table(out).to_pylist()
    assert [r["balanced"] for r in rows] == [True, True] and rows[1]["at_rest"]
    capsys.readouterr()
    bad = tmp_path / "bad.parquet"
    pq.write_table(pa.table({"qpos": [[0.0, 1.0]], "qvel": [[0.0]]}), bad)
    out2 = tmp_path / "none.parquet"
    assert main(["label", "--model", "lip", "--states", str(bad), "--out", str(out2)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "state 0" in err and "qpos of 1" in err
    assert not out2.exists()
    spent = tmp_path / "spent.parquet"
    assert main(["label", "--model", "lip", "--states", str(states), "--out", str(spent),
                 "--max-solve-s", "1e-6", "--json"]) == 0  # fmt: skip
    row = pq.read_table(spent).to_pylist()[0]
    assert (row["status_min"], row["status_max"], row["balanced"]) == ("max_time", "max_time", None)
    assert main(["label", "--model", "lip", "--states", str(states), "--max-solve-s", "0"]) == 2
    assert "max_solve_s must be > 0" in capsys.readouterr().err


def test_the_grid_starts_from_the_env_s_own_lean():
    """The push grid's posture at x~ is the state ``env.reset(options={"joints": ...})`` gives
    (what bobgym evaluate starts from), and a lean beyond the bracket is not on the grid."""
    import gymnasium as gym

    from bobgym.labelers.push_boundary import LEAN_JOINTS, grid
    from bobgym.models.posture import lean_for_com

    model = load_model("flat")
    env = gym.make("bobgym:FlatFootStand-v0", random_pushes=False, reset_noise_scale=0.0)
    assert LEAN_JOINTS["whole_body"] == env.unwrapped.LEAN_JOINT
    for x, lean in grid(PushConfig("flat", max_points=3))[1]:
        _, info = env.reset(seed=0, options={"joints": {"ankle": lean}})
        assert info["com"][0] == pytest.approx(x, abs=2e-5)
    assert lean_for_com(model, "ankle", 2.0, (-0.3, 0.3)) is None


def test_the_trunk_bound_is_the_trunk_s_world_pitch_and_bad_bounds_are_refused(tmp_path, capsys):
    """The variant's path row is MuJoCo's trunk pitch at random postures, within +-the bound."""
    import casadi as ca

    from bobgym.labelers.ocp.from_state import StateProblem
    from bobgym.models.posture import pitch

    lab = StateLabeler("flat", trunk_pitch=0.5)
    problem = StateProblem(lab.base, trunk_pitch=lab.trunk_pitch)
    q, qd, qdd = (ca.SX.sym(n, problem.nv) for n in ("q", "qd", "qdd"))
    c = problem.path(q, qd, qdd)
    row = c.names.index("trunk pitch")
    assert (c.lb[row], c.ub[row]) == (-0.5, 0.5)
    trunk = ca.Function("trunk", [q], [c.stacked()[row]])
    m, data = lab.mjmodel, mujoco.MjData(lab.mjmodel)
    lo, hi = lab.base.q_bounds()
    rng = np.random.default_rng(0)
    for _ in range(5):
        r = rng.uniform(lo, hi)
        data.qpos[:] = lab.base.stance.full(r, np.zeros_like(r))[0]
        mujoco.mj_kinematics(m, data)
        value = float(trunk(np.concatenate([r, [1.0, 0.0]])))
        assert value == pytest.approx(pitch(data.body("trunk").xmat), abs=1e-9)
    with pytest.raises(ValueError, match="has no trunk"):
        StateLabeler("lip", trunk_pitch=0.5)
    with pytest.raises(ValueError, match=r"in \(0, pi\]"):
        StateLabeler("flat", trunk_pitch=0.0)
    states = tmp_path / "states.parquet"
    states.touch()  # exists: the bound is refused before the file is read
    assert main(["label", "--model", "lip", "--states", str(states), "--trunk-pitch", "30"]) == 2
    assert "has no trunk" in capsys.readouterr().err


def test_a_trunk_bound_keeps_the_optimum_from_folding(flat):
    """From home with the hips and trunk flexing forward, the unbounded forward end folds the
    trunk past 60 deg; with the 60 deg bound the optimum (its motion on the re-check grid) keeps
    to it and the end is smaller. The motion starts at the state, scaled by the end."""
    from bobgym.models.posture import pitch

    m = flat.mjmodel
    data = mujoco.MjData(m)
    stand(m, data)
    qvel = np.zeros(m.nv)
    qvel[m.joint("hip").dofadr[0]] = qvel[m.joint("torso").dofadr[0]] = 0.5
    qvel[m.joint("ankle").dofadr[0]] = -0.3
    bounded = StateLabeler("flat", trunk_pitch=math.radians(60))
    ends = []
    for lab in (flat, bounded):
        margin, rays = lab.ray(data.qpos.copy(), qvel)
        assert margin.status_max == "ok"
        rec = lab.motion(rays.hi, "max")
        assert rec.qpos[0] == pytest.approx(data.qpos, abs=1e-6)
        assert rec.value == pytest.approx(margin.s_max * margin.com_velocity, rel=1e-6)
        trunk = []
        for qpos in rec.qpos:
            data.qpos[:] = qpos
            mujoco.mj_kinematics(m, data)
            trunk.append(pitch(data.body("trunk").xmat))
        stand(m, data)
        ends.append((margin.s_max, max(trunk)))
    (free, free_pitch), (cut, cut_pitch) = ends
    assert free_pitch > math.radians(60) >= cut_pitch - 1e-3
    assert cut < free
    with pytest.raises(ValueError, match="ok solve"):
        flat.motion(replace(rays.hi, status="max_iter"), "max")
    with pytest.raises(ValueError, match="whole-body models only"):
        StateLabeler("lip").motion(rays.hi, "max")
