"""The two-legged stepping problems against the merged-leg standing model, and their options."""

from __future__ import annotations

import mujoco
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bobgym import catalogue
from bobgym.labelers import steppability as st
from bobgym.labelers.bob import TRANSCRIPTION
from bobgym.labelers.ocp.stepping import PIN_SLACK, PIN_TOL, StepProblem
from bobgym.labelers.ocp.transcription import KNOTS_ONLY_BAND, Transcription
from bobgym.labelers.ocp.wholebody import WholeBodyProblem
from bobgym.models import load_model
from bobgym.models.posture import home_com

ARMS = ("shoulder", "elbow", "wrist")


def _locked(model) -> tuple[str, ...]:
    names = (model.joint(j).name for j in range(model.njnt))
    return tuple(n for n in names if n.startswith(ARMS))


def _merged_to_two_legs(w: np.ndarray, merged: WholeBodyProblem, pr: StepProblem) -> np.ndarray:
    """A merged-leg trajectory as the two-legged one: both legs at the merged leg's angles, arms
    at 0, the load shared evenly, the time normalised by the 3 s horizon."""
    q = w.reshape(-1, 3, merged.nv)
    out = np.zeros((q.shape[0], 3, pr.nv))
    for k, name in enumerate(pr.coordinate_names):
        base = name[:-2] if name[-2:] in ("_r", "_l") else name
        if base in merged.coordinate_names:
            out[:, :, k] = q[:, :, merged.coordinate_names.index(base)] * np.array([1, 3.0, 9.0])
    for name, share in (("load", 0.5), ("friction", 0.0), ("cop", 0.25)):  # the mid-sole COP
        out[:, 0, pr.index(name)] = share
    out[:, 0, pr.index("T")] = pr.fixed_horizon
    return out.ravel()


@pytest.mark.parametrize("direction", ["max", pytest.param("min", marks=pytest.mark.slow)])
def test_double_support_side_by_side_equals_the_merged_leg_bob(direction: str) -> None:
    """Both feet side by side, symmetric legs, arms locked at the sides: the double-support BSB
    at the home COM is the merged-leg flat-foot BoB's (the same subject, the same constraints),
    to 2e-3 m/s (measured: 0.6231 against 0.6221 forward; the solvers' local optima and the
    front foot's margins differ by that much). The two-legged NLP starts from the merged
    optimum."""
    merged = WholeBodyProblem(load_model("flat"))
    options = dict(TRANSCRIPTION[catalogue.WHOLE_BODY])
    tr = Transcription(merged, **options)
    x0, y0 = merged.home_x(), merged.y_home
    ref = tr.solve(x0, y0, direction, None)
    assert ref.status == "ok"
    model = load_model("human_step")
    pr = StepProblem(model, "ds", lock=_locked(model), symmetric=True, final_com="home")
    two = dict(options, regularization=options["regularization"] / pr.fixed_horizon**3)
    two["ipopt"] = {"ipopt.mu_strategy": "adaptive"}
    tr2 = Transcription(pr, **two)
    par = pr.parameters(x0, (0.0, 0.0), 0.0, y=y0)
    free = (np.full(3 * pr.nv, -np.inf), np.full(3 * pr.nv, np.inf))
    sign = st.SIGN[direction]
    res = tr2.solve_state(par, sign, free, _merged_to_two_legs(ref.w, merged, pr))
    assert res.status == "ok", (res.status, res.worst)
    assert res.value == pytest.approx(ref.value, abs=2e-3)


def test_reference_height_of_feet_side_by_side_is_the_standing_models() -> None:
    """The sampled COM height with both feet down side by side: the standing models' 1.12 m."""
    pr = StepProblem(load_model("human_step"), "ds")
    assert pr.reference_height((0.0, 0.0), 0.0) == pytest.approx(1.12, abs=1e-4)


@pytest.mark.parametrize("name", catalogue.model_names(family=catalogue.TWO_LEG))
def test_postures_place_the_other_foot(name: str) -> None:
    """The guesses' static postures: the other foot where asked, the COM where asked."""
    model = load_model(name)
    fl = float(model.numeric("foot_fl").data[0])
    for kind, swing, step in (("ss", (-0.5 * fl, 0.2 * fl), 0.0), ("ds", (0, 0), 1.5 * fl)):
        pr = StepProblem(model, kind)
        x = pr.home_x() + (0.5 * step if kind == "ds" else 0.0)
        r, miss = pr.posture(x, None, swing, step)
        assert miss < 1e-4
        o = pr.quantities(r=r, rd=np.zeros(pr.n_joints), rdd=np.zeros(pr.n_joints),
                          split=np.zeros(3), push=0.0)  # fmt: skip
        rel = np.array(o["ankle_w"]).ravel()[[0, 2]] - pr.ankle0
        want = (step, 0.0) if kind == "ds" else swing
        np.testing.assert_allclose(rel, want, atol=1e-6)


