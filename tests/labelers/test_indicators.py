"""Balance indicators: LIP closed forms, identities, a synthetic BoB with known lines, the
``bobgym indicators`` command (dataset reuse, computing the LIP BoB) and bad input."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from bobgym.cli import main
from bobgym.labelers import dataset as ds
from bobgym.labelers.analysis.indicators import (
    Boundary,
    equivalent_lip,
    fit_line,
    from_boundary,
    lip_closed_form,
)
from bobgym.labelers.analysis.lip import lip_boundary, lip_params_from_model, xcom_bounds
from bobgym.models import load_model, model_hash

G, M = 9.81, 56.7
HEEL, TOE = -0.081, 0.23 - 0.081  # -hl and fl - hl (not the toe tip al + tl = 0.152)
JSON_KEYS = {
    "model",
    "omega_upper",
    "omega_lower",
    "r2_upper",
    "r2_lower",
    "y0_upper",
    "y0_lower",
    "dR_minus",
    "dR_plus",
    "dV_minus",
    "dV_plus",
}
STATE_KEYS = {"x", "xdot", "xcom", "mos", "mos_prime", "emos"}


def lines(x: np.ndarray) -> Boundary:
    """Synthetic BoB: v_max = -2.5 (x - 0.2), v_min = -3.2 (x + 0.13), only on [-0.4, 0.5]."""
    inside = (x > -0.4 - 1e-9) & (x < 0.5 + 1e-9)
    vmax = np.where(inside, -2.5 * (x - 0.2), np.nan)
    vmin = np.where(inside, -3.2 * (x + 0.13), np.nan)
    return Boundary(x, vmin, vmax)


GRID = np.round(np.arange(-0.46, 0.5601, 0.02), 6)


def test_lip_closed_form() -> None:
    ind = lip_closed_form()
    p = lip_params_from_model(load_model("lip"))
    assert ind.lip == equivalent_lip(load_model("lip"))
    assert (ind.lip.heel, ind.lip.toe) == pytest.approx((HEEL, TOE))
    assert ind.lip.y0 == pytest.approx(p.y0) and ind.lip.omega == pytest.approx(p.omega)
    w = np.sqrt(G / 1.12)
    assert ind.omega_upper == pytest.approx(-w) and ind.omega_lower == pytest.approx(-w)
    assert ind.y0_upper == pytest.approx(1.12) and ind.y0_lower == pytest.approx(1.12)
    assert ind.dR_minus == 0 and ind.dR_plus == 0 and ind.moment_plus == 0
    assert ind.dV_minus == pytest.approx(0.8 * 1.12) and ind.dV_plus == pytest.approx(0.8 * 1.12)
    m = ind.margins(-0.1, 0.5)  # Table 2 state: XCoM = x + v / omega against the front edge
    assert m.xcom == pytest.approx(-0.1 + 0.5 / w)
    assert m.mos == pytest.approx(TOE - m.xcom) and m.side == m.mos_side == "front"
    assert m.mos_prime == pytest.approx(m.mos) and m.emos == pytest.approx(m.mos)
    m = ind.margins(0.05, -0.3)
    assert m.mos == pytest.approx(0.05 - 0.3 / w - HEEL) and m.mos_side == "rear"


def test_lip_mos_sign_is_eq15() -> None:
    """MOS < 0 exactly for the states outside the LIP's Eq. 15 region, on either side."""
    ind = lip_closed_form()
    rng = np.random.default_rng(0)
    for x, v in rng.uniform([-0.6, -2.0], [0.6, 2.0], size=(2000, 2)):
        lo, hi = xcom_bounds(x, ind.lip)
        m = ind.margins(x, v)
        assert (m.mos < 0) == (v < lo or v > hi), (x, v, m)
    m = ind.margins(-0.5, 0.1)  # far behind the heel, slowly forward: falls backward
    assert m.mos < 0 and m.mos_side == "rear"


def test_sampled_analytic_lip_gives_closed_form() -> None:
    p = lip_params_from_model(load_model("lip"))
    x = np.round(np.arange(-1.2, 1.2001, 0.01), 6)
    vmin, vmax = lip_boundary(x, p)
    ind, ref = from_boundary("lip", Boundary(x, vmin, vmax)), lip_closed_form()
    assert ind.omega_upper == pytest.approx(ref.omega_upper, abs=1e-9)
    assert ind.omega_lower == pytest.approx(ref.omega_lower, abs=1e-9)
    assert ind.upper.r2 == pytest.approx(1) and ind.lower.r2 == pytest.approx(1)
    assert abs(ind.dR_minus) < 1e-9 and abs(ind.dR_plus) < 1e-9
    for dv in (ind.dV_minus, ind.dV_plus):  # the outermost valid sample: within one spacing
        assert 0 <= p.mu * p.y0 - dv < 0.01


