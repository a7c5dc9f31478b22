"""Analytic LIP boundary, and the LIP BoB through the NLP code path against it."""

from __future__ import annotations

import numpy as np
import pytest

from bobgym.labelers.analysis.lip import lip_boundary, lip_params_from_model, xcom, xcom_bounds
from bobgym.labelers.bob import BobConfig, run_bob
from bobgym.models import load_model


@pytest.fixture(scope="module")
def lp():
    return lip_params_from_model(load_model("lip"))


def test_analytic_lip(lp) -> None:
    assert lp.y0 == pytest.approx(1.12)
    assert lp.omega == pytest.approx(2.96, abs=5e-3)  # paper: omega = 2.96 1/s
    lo, hi = lp.x_limits  # Eq. 11-12 (paper: 1.04 and -0.98 m)
    assert hi == pytest.approx(0.149 + 0.8 * 1.12) and lo == pytest.approx(-0.081 - 0.8 * 1.12)
    x = np.linspace(-0.7, 0.8, 31)  # friction never binds here: Eq. 15 exactly
    vmin, vmax = lip_boundary(x, lp)
    emin, emax = xcom_bounds(x, lp)
    assert np.allclose(vmin, emin) and np.allclose(vmax, emax)
    assert np.allclose(xcom(x, vmax, lp.omega), lp.toe)
    vmin, vmax = lip_boundary(np.array([lo - 0.01, hi + 0.01]), lp)
    assert np.all(np.isnan(vmin)) and np.all(np.isnan(vmax))
    # the friction-limited part is continuous with Eq. 15 and tighter than it
    xs = lp.heel + lp.mu * lp.y0
    a, _ = lip_boundary(np.array([xs - 1e-9, xs + 1e-9]), lp)
    assert abs(a[0] - a[1]) < 1e-6
    v, _ = lip_boundary(np.array([1.0]), lp)
    assert v[0] > xcom_bounds(1.0, lp)[0]


def test_lip_bob_matches_analytic(lp, tmp_path) -> None:
    cfg = BobConfig(model="lip", spacing=0.25)
    res = run_bob(cfg, out=tmp_path / "lip.parquet", workers=1)
    xs = np.array([p["x"] for p in res["points"]])
    ok = [p for p in res["points"] if p["status_min"] == "ok" and p["status_max"] == "ok"]
    assert len(ok) >= 7
    for p in ok:
        vmin, vmax = lip_boundary(p["x"], lp)
        assert abs(p["v_min"] - vmin) < 1e-3 and abs(p["v_max"] - vmax) < 1e-3, p
    # the x-extent: valid points inside the friction limits, none outside
    lo, hi = lp.x_limits
    for p in res["points"]:
        inside = lo < p["x"] < hi
        assert (p["status_max"] == "ok") == inside, p
    assert xs.min() < lo and xs.max() > hi


def test_lip_bob_friction_limit_edges(lp) -> None:
    lo, hi = lp.x_limits
    from bobgym.labelers.ocp.lip_problem import LipProblem
    from bobgym.labelers.ocp.transcription import Transcription

    tr = Transcription(LipProblem(load_model("lip")), n_intervals=300)
    inside = tr.solve(hi - 0.005, 1.12, "max", None)
    outside = tr.solve(hi + 0.005, 1.12, "max", None)
    assert inside.status == "ok" and outside.status != "ok"
    inside = tr.solve(lo + 0.005, 1.12, "min", None)
    outside = tr.solve(lo - 0.005, 1.12, "min", None)
    assert inside.status == "ok" and outside.status != "ok"
