"""Full BoBs (slow; excluded from the default run: ``pytest -m slow``)."""

from __future__ import annotations

import numpy as np
import pytest

from bobgym.labelers.bob import BobConfig, run_bob
from bobgym.labelers.lip import lip_boundary, lip_params_from_model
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


@pytest.mark.slow
@pytest.mark.parametrize("name", ["flat", "segmented"])
def test_whole_body_bob_home_point(name: str) -> None:
    """At the home COM x the biped can absorb some velocity in both directions."""
    res = run_bob(BobConfig(model=name, spacing=0.02, max_points=1), workers=2)
    home = min(res["points"], key=lambda p: abs(p["x"] - 0.001))
    assert home["status_max"] == "ok" and home["status_min"] == "ok", home
    assert home["v_max"] > 0 > home["v_min"]
    assert np.isfinite([home["v_max"], home["v_min"]]).all()