def test_a_ds_chain_walks_out_from_the_support_s_middle_without_the_lean_rule() -> None:
    """One x grid through the home COM for every boundary; the DS chains start at its point
    nearest the support's middle, the others at the home COM. The human's DS states at 0.55 m
    have no posture at the home COM x (over 10 cm short) and one exactly at the middle, with
    the torso-hip coupling; the untied DS problem has no lean rule (the tied one keeps the
    standing BoB's)."""
    cfg = st.StepConfig("human_step", 0.55, boundaries=("ss", "ds"), max_points=2)
    legs = {(b, d): xs for b, d, xs in st.chains(cfg)}
    model = load_model("human_step")
    ds, ss = StepProblem(model, "ds"), StepProblem(model, "ss")
    x0, s = round(ds.home_x(), 6), cfg.grid_spacing()
    k = round(0.275 / s)
    assert k == 12
    for d in ("max", "min"):
        np.testing.assert_allclose(legs["ss", d], [[x0, x0 + s], [x0 - s, x0 - 2 * s]])
        want = [[x0 + k * s, x0 + (k + 1) * s], [x0 + (k - 1) * s, x0 + (k - 2) * s]]
        np.testing.assert_allclose(legs["ds", d], want)
    assert ds.lean_sign(x0 - 0.1) == ds.lean_sign(x0 + 0.1) == 0.0
    tied = StepProblem(model, "ds", symmetric=True)
    assert tied.lean_sign(x0 - 0.01) == ss.lean_sign(x0 - 0.01) == -1.0
    assert tied.lean_sign(x0) == ss.lean_sign(x0) == 1.0
    y = ds.reference_height((0.0, 0.0), 0.55)
    assert ds.posture(ds.home_x(), y, (0.0, 0.0), 0.55, lean=0.0)[1] > 0.1
    r, miss = ds.posture(ds.home_x() + 0.275, y, (0.0, 0.0), 0.55, lean=0.0)
    assert miss < 1e-6
    assert r[ds.feet.index("torso")] * r[ds.feet.index("hip_r")] >= -1e-3


def test_ds_chains_stay_within_the_ds_reach_which_locking_the_arms_shrinks() -> None:
    """No DS state lies outside the COM x extent of the postures with both feet flat at the
    sampled height (the joint ranges, the torso-hip coupling): the chains stop there, and
    beyond it (1 cm) no start posture is found, within it (1 cm) one is. Locked arms cannot
    carry the COM as far either way (the paper: they shrink the DS region in x)."""
    for model, step in (("human_step", 0.55), ("darwin", 0.057)):
        cfg = st.StepConfig(model, step, boundaries=("ds",))
        lo, hi = st.ds_reach(cfg)
        s = cfg.grid_spacing()
        problem = st.make_problem(cfg, "ds")
        y = st.parameters(cfg, problem, 0.0)[1]
        for _, _, (fwd, bwd) in st.chains(cfg):
            assert lo <= min(bwd) < lo + s and hi - s < max(fwd) <= hi, model
        # the start posture's NLP misses the human's rear end: 14 mm short 1 cm inside it
        ends = [hi] if model == "human_step" else [lo, hi]
        for end in ends:
            inward = 0.01 if end == lo else -0.01
            assert problem.posture(end + inward, y, (0.0, 0.0), step, lean=0.0)[1] < 1e-6
            assert problem.posture(end - inward, y, (0.0, 0.0), step, lean=0.0)[1] > 1e-3
        lo_l, hi_l = st.ds_reach(st.StepConfig(model, step, boundaries=("ds",), arms="locked"))
        assert lo < lo_l and hi_l < hi, model
        assert st.summarize(cfg, [], 0.0)["ds_reach_m"] == [lo, hi]  # bobgym steps --json
    ss_only = st.StepConfig("darwin", 0.057, boundaries=("ss",))
    assert st.summarize(ss_only, [], 0.0)["ds_reach_m"] is None


def test_bad_problem_options_are_refused() -> None:
    model = load_model("human_step")
    with pytest.raises(ValueError, match="unknown stepping problem"):
        StepProblem(model, "triple")
    with pytest.raises(ValueError, match="cannot lock"):
        StepProblem(model, "ds", lock=("tail",))
    with pytest.raises(ValueError, match="only the ds problem"):
        StepProblem(model, "ss", symmetric=True)
    with pytest.raises(ValueError, match="min_swing_time"):
        StepProblem(model, "cb1", min_swing_time=2.0)
    with pytest.raises(ValueError, match="final_com"):
        StepProblem(model, "ds", final_com="away")
    for bound in (0.0, 4.0):
        with pytest.raises(ValueError, match="trunk-pitch bound must be in"):
            StepProblem(model, "ss", trunk_pitch=bound)
    with pytest.raises(ValueError, match="needs a whole-body model"):
        st.StepConfig("lip", 0.3, trunk_pitch=1.0)


def test_the_human_s_longest_flat_foot_step_is_the_closed_form_and_short_of_the_paper_s() -> None:
    """Both feet flat, the joint ranges alone: the human's longest step is 2 L sin 20 deg (both
    knees straight, the rear ankle at its 20 deg of dorsiflexion, L the hip-ankle length at
    home), 0.622 m: short of the paper's 0.74 m walking step, measured with the rear heel up.
    DARwIn's ankles (+-90 deg) reach far beyond its 0.057 m step."""
    model = load_model("human_step")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    leg = np.linalg.norm(data.joint("hip_r").xanchor - data.site("ankle_r").xpos)
    dorsiflexion = -model.jnt_range[model.joint("ankle_r").id][0]
    reach = StepProblem(model, "cb1").largest_step()
    assert reach == pytest.approx(2 * leg * np.sin(dorsiflexion), abs=1e-6)
    assert 0.6 < reach < 0.74
    assert StepProblem(load_model("darwin"), "ds").largest_step() > 5 * 0.057


