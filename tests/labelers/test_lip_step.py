"""The footed LIP with a massless swing leg through the stepping NLP: its regions equal the closed
forms (Koolen et al. 2012's one-step capture region), and its label set's dataset resumes."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from bobgym.labelers import steppability as st
from bobgym.labelers.analysis import capture
from bobgym.labelers.analysis.lip import lip_params_from_model
from bobgym.labelers.model.contact import FootParams
from bobgym.labelers.ocp.lip_step import LipStepProblem
from bobgym.labelers.ocp.stepping import TOUCHDOWN
from bobgym.models import load_model

SL, T_MIN = 0.4, 0.3
XS = (-0.05, 0.0, 0.1)


@functools.cache
def _transcription(kind: str, max_step_length: float | None = None):
    problem = LipStepProblem(
        load_model("lip"), kind, min_swing_time=T_MIN, max_step_length=max_step_length
    )
    return st.transcription(st.StepConfig("lip", SL, min_swing_time=T_MIN), problem)


def _nlp(kind: str, x: float, direction: str, max_step_length: float | None = None) -> float:
    tr = _transcription(kind, max_step_length)
    res = st.solve_point(tr, tr.problem.parameters(x, SL), direction, None)
    assert res.status == "ok", (kind, x, res.status, res.worst)
    return res.value


@pytest.fixture(scope="module")
def closed():
    model = load_model("lip")
    params, foot = lip_params_from_model(model), FootParams.from_model(model)
    return {
        "ss": lambda x: capture.ss_bsb(x, params, foot),
        "ds": lambda x: capture.ds_bsb(x, SL, params, foot),
        "cb1": lambda x: capture.cb1(x, SL, T_MIN, params, foot),
    }


@pytest.mark.parametrize("kind", ["ss", "ds", "cb1"])
def test_nlp_equals_closed_form(kind: str, closed) -> None:
    """Largest initial velocity (and, for ss and ds, the smallest) to 1e-3 m/s at three x."""
    for x in XS:
        lo, hi = (float(v) for v in closed[kind](x))
        assert _nlp(kind, x, "max") == pytest.approx(hi, abs=1e-3)
        if kind != "cb1":
            assert _nlp(kind, x, "min") == pytest.approx(lo, abs=1e-3)


def test_what_binds_is_timed_in_seconds_of_the_free_horizon() -> None:
    """The stepping splines run in tau, the horizon a coordinate: ``binding`` scales to seconds
    (the CB1 optimum's horizon at its bound, min swing / TOUCHDOWN = 3 s, binds throughout)."""
    tr = _transcription("cb1")
    res = st.solve_point(tr, tr.problem.parameters(0.0, SL), "max", None)
    horizon = res.w[1]
    assert horizon == pytest.approx(T_MIN / TOUCHDOWN, abs=1e-2)
    assert tr.binding(res.w)["range T"] == pytest.approx((0.0, horizon))


def test_bounded_step_equals_the_longest_step(closed) -> None:
    """Koolen's bounded step (land anywhere up to l_max): the NLP picks the longest."""
    value = _nlp("cb1", 0.0, "max", max_step_length=SL)
    assert value == pytest.approx(float(closed["cb1"](0.0)[1]), abs=1e-3)


def test_label_set_resumes_and_labels(tmp_path) -> None:
    """A small label set: every point written, a second run solves nothing new, the labels
    follow the boundaries and a killed run's parts are kept."""
    out = tmp_path / "lip.steps.parquet"
    cfg = st.StepConfig("lip", SL, min_swing_time=T_MIN, spacing=0.05, max_points=2)
    first = st.run_steps(cfg, out=out)
    assert first["statuses"] == {"ok": first["solves"]}
    again = st.run_steps(cfg, out=out)
    assert sorted(again["rows"], key=str) == sorted(first["rows"], key=str)
    reg = st.load_steps(out, "lip")
    x = 0.0
    ss_hi = float(np.interp(x, reg.x, reg.bounds["ss"][1]))
    cb1_hi = float(np.interp(x, reg.x, reg.bounds["cb1"][1]))
    assert ss_hi < cb1_hi
    assert reg.label(x, 0.5 * ss_hi) == "balanced"
    assert reg.label(x, 0.5 * (ss_hi + cb1_hi)) == "steppable"
    assert reg.label(x, cb1_hi + 0.05) == "falling"
    ss_lo = float(np.interp(x, reg.x, reg.bounds["ss"][0]))
    assert reg.label(x, ss_lo - 0.05) == "falling"
    assert reg.label(5.0, 0.0) == "unknown"
    assert np.all(np.isposinf(reg.bounds["sub"][1]))
    with pytest.raises(ValueError, match="step_length"):
        st.run_steps(st.StepConfig("lip", 0.3, min_swing_time=T_MIN, spacing=0.05), out=out)


def test_bad_label_sets_are_refused() -> None:
    with pytest.raises(ValueError, match="cannot step"):
        st.StepConfig("flat", 0.3)
    with pytest.raises(ValueError, match="step_length"):
        st.StepConfig("lip", -0.1)
    with pytest.raises(ValueError, match="unknown boundaries"):
        st.StepConfig("lip", 0.3, boundaries=("ss", "cb2"))
    with pytest.raises(ValueError, match="arms"):
        st.StepConfig("lip", 0.3, arms="tied")


@pytest.mark.parametrize(("kind", "direction"), [("ss", "max"), ("ss", "min"), ("cb1", "max")])
def test_an_optimum_that_fails_the_recheck_is_polished_inwards(
    kind: str, direction: str, closed, monkeypatch
) -> None:
    """An extreme whose optimum "fails" its re-check gives way to a verified recovery from 1 %
    less initial velocity at the same posture (status ok, the closed form's end moved inwards),
    which keeps the optimum's multipliers for the neighbours; a failing polish keeps the failure."""
    tr = _transcription(kind)
    solve = tr.solve_state
    calls = []

    def failing(par, sign, *args, **kwargs):
        res = solve(par, sign, *args, **kwargs)
        calls.append(sign)
        if sign != 0.0:  # the extremes "fail"; the polish (sign 0) is real
            res.status, res.value = "failed_check", None
        return res

    monkeypatch.setattr(tr, "solve_state", failing)
    x = 0.0
    lo, hi = (float(v) for v in closed[kind](x))
    end = hi if direction == "max" else lo
    res = st.solve_point(tr, tr.problem.parameters(x, SL), direction, None)
    assert calls == [st.SIGN[direction], 0.0]
    assert res.status == "ok"
    assert res.value == pytest.approx(end - st.SIGN[direction] * 0.01 * abs(end), abs=1e-3)
    assert abs(res.value) < abs(end) - 0.005 * abs(end)  # inwards, by about 1 %
    assert res.multipliers is not None and res.iterations > 0

    def all_failing(par, sign, *args, **kwargs):
        res = solve(par, sign, *args, **kwargs)
        res.status, res.value = "failed_check", None
        return res

    monkeypatch.setattr(tr, "solve_state", all_failing)
    res = st.solve_point(tr, tr.problem.parameters(x, SL), direction, None)
    assert res.status == "failed_check" and res.value is None


def test_a_resumed_label_set_warm_starts_from_the_stored_points(tmp_path, monkeypatch) -> None:
    """A resumed chain's next points start from the stored neighbours' solutions (a resumed
    two-legged DS chain would otherwise run the cold continuation again), the backward leg from
    the stored home point, with zero multipliers (IPOPT's warm options: from the cold barrier
    DARwIn's DS neighbour had not converged after 25 min, docs/stepping.md)."""
    out = tmp_path / "lip.steps.parquet"
    cfg = dict(min_swing_time=T_MIN, spacing=0.05, boundaries=("ss",))
    st.run_steps(st.StepConfig("lip", SL, max_points=1, **cfg), out=out)
    seen = []
    solve = st.solve_point

    sizes = {}

    def recording(tr, par, direction, warm):
        sizes.update(w=tr.lbw.size, g=tr.lbg.size)
        seen.append((round(float(par[0]), 4), direction, warm))
        return solve(tr, par, direction, warm)

    monkeypatch.setattr(st, "solve_point", recording)
    summary = st.run_steps(st.StepConfig("lip", SL, max_points=2, **cfg), out=out)
    assert summary["statuses"] == {"ok": summary["solves"]}
    assert len(seen) == 4  # two new points per direction, none solved again
    stored = {(round(r["x"], 4), r["direction"]): r["value"] for r in summary["rows"]}
    for x, direction, warm in seen:
        assert warm is not None and warm.iterations == 0, (x, direction)  # a stored point
        assert [m.size for m in warm.multipliers] == [sizes["w"], sizes["g"]]
        assert not any(m.any() for m in warm.multipliers), (x, direction)
        neighbour = min((k for k in stored if k[1] == direction and k[0] != x),
                        key=lambda k: abs(k[0] - x))  # fmt: skip
        assert warm.value == pytest.approx(stored[neighbour]), (x, direction)


@pytest.mark.parametrize(
    ("polish", "violation", "status"),
    [("max_iter", 0.5, "ok"), ("max_iter", 2.0, "failed_check"), ("max_time", 0.5, "max_time")],
)
def test_a_polish_at_the_iteration_limit_counts_if_it_passes_the_recheck(
    polish: str, violation: float, status: str, monkeypatch
) -> None:
    """The polish is a feasibility question: an iterate at IPOPT's iteration limit is a label
    when the independent re-check passes, and the optimum's failure stands when it does not;
    a polish that spends its CPU budget ends the point ``max_time`` (no label, no retry)."""
    tr = _transcription("ss")
    solve = tr.solve_state

    def limited(par, sign, *args, **kwargs):
        res = solve(par, sign, *args, **kwargs)
        if sign != 0.0:
            res.status, res.value = "failed_check", None
        else:
            res.status, res.value, res.violation = polish, None, violation
        return res

    monkeypatch.setattr(tr, "solve_state", limited)
    res = st.solve_point(tr, tr.problem.parameters(0.0, SL), "max", None)
    assert res.status == status
    assert (res.value is not None) == (status == "ok")


def test_a_cold_solve_at_the_iteration_limit_goes_on_from_its_last_iterate(monkeypatch) -> None:
    """A cold extreme stopped by IPOPT's iteration limit is solved once more from its last
    iterate with the warm options and no multipliers (zeros), its time and iterations counted;
    a warm start is not (its own retry is the monotone barrier)."""
    tr = _transcription("ss")
    solve = tr.solve_state
    calls, stop = [], [True]

    def limited(par, sign, knot0, w0, multipliers=None, monotone=False):
        res = solve(par, sign, knot0, w0, multipliers, monotone)
        calls.append((w0.copy(), multipliers))
        if stop:  # the first solve only
            stop.clear()
            res.status, res.value, res.w = "max_iter", None, res.w + 1e-3
        return res

    monkeypatch.setattr(tr, "solve_state", limited)
    res = st.solve_point(tr, tr.problem.parameters(0.0, SL), "max", None)
    assert len(calls) == 2 and calls[0][1] is None
    first_w = calls[0][0]
    lam_x, lam_g = calls[1][1]
    assert not np.any(lam_x) and not np.any(lam_g) and lam_g.size == tr.lbg.size
    assert not np.allclose(calls[1][0], first_w)  # from the last iterate, not the guess
    assert res.status == "ok" and res.iterations > 0
    calls.clear()
    again = st.solve_point(tr, tr.problem.parameters(0.05, SL), "max", res)
    assert again.status == "ok" and len(calls) == 1