def test_synthetic_lines_recovered() -> None:
    ind = from_boundary("segmented", lines(GRID))
    assert ind.upper.x_range == pytest.approx((-0.2, 0.25))  # inner half of the x-extent
    assert ind.omega_upper == pytest.approx(-2.5, abs=1e-12)
    assert ind.upper.intercept == pytest.approx(0.5, abs=1e-12)
    assert ind.omega_lower == pytest.approx(-3.2, abs=1e-12)
    assert ind.lower.intercept == pytest.approx(-0.416, abs=1e-12)
    assert ind.upper.r2 == pytest.approx(1) and ind.lower.r2 == pytest.approx(1)
    assert ind.y0_upper == pytest.approx(G / 2.5**2) and ind.y0_lower == pytest.approx(G / 3.2**2)
    assert ind.dR_plus == pytest.approx(0.2 - TOE) and ind.dR_minus == pytest.approx(HEEL + 0.13)
    assert ind.dV_plus == pytest.approx(0.5 - TOE) and ind.dV_minus == pytest.approx(HEEL + 0.4)
    assert ind.moment_plus == pytest.approx((0.2 - TOE) * M * G)
    assert ind.moment_minus == pytest.approx((HEEL + 0.13) * M * G)


def test_state_margin_identities() -> None:
    ind = from_boundary("segmented", lines(GRID))
    for x, v in [(-0.1, 0.5), (0.3, 0.2), (0.1, -0.9), (-0.3, -0.1), (0.0, 0.0)]:
        m = ind.margins(x, v)
        if m.side == "front":
            assert m.xcom_prime == pytest.approx(x + v / 2.5)
            assert m.mos_prime == pytest.approx(TOE - m.xcom_prime)
            assert m.emos == pytest.approx(m.mos_prime + ind.dR_plus)
        else:
            assert m.xcom_prime == pytest.approx(x + v / 3.2)
            assert m.mos_prime == pytest.approx(m.xcom_prime - HEEL)
            assert m.emos == pytest.approx(m.mos_prime + ind.dR_minus)
        assert m.xcom == pytest.approx(x + v / ind.lip.omega)
    # eMOS is the margin to the BoB lines: zero on them (where the paper's side is that line's),
    # positive inside, negative outside, on either side of the region
    line_max = lambda x: -2.5 * (x - 0.2)  # noqa: E731
    line_min = lambda x: -3.2 * (x + 0.13)  # noqa: E731
    for x in (-0.1, 0.0, 0.15):
        assert ind.margins(x, line_max(x)).emos == pytest.approx(0, abs=1e-12)
        assert ind.margins(x, line_min(x)).emos == pytest.approx(0, abs=1e-12)
    for x in (-0.35, -0.1, 0.0, 0.2, 0.45):
        assert ind.margins(x, line_max(x) + 0.01).emos < 0 < ind.margins(x, line_max(x) - 0.01).emos
        assert ind.margins(x, line_min(x) - 0.01).emos < 0 < ind.margins(x, line_min(x) + 0.01).emos


def test_fit_window_and_r2() -> None:
    b = lines(GRID)
    bent = np.where(b.x > 0.3, b.v_max - 5 * (b.x - 0.3), b.v_max)  # a kink outside the window
    ind = from_boundary("lip", Boundary(b.x, b.v_min, bent), fit_range=(-0.2, 0.28))
    assert ind.omega_upper == pytest.approx(-2.5, abs=1e-12)
    curved = b.v_max + 0.5 * b.x**2
    fit = fit_line(b.x, curved, (-0.2, 0.2))
    sel = (b.x >= -0.2 - 1e-9) & (b.x <= 0.2 + 1e-9)
    r = np.corrcoef(b.x[sel], curved[sel])[0, 1]
    assert fit.r2 == pytest.approx(r**2) and fit.r2 < 0.9999
    assert fit.slope == pytest.approx(np.polyfit(b.x[sel], curved[sel], 1)[0])