def test_a_ds_or_cb1_label_set_beyond_the_longest_step_is_refused() -> None:
    """The human at the paper's 0.74 m: its ds and cb1 boundaries cannot exist (one line naming
    the longest step); its ss and sub ones can, and a step within reach passes."""
    for boundaries in (("ds",), ("cb1",), ("ss", "cb1")):
        with pytest.raises(ValueError, match=r"both feet flat \(0.6216 m"):
            st.run_steps(st.StepConfig("human_step", 0.74, boundaries=boundaries))
    st.check_step_length(st.StepConfig("human_step", 0.74, boundaries=("ss", "sub")))
    st.check_step_length(st.StepConfig("human_step", 0.6))


def test_the_ds_continuation_s_ladder_doubles_to_the_step_length() -> None:
    foot = 0.1565  # DARwIn's sole, heel to toe tip (models/mjcf/darwin_op.xml)
    rungs = st.ladder(st.StepConfig("darwin", 0.057))
    assert rungs[0] == pytest.approx(foot * st.DS_FIRST_RUNG, rel=1e-3)
    assert np.allclose(np.diff(rungs[:-1]) / rungs[:-2], 1.0) and rungs[-1] == 0.057
    assert rungs[-2] < 0.057 <= 2 * rungs[-2]
    assert st.ladder(st.StepConfig("darwin", 0.003)) == [0.003]


def test_a_cold_two_legged_ds_point_starts_tied_and_walks_the_ladder(monkeypatch) -> None:
    """A chain's first DS point: directly, and where that fails the tied problem (feet side by
    side) cold, then the untied one at each rung warm from the last that converged, the last
    rung at the chain's own parameters; a failed rung is tried again halfway from the last,
    DS_HALVINGS times, then the point ends with its status. The row counts every solve's
    time; the COM keeps its offset from the support's middle along the ladder."""
    from bobgym.labelers.ocp.transcription import PointResult

    calls, fails, direct = [], [], []

    def fake(tr, par, direction, warm):
        step = float(par[5])
        calls.append((tr.problem.symmetric, step, None if warm is None else warm.w[0], warm,
                      float(par[0])))  # fmt: skip
        cold_untied = warm is None and not tr.problem.symmetric
        status = "max_iter" if (fails[0](step) or cold_untied and not direct) else "ok"
        w = np.full(3 * tr.problem.nv, step)  # the warm start says which rung it came from
        lam = (np.zeros(tr.lbw.size), np.ones(tr.lbg.size))
        return PointResult(status, 0.3, 0.3, 2.0, 10, 0.1, "pin", w, lam)

    monkeypatch.setattr(st, "solve_point", fake)
    cfg = st.StepConfig("darwin", 0.057, boundaries=("ds",), max_points=1)
    r = st.ladder(cfg)
    m, q = (r[0] + r[1]) / 2, (r[1] + r[2]) / 2
    assert st.DS_HALVINGS == 2
    cases = [  # (fails at, status, the steps solved, the step each was warm from)
        (lambda sl: False, "ok", [0.0, *r], [None, 0.0, *r[:-1]]),
        # the second rung fails once: tried again halfway from the first, then on
        (lambda sl: sl == r[1] and sum(c[1] == sl for c in calls) == 1, "ok",
         [0.0, r[0], r[1], m, *r[1:]], [None, 0.0, r[0], r[0], m, *r[1:-1]]),
        # the third rung fails, and halfway, and a quarter of the way: the point fails
        (lambda sl: r[1] < sl <= r[2], "max_iter",
         [0.0, r[0], r[1], r[2], q, (r[1] + q) / 2], [None, 0.0, r[0], r[1], r[1], r[1]]),
    ]  # fmt: skip
    x = 0.03
    for fail, status, steps, warm_from in cases:
        calls.clear()
        fails[:] = [fail]
        rows = st.run_chain(cfg, None, {}, ("ds", "max", [[x]]))
        assert calls[0][:3] == (False, 0.057, None)  # the direct start, failed
        ladder = calls[1:]
        assert [c[1] for c in ladder] == pytest.approx(steps)
        assert [c[2] for c in ladder] == pytest.approx(warm_from)
        assert [c[0] for c in ladder] == [True] + [False] * (len(steps) - 1)
        assert [c[4] - c[1] / 2 for c in ladder] == pytest.approx([x - 0.057 / 2] * len(steps))
        carried = ladder[1][3].multipliers[1]  # the tied problem's, on the rows they share
        assert 0 < carried.sum() < carried.size and set(carried) == {0.0, 1.0}
        assert all(c[3].multipliers[1].all() for c in ladder[2:])
        assert rows[0]["status"] == status and rows[0]["solve_s"] == 2.0 * (len(steps) + 1)
    direct.append(True)  # a direct start that converges is the point
    calls.clear()
    fails[:] = [lambda sl: False]
    rows = st.run_chain(cfg, None, {}, ("ds", "max", [[x]]))
    assert [c[:3] for c in calls] == [(False, 0.057, None)] and rows[0]["status"] == "ok"


