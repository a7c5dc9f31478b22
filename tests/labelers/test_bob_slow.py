"""Full BoBs (slow; excluded from the default run: ``pytest -m slow``)."""

from __future__ import annotations

import numpy as np
import pytest

from bobgym.labelers.analysis.lip import lip_boundary, lip_params_from_model
from bobgym.labelers.bob import BobConfig, run_bob
from bobgym.models import load_model


@pytest.mark.slow
def test_full_lip_bob_matches_analytic() -> None:
    lp = lip_params_from_model(load_model("lip"))
    res = run_bob(BobConfig(model="lip", spacing=0.02), workers=2)
    ok = [p for p in res["points"] if p["status_min"] == "ok" and p["status_max"] == "ok"]
    assert len(ok) > 90
    err = max(
        max(
            abs(p["v_min"] - lip_boundary(p["x"], lp)[0]),
            abs(p["v_max"] - lip_boundary(p["x"], lp)[1]),
        )
        for p in ok
    )
    assert err < 1e-3


@pytest.fixture(scope="module")
def whole_body() -> dict:
    return {
        name: run_bob(BobConfig(model=name, spacing=0.02), workers=2)
        for name in ("flat", "segmented")
    }


def _valid(res: dict, key: str) -> dict[float, float]:
    return {p["x"]: p[key] for p in res["points"] if p[key] is not None}


@pytest.mark.slow
def test_full_whole_body_bobs(whole_body: dict) -> None:
    """Full BoBs: a contiguous band of valid points around home on both segments, the upper
    segment above the lower one, both sloping down like the LIP's, and wider than the LIP's
    velocity range at every valid x inside the ends of the whole-body x-extent (at the ends the
    whole-body region closes, within +-0.15 m, where the LIP's reaches its friction limits); the
    segmented foot's lower segment below the flat foot's wherever both are solved."""
    lp = lip_params_from_model(load_model("lip"))
    for res in whole_body.values():
        vmax, vmin = _valid(res, "v_max"), _valid(res, "v_min")
        assert len(vmax) >= 10 and len(vmin) >= 10
        both = sorted(set(vmax) & set(vmin))
        assert all(vmax[x] > vmin[x] for x in both)
        xs = np.array(both)
        slope_lo = np.polyfit(xs, [vmin[x] for x in both], 1)[0]
        assert -4.0 < slope_lo < -1.5  # LIP: -omega = -2.96
        inner = both[1:-1]
        lo, hi = lip_boundary(np.array(inner), lp)
        assert np.all(np.array([vmin[x] for x in inner]) < lo)
        assert np.all(np.array([vmax[x] for x in inner]) > hi)
    seg, flat = whole_body["segmented"], whole_body["flat"]
    # heel rocking: the segmented foot absorbs more backward velocity at every x both solved
    seg_lo, flat_lo = _valid(seg, "v_min"), _valid(flat, "v_min")
    common = sorted(set(seg_lo) & set(flat_lo))
    assert len(common) >= 8
    assert all(seg_lo[x] < flat_lo[x] for x in common)