def test_bad_input() -> None:
    ind = from_boundary("lip", lines(GRID))
    for state in [(np.nan, 0.5), (0.0, np.inf), (-np.inf, 0.0)]:
        with pytest.raises(ValueError, match="finite"):
            ind.margins(*state)
    nan = np.full(GRID.size, np.nan)
    with pytest.raises(ValueError, match="no valid point"):
        from_boundary("lip", Boundary(GRID, nan, nan))
    with pytest.raises(ValueError, match="at least 3"):
        from_boundary("lip", lines(GRID), fit_range=(0.0, 0.03))
    up = Boundary(GRID, -lines(GRID).v_max, lines(GRID).v_max + 5)  # lower segment rising
    with pytest.raises(ValueError, match="not negative"):
        from_boundary("lip", up).margins(0.0, 0.1)
    with pytest.raises(ValueError, match="increasing"):
        Boundary(GRID[::-1], nan, nan)
    with pytest.raises(ValueError, match="y = 1.0"):
        Boundary.from_rows([_row("lip", 0.0, "max", 0.4)], y=1.0)


def _row(model: str, x: float, direction: str, value: float | None) -> dict:
    return {
        "model": model,
        "x": x,
        "y": 1.12,
        "direction": direction,
        "value": value,
        "status": "ok" if value is not None else "infeasible",
        "solve_s": 0.01,
        "iterations": 5,
        "violation": 0.0,
        "worst_constraint": "",
        "n_intervals": 300,
        "horizon": 3.0,
        "model_hash": model_hash(model),
        "version": ds.package_version(),
    }


def _write(out: Path, model: str, b: Boundary) -> None:
    for x, vmin, vmax in zip(b.x, b.v_min, b.v_max):
        for d, v in (("min", vmin), ("max", vmax)):
            row = _row(model, float(x), d, None if np.isnan(v) else float(v))
            traj = {"model": model, "x": float(x), "y": 1.12, "direction": d, "nv": 1, "w": []}
            ds.write_part(out, row, traj)
    ds.merge_parts(out, model, model_hash(model))


def run_json(capsys: pytest.CaptureFixture, *args: str) -> dict:
    assert main(["indicators", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_indicators_from_dataset_fast(tmp_path, capsys) -> None:
    out = tmp_path / "syn.parquet"
    _write(out, "lip", lines(GRID))
    t0 = time.perf_counter()
    res = run_json(capsys, "--model", "lip", "--dataset", str(out), "--state", "0.3", "0.2")
    elapsed = time.perf_counter() - t0
    assert elapsed < 1.0, elapsed  # dataset read + indicators, no solve (typically ~0.05 s)
    assert JSON_KEYS <= set(res) and STATE_KEYS <= set(res["state"])
    rows = ds.load_dataset(out, "lip", model_hash("lip")).to_pylist()
    ref = from_boundary("lip", Boundary.from_rows(rows, 1.12)).to_json((0.3, 0.2))
    assert res == ref
    assert res["omega_upper"] == pytest.approx(-2.5) and res["dR_plus"] == pytest.approx(0.051)
    assert res["state"]["emos"] == pytest.approx(res["state"]["mos_prime"] + res["dR_plus"])


def test_cli_bad_input(tmp_path, capsys) -> None:
    flat = tmp_path / "flat.parquet"
    _write(flat, "flat", lines(GRID))
    cases = [
        (["--model", "lip", "--dataset", str(flat)], "do not match"),
        (["--model", "lip", "--dataset", str(flat), "--state", "nan", "0.5"], "finite"),
        (["--model", "lip", "--state", "0", "inf"], "finite"),
        (["--model", "walker"], "invalid choice"),
    ]
    for argv, msg in cases:
        assert main(["indicators", *argv]) == 2
        err = capsys.readouterr().err
        assert msg in err and len(err.strip().splitlines()) == 1, err


def test_cli_computes_lip_bob_then_reuses(tmp_path, monkeypatch, capsys) -> None:
    """No dataset at the default path: the LIP BoB is solved (coarse) and written, then reused."""
    monkeypatch.chdir(tmp_path)
    res = run_json(capsys, "--model", "lip", "--spacing", "0.1")
    assert (tmp_path / "runs" / "lip.parquet").exists()
    ref = lip_closed_form()
    assert res["omega_upper"] == pytest.approx(ref.omega_upper, abs=1e-3)
    assert res["omega_lower"] == pytest.approx(ref.omega_lower, abs=1e-3)
    assert res["r2_upper"] > 0.9999 and res["r2_lower"] > 0.9999
    assert abs(res["dR_minus"]) < 1e-3 and abs(res["dR_plus"]) < 1e-3
    for dv in (res["dV_minus"], res["dV_plus"]):
        assert 0 <= 0.8 * 1.12 - dv < 0.1
    s = res["state"]
    assert s["mos"] == pytest.approx(ref.margins(-0.1, 0.5).mos)
    assert s["emos"] == pytest.approx(s["mos"], abs=1e-3)
    t0 = time.perf_counter()
    again = run_json(capsys, "--model", "lip", "--spacing", "0.1")
    assert time.perf_counter() - t0 < 1.0 and again == res