def test_a_cold_two_legged_cb1_point_starts_with_the_shortest_swing(monkeypatch) -> None:
    """A chain's first CB1 point: the problem with the swing's minimum CB1_FIRST_SWING cold,
    then the label set's warm from it; the next point warm from that (no continuation); a
    failed first solve ends the point; a set at CB1_FIRST_SWING or below solves cold at once."""
    from bobgym.labelers.ocp.transcription import PointResult

    calls, fail = [], []

    def fake(tr, par, direction, warm):
        swing = tr.problem.min_swing_time
        calls.append((swing, float(par[0]), None if warm is None else warm.w[0]))
        status = "max_iter" if fail and swing == st.CB1_FIRST_SWING else "ok"
        w = np.full(3 * tr.problem.nv, 10 * swing + float(par[0]))  # which solve it came from
        return PointResult(status, 0.5, 0.5, 3.0, 10, 0.1, "pin", w, None)

    monkeypatch.setattr(st, "solve_point", fake)
    legs = [[0.0, 0.01]]
    short = st.CB1_FIRST_SWING
    cfg = st.StepConfig("darwin", 0.057, boundaries=("cb1",))
    assert cfg.min_swing_time > short
    rows = st.run_chain(cfg, None, {}, ("cb1", "max", legs))
    assert calls == [(short, 0.0, None), (cfg.min_swing_time, 0.0, 10 * short),
                     (cfg.min_swing_time, 0.01, 10 * cfg.min_swing_time)]  # fmt: skip
    assert [r["solve_s"] for r in rows] == [6.0, 3.0] and rows[0]["status"] == "ok"
    calls.clear()
    fail.append(True)
    rows = st.run_chain(cfg, None, {}, ("cb1", "max", [[0.0]]))
    assert calls == [(short, 0.0, None)] and rows[0]["status"] == "max_iter"
    calls.clear()
    at_short = st.StepConfig("darwin", 0.057, boundaries=("cb1",), min_swing_time=short)
    st.run_chain(at_short, None, {}, ("cb1", "max", [[0.0]]))
    assert calls == [(short, 0.0, None)]


def test_a_cold_upright_trunk_point_tightens_the_bound_from_the_free_optimum(monkeypatch) -> None:
    """A two-legged point of the upright-trunk variant with no neighbour: the point without the
    bound by its own start (CB1: the short swing first), then the bound from the free optimum's
    largest trunk pitch down in TRUNK_RUNG steps to the set's, each warm from the last with its
    multipliers carried over; a failed rung ends the point with its status, every solve's time
    counted. A cold start with the bound on ended at the iteration limit where this converges
    (DARwIn's CB1 at home, docs/stepping.md)."""
    from types import SimpleNamespace

    from bobgym.labelers.ocp.transcription import PointResult

    calls, carried, fail_at = [], [], []

    def fake_transcription(cfg, problem):
        def carry(other, multipliers):
            carried.append((other.problem.trunk_pitch, problem.trunk_pitch))
            return multipliers

        return SimpleNamespace(problem=problem, carry_multipliers=carry,
                               path_extreme=lambda w, name: 0.85)  # fmt: skip

    def fake(tr, par, direction, warm):
        p = tr.problem
        calls.append((p.min_swing_time, p.trunk_pitch, None if warm is None else warm.w[0]))
        status = "max_iter" if p.trunk_pitch in fail_at else "ok"
        w = np.full(3, len(calls), dtype=float)  # which solve it came from
        return PointResult(status, 0.5, 0.5, 2.0, 10, 0.1, "pin", w, (w, w))

    monkeypatch.setattr(st, "solve_point", fake)
    monkeypatch.setattr(st, "transcription", fake_transcription)
    cfg = st.StepConfig("darwin", 0.057, boundaries=("cb1",), trunk_pitch=0.6)
    tr = fake_transcription(cfg, st.make_problem(cfg, "cb1"))
    par = np.zeros(4)
    res = st.cold_start(cfg, tr, par, "cb1", "max")
    rung = 0.85 - st.TRUNK_RUNG
    short, swing = st.CB1_FIRST_SWING, cfg.min_swing_time
    assert calls == [(short, None, None), (swing, None, 1.0), (swing, rung, 2.0), (swing, 0.6, 3.0)]
    assert carried == [(None, rung), (rung, 0.6)]
    assert res.status == "ok" and res.solve_s == 8.0 and res.iterations == 40
    calls.clear()
    fail_at.append(rung)
    res = st.cold_start(cfg, tr, par, "cb1", "max")
    assert [c[1] for c in calls] == [None, None, rung]
    assert res.status == "max_iter" and res.solve_s == 6.0


def test_a_point_whose_warm_solve_fails_is_solved_cold(monkeypatch) -> None:
    """Measured: DARwIn's SS min 1 cm behind home, warm from home, ends ``infeasible`` (175
    iterations) where a cold start converges (-0.419 m/s, 86). A failed warm solve is tried
    again cold, both attempts' time counted; a failed cold one is not tried again (a DS point's
    cold retry is its direct start alone: the chain's first point had the continuation)."""
    from bobgym.labelers.ocp.transcription import PointResult

    calls, cold_fails = [], []

    def fake(tr, par, direction, warm):
        x = float(par[0])
        calls.append((x, warm is None))
        ok = (warm is None and not cold_fails) if x else True  # home (x = 0) always converges
        w = np.full(3 * tr.problem.nv, x)
        return PointResult("ok" if ok else "infeasible", 0.5, 0.5, 3.0, 10, 0.1, "-", w, None)

    monkeypatch.setattr(st, "solve_point", fake)
    cfg = st.StepConfig("darwin", 0.057, boundaries=("ss",))
    rows = st.run_chain(cfg, None, {}, ("ss", "min", [[0.0, -0.01]]))
    assert calls == [(0.0, True), (-0.01, False), (-0.01, True)]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert [r["solve_s"] for r in rows] == [3.0, 6.0] and rows[1]["iterations"] == 20
    calls.clear()
    cold_fails.append(True)
    rows = st.run_chain(cfg, None, {}, ("ss", "min", [[0.0, -0.01]]))
    assert calls == [(0.0, True), (-0.01, False), (-0.01, True)]
    assert rows[1]["status"] == "infeasible" and rows[1]["solve_s"] == 6.0
    calls.clear()  # a DS point too, cold directly: no continuation after a warm start
    ds = st.StepConfig("darwin", 0.057, boundaries=("ds",))
    rows = st.run_chain(ds, None, {}, ("ds", "min", [[0.0, 0.01]]))
    assert calls == [(0.0, True), (0.01, False), (0.01, True)]
    assert rows[1]["status"] == "infeasible" and rows[1]["solve_s"] == 6.0


def test_a_failed_point_is_solved_again_warm_from_a_converged_neighbour(monkeypatch) -> None:
    """Measured: DARwIn's SUB at the home COM, the chain's cold first point, failed the re-check
    where warm from the point behind it converges (1.174 m/s, 16 s). A point of the run that
    failed is solved once more from a converged grid neighbour it was not started from (time and
    iterations of both attempts counted); one started from its only converged neighbour, or one
    that spent its budget, is not."""
    from bobgym.labelers.ocp.transcription import PointResult

    calls, outcome = [], {}  # (x, cold) -> status; "ok" where not given

    def fake(tr, par, direction, warm):
        x = round(float(par[0]), 6)
        start = None if warm is None else round(float(warm.w[0]), 6)
        calls.append((x, start))
        status = outcome.get((x, warm is None), "ok")
        return PointResult(status, 0.5, 0.5, 3.0, 10, 0.1, "-", np.full(3 * tr.problem.nv, x), None)

    def chain(legs):
        calls.clear()
        return [r["status"] for r in st.run_chain(cfg, None, {}, ("ss", "max", legs))]

    monkeypatch.setattr(st, "solve_point", fake)
    cfg = st.StepConfig("darwin", 0.057, boundaries=("ss",))
    outcome[(0.0, True)] = "infeasible"  # the chain's cold first point
    rows = st.run_chain(cfg, None, {}, ("ss", "max", [[0.0, 0.01], [-0.01]]))
    assert calls == [(0.0, None), (0.01, None), (-0.01, None), (0.0, -0.01)]
    assert [(r["x"], r["status"], r["solve_s"], r["iterations"]) for r in rows] == [
        (0.0, "ok", 6.0, 20), (0.01, "ok", 3.0, 10), (-0.01, "ok", 3.0, 10)]  # fmt: skip
    outcome[(0.0, False)] = "max_time"  # the refill spends its budget: not from the other side
    assert chain([[0.0, 0.01], [-0.01]]) == ["infeasible", "ok", "ok"]
    assert calls == [(0.0, None), (0.01, None), (-0.01, None), (0.0, -0.01)]
    outcome.clear()
    outcome.update({(0.01, True): "infeasible", (0.01, False): "infeasible"})
    assert chain([[0.0, 0.01, 0.02]]) == ["ok", "infeasible", "ok"]  # from its start, then 0.02
    assert calls == [(0.0, None), (0.01, 0.0), (0.01, None), (0.02, 0.0), (0.01, 0.02)]
    assert chain([[0.0, 0.01]]) == ["ok", "infeasible"]  # its start the only converged neighbour
    assert calls == [(0.0, None), (0.01, 0.0), (0.01, None)]
    outcome.clear()
    outcome[(0.01, False)] = "max_time"  # spent its budget: not again, though 0.02 converged
    assert chain([[0.0, 0.01, 0.02]]) == ["ok", "max_time", "ok"]
    assert calls == [(0.0, None), (0.01, 0.0), (0.02, 0.0)]


def test_a_solve_that_spends_its_cpu_budget_ends_its_point_unlabeled(monkeypatch) -> None:
    """``max_solve_s`` reaches IPOPT (a budget below one iteration's: every solve ends
    ``max_time``), and such a solve ends its point: no max_iter continuation, monotone retry,
    cold retry or DS continuation after it, so a point costs one budget; the chain stops after
    ``stop_after`` such points, and a resumed set keeps them (they are not labels)."""
    calls = []
    real = Transcription.solve_state

    def counted(self, *args, **kwargs):
        calls.append(self.problem.kind)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Transcription, "solve_state", counted)
    with pytest.raises(ValueError, match="max_solve_s must be > 0"):
        st.StepConfig("darwin", 0.057, max_solve_s=0.0)
    cfg = st.StepConfig("darwin", 0.057, boundaries=("ds",), max_solve_s=1e-3)
    assert cfg.options()["ipopt"]["ipopt.max_cpu_time"] == 1e-3
    legs = [[0.03, 0.035, 0.04]]
    rows = st.run_chain(cfg, None, {}, ("ds", "max", legs))  # cold: direct, no continuation
    assert [r["status"] for r in rows] == ["max_time", "max_time"] and calls == ["ds", "ds"]
    assert all(r["value"] is None for r in rows)
    calls.clear()
    problem = st.make_problem(cfg, "ds")
    tr = st.transcription(cfg, problem)
    par = st.parameters(cfg, problem, 0.03)
    stored = {**rows[0], "status": "ok", "value": 0.2, "violation": 0.1}
    done = {(cfg.model, 0.03, round(float(par[1]), 4), "ds:max"):
            (stored, problem.guess(par[0], par[1], tr.t, par).tolist())}  # fmt: skip
    rows = st.run_chain(cfg, None, done, ("ds", "max", legs))  # warm from the stored point
    assert [r["status"] for r in rows] == ["ok", "max_time", "max_time"]
    assert calls == ["ds", "ds"]  # one solve per point: neither the warm one nor the cold retried


def test_the_tied_multipliers_carry_over_to_the_rows_the_untied_problem_shares() -> None:
    """The continuation's first rung starts from the tied optimum's multipliers: a row gets the
    tied row with its key (the same constraint at the same point: the same bounds), the rows the
    tied problem lacks (the front foot's pin) get 0."""
    cfg = st.StepConfig("darwin", 0.057, boundaries=("ds",))
    untied = st.transcription(cfg, st.make_problem(cfg, "ds"))
    tied = st.transcription(cfg, st.make_problem(cfg, "ds", symmetric=True))
    keys, tied_keys = untied.row_keys(), tied.row_keys()
    assert (len(keys), len(tied_keys)) == (untied.lbg.size, tied.lbg.size)
    assert len(set(keys)) == len(keys)
    lam_x = np.linspace(-1.0, 1.0, tied.lbw.size)
    lam_g = np.arange(1.0, tied.lbg.size + 1)
    cx, cg = untied.carry_multipliers(tied, (lam_x, lam_g))
    assert np.array_equal(cx, lam_x)
    src = {k: i for i, k in enumerate(tied_keys)}
    shared = np.array([k in src for k in keys])
    pins = np.array([k[-2] == "touch-down pin" for k in keys])
    assert pins.any() and not (shared & pins).any() and np.all(cg[~shared] == 0.0)
    i = np.array([src[k] for k in keys if k in src])
    assert np.array_equal(cg[shared], lam_g[i])
    assert np.array_equal(untied.lbg[shared], tied.lbg[i])
    assert np.array_equal(untied.ubg[shared], tied.ubg[i])
    same = untied.carry_multipliers(untied, (np.ones(untied.lbw.size), np.arange(len(keys))))
    assert np.array_equal(same[1], np.arange(len(keys)))
    with pytest.raises(ValueError, match="bound multipliers"):
        untied.carry_multipliers(tied, (lam_x[:-1], lam_g))


def test_the_touch_down_pin_is_an_equality_at_the_knots_and_a_band_between_them() -> None:
    """CB1's touched-down foot: pinned at the knots, within KNOTS_ONLY_BAND of PIN_TOL at the
    interior points (without the band the human's foot slid 8.75 mm between two knots, failing
    the re-check), and free at both while the schedule says single support."""
    cfg = st.StepConfig("darwin", 0.057, boundaries=("cb1",))
    tr = st.transcription(cfg, st.make_problem(cfg, "cb1"))
    keys = tr.row_keys()
    assert len(keys) == tr.lbg.size
    width = {"path": [], "interior": []}
    for k, lo, hi in zip(keys, tr.lbg, tr.ubg):
        if k[-2] == "touch-down pin":
            shape = tr.shape_knots[k[1]] if k[0] == "path" else tr.shape_interior[k[1] - 1][k[2]]
            width[k[0]].append((shape, hi - lo))
    for where, band in (("path", 0.0), ("interior", 2 * KNOTS_ONLY_BAND * PIN_TOL)):
        rows = np.array(width[where])
        down, up = rows[rows[:, 0] == 0.0, 1], rows[rows[:, 0] == 1.0, 1]
        assert down.size and up.size, where
        assert np.allclose(down, band, rtol=0, atol=1e-12), where
        assert np.all(up >= 2 * PIN_SLACK), where


def test_darwin_s_ds_point_at_a_short_step_converges_by_continuation() -> None:
    """Measured: a cold untied DARwIn DS solve at 0.01 m ends max_iter (500 iterations); the
    tied start and one rung (4 mm, below the first), warm from the tied multipliers, converge
    and pass the re-check (about a minute; without the multipliers, unfinished after 13 min)."""
    cfg = st.StepConfig("darwin", 0.004, boundaries=("ds",), max_points=1)
    problem = st.make_problem(cfg, "ds")
    tr = st.transcription(cfg, problem)
    x0 = problem.home_x()
    res = st.ds_continuation(cfg, tr, st.parameters(cfg, problem, x0), "max")
    assert res.status == "ok", (res.status, res.worst)
    assert 0.2 < res.value < 0.5


@pytest.mark.parametrize("env_id", ["DarwinStep-v0", "HumanStep-v0"])
def test_the_stepping_problems_keep_the_com_above_the_env_s_fall(env_id: str) -> None:
    """The path row is the whole-body COM height above the env's fall height (the optimum that
    lay down on the floor "at rest" is ruled out, docs/stepping.md)."""
    import casadi as ca
    import gymnasium as gym

    env = gym.make(env_id).unwrapped
    problem = StepProblem(env.model, "ds")
    assert problem.fall_height == pytest.approx(env.fall_height, abs=1e-12)
    q, qd, qdd = (ca.SX.sym(n, problem.nv) for n in ("q", "qd", "qdd"))
    c = problem.path(q, qd, qdd)
    row = c.names.index("com above the fall height")
    assert (c.lb[row], c.ub[row]) == (0.0, np.inf)
    height = ca.Function("h", [q], [c.stacked()[row]])
    home = np.zeros(problem.nv)  # every joint at 0: the env's home posture
    home[problem.i_T] = 1.0
    assert float(height(home)) == pytest.approx(env.home_com[1] - env.fall_height, abs=1e-9)
    env.close()


def test_darwin_s_backward_ss_end_keeps_its_head_off_the_floor() -> None:
    """DARwIn's backward SS end at the home COM folds forward until the head is down: without
    the floor-clearance rows it went 25 mm into the floor (measured, docs/stepping.md); with them
    every non-foot geom stays above it on the re-check grid, and the end is still a recovery."""
    import casadi as ca

    cfg = st.StepConfig("darwin", 0.057, swing=(0.0, 0.01), boundaries=("ss",))
    problem = st.make_problem(cfg, "ss")
    tr = st.transcription(cfg, problem)
    res = st.solve_point(tr, st.parameters(cfg, problem, problem.home_x()), "min", None)
    assert res.status == "ok", (res.status, res.worst)
    assert -0.6 < res.value < -0.3
    heights = problem.feet.floor_clearance()
    lowest = ca.Function("low", [problem.feet.r], [ca.mmin(ca.vertcat(*heights.values()))])
    _, q, _, _ = tr.spline(res.w, tr.substeps)
    low = min(float(lowest(qi[: problem.n_joints])) for qi in q)
    assert low > -1e-3  # the rows' re-check tolerance


def test_darwin_s_sub_is_above_its_ss_bsb_and_steps_in_the_shortest_swing() -> None:
    """One point behind the home COM (x = -0.011 m, swing ankle 1 cm up): a state that can come
    to rest in single support can also step, so the paper's SUB is above the SS BSB's end
    (measured 1.18 against 0.58 m/s, docs/stepping.md); nothing slows the body before the step,
    so it takes the shortest swing the problem allows."""
    cfg = st.StepConfig("darwin", 0.057, swing=(0.0, 0.01), boundaries=("ss", "sub"))
    x = -0.011291
    ends, t_step = {}, None
    for kind in ("ss", "sub"):
        problem = st.make_problem(cfg, kind)
        tr = st.transcription(cfg, problem)
        res = st.solve_point(tr, st.parameters(cfg, problem, x), "max", None)
        assert res.status == "ok", (kind, res.status, res.worst)
        ends[kind] = res.value
        t_step = res.w[problem.i_T]  # the horizon coordinate at knot 0: the sub's t_step
    assert 0.4 < ends["ss"] < ends["sub"] - 0.3
    assert t_step == pytest.approx(cfg.min_swing_time, abs=5e-3)


@pytest.mark.slow
def test_darwin_s_cb1_at_home_converges_from_the_short_swing_and_is_beyond_its_ss_bsb() -> None:
    """The chain's first CB1 point by its start (:func:`cb1_continuation`; cold at the set's
    0.2 s it ended at the iteration limit): the one-step capture boundary at the home COM lies
    beyond the SS BSB's end (measured 0.550 against 0.514 m/s, docs/stepping.md), its swing the
    shortest allowed. Slow, and machine-dependent: before the touch-down pin's band it passed on
    the CI machine of 2026-12-23 and ended at the iteration limit on the AMD EPYC machine of
    2026-12-24 (750 s); with the band it passes there (249 s, 2026-12-25)."""
    cfg = st.StepConfig("darwin", 0.057, swing=(0.0, 0.01), boundaries=("ss", "cb1"))
    x = round(st.make_problem(cfg, "ss").home_x(), 6)
    ss, cb1 = (st.run_chain(cfg, None, {}, (kind, "max", [[x]]))[0] for kind in ("ss", "cb1"))
    for row in (ss, cb1):
        assert row["status"] == "ok", (row["boundary"], row["status"], row["worst_constraint"])
    assert ss["value"] + 0.02 < cb1["value"] < ss["value"] + 0.2
    assert cb1["horizon_s"] * st.TOUCHDOWN == pytest.approx(cfg.min_swing_time, abs=5e-3)


@pytest.mark.slow
def test_darwin_s_upright_cb1_at_home_converges_by_the_trunk_continuation() -> None:
    """The upright-trunk variant's CB1 at the home COM, cold: by :func:`trunk_continuation` it
    converges with the trunk within the bound, a little below the free CB1 (measured 0.531
    against 0.551 m/s, 466 s; cold with the bound on, the start ended at the iteration limit;
    docs/stepping.md)."""
    bound = np.radians(60.0)
    cfg = st.StepConfig("darwin", 0.057, swing=(0.0, 0.01), boundaries=("cb1",), trunk_pitch=bound)
    problem = st.make_problem(cfg, "cb1")
    tr = st.transcription(cfg, problem)
    x = round(problem.home_x(), 6)
    res = st.cold_start(
        cfg, tr, st._with_x(problem, st.parameters(cfg, problem, x), x), "cb1", "max"
    )
    assert res.status == "ok", (res.status, res.worst)
    assert tr.path_extreme(res.w, "trunk pitch") <= bound + 1e-3
    assert 0.5 < res.value < 0.551


def test_a_label_set_of_another_trunk_bound_is_not_resumed(tmp_path) -> None:
    """The trunk-pitch bound is one of a label set's options: rows without it are not resumed by
    a sweep with it (one line naming the option)."""
    free = st.StepConfig("darwin", 0.057)
    rows = [free.set_options()]
    st.check_set(rows, free, tmp_path)  # the same set: resumed
    with pytest.raises(ValueError, match="holds trunk_pitch=None, this sweep has 1.0"):
        st.check_set(rows, st.StepConfig("darwin", 0.057, trunk_pitch=1.0), tmp_path)


@pytest.mark.parametrize("model", ["darwin", "human_step"])
def test_the_shipped_label_sets_are_of_the_current_model_and_nest(model: str) -> None:
    """The label sets docs/stepping.md quotes, shipped for the report: of the current model
    hash (a changed model must be measured again), every boundary with values, CB1 below the
    paper's SUB wherever both have a value (SUB asks nothing after the step), and the SS BSB's
    forward end below CB1's at and behind the home COM x. Ahead of it the two meet: DARwIn's
    CB1 at x = 0.020 m is 0.404 m/s, its SS end 0.408, so SS within CB1 is not met at every x
    (the 0.2 s shortest swing binds there: 0.460 with 0.15 s; docs/stepping.md)."""
    reg = st.load_steps(st.SHIPPED / f"{model}.steps.parquet", model)
    for b in st.BOUNDARIES:
        assert not np.isnan(reg.bounds[b][1]).all(), b
    ss, cb1, sub = (reg.bounds[b][1] for b in ("ss", "cb1", "sub"))
    behind = reg.x <= home_com(load_model(model))[0] + 1e-6
    for low, high, where in ((cb1, sub, True), (ss, cb1, behind)):
        both = ~np.isnan(low) & ~np.isnan(high) & where
        assert both.sum() >= 2 and np.all(low[both] < high[both])


def test_the_report_draws_the_shipped_label_sets_and_combine_refuses_a_mix(tmp_path) -> None:
    """Without label sets in the given directory the report draws the shipped ones (a fresh
    clone's report has the regions); combining sets of two models, or of two trunk bounds, is
    refused in one line."""
    text = st.report_section(tmp_path / "out", directory=tmp_path)
    for model in ("darwin", "human_step"):
        assert (
            f"### {model}: step length" in text
            and (tmp_path / "out" / f"steps_{model}.png").exists()
        )
    assert "| ds |" in text and "shipped" in text
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines()]
    steps = [r[-1] for r in rows if r[0] in ("sub", "cb1")]
    assert len(steps) == 4 and all(st.MIN_SWING_TIME - 1e-3 <= float(t) < 0.3 for t in steps)
    assert all(r[-1] == "-" for r in rows if r[0] in ("ss", "ds"))  # no step in a balanced region
    with pytest.raises(ValueError, match="model"):
        st.combine("darwin", [st.SHIPPED / "human_step.steps.parquet"], tmp_path / "mix.parquet")
    shipped = st.SHIPPED / "darwin.steps.parquet"
    row = pq.read_table(shipped).to_pylist()[0]
    upright = dict(row, x=row["x"] + 1.0, trunk_pitch=1.0)  # another point of another variant
    pq.write_table(pa.Table.from_pylist([upright], schema=st.STEP_SCHEMA), tmp_path / "up.parquet")
    with pytest.raises(ValueError, match="trunk_pitch 1.0, the other sets' None"):
        st.combine("darwin", [shipped, tmp_path / "up.parquet"], tmp_path / "mix.parquet")


def test_the_regions_figure_leaves_out_a_boundary_without_values(tmp_path, monkeypatch) -> None:
    """A label set without one boundary (the upright variant's DS, docs/stepping.md) draws, and
    names in its legend, only the boundaries it has."""
    from bobgym.labelers.analysis import step_plots

    drawn = []
    real = step_plots.plot_regions
    monkeypatch.setattr(
        step_plots,
        "plot_regions",
        lambda ax, x, regions: drawn.append(set(regions)) or real(ax, x, regions),
    )
    reg = st.load_steps(st.SHIPPED / "darwin.steps.parquet", "darwin")
    st.plot(reg, tmp_path / "all.png")
    reg.bounds["ds"] = tuple(np.full_like(v, np.nan) for v in reg.bounds["ds"])
    st.plot(reg, tmp_path / "no_ds.png")
    assert drawn == [{"ss_bsb", "ds_bsb", "sub", "cb1"}, {"ss_bsb", "sub", "cb1"}]
    assert (tmp_path / "no_ds.png").stat().st_size > 0
