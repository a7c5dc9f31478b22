"""Smooth COP-limit surfaces reproduce the piecewise-constant limits and are smooth."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from bobgym.labelers.model.contact import (
    FootParams,
    border_distance,
    cop_limit_surfaces,
    piecewise_limits,
    smooth_step,
)
from bobgym.models import load_model
from bobgym.models.stance import PROFILES


def _foot() -> FootParams:
    return FootParams.from_model(load_model("segmented"))


def test_foot_params_from_mjcf() -> None:
    foot = _foot()
    assert (foot.fl, foot.hl, foot.al, foot.tl, foot.mu) == (0.23, 0.081, 0.078, 0.074, 0.8)


@pytest.mark.parametrize("profile", PROFILES.values(), ids=PROFILES)
def test_surfaces_match_modes_away_from_borders(profile) -> None:
    foot = _foot()
    rng = np.random.default_rng(0)
    seen: set[int] = set()
    checked = 0
    for _ in range(20000):
        t1 = rng.uniform(-0.6, 0.6)
        t2 = t1 + rng.uniform(0.0, 1.0)  # toe joint q5 >= 0: theta2 >= theta1
        if rng.random() < 0.3:
            t2 = rng.uniform(-0.05, 0.05)
        mode = profile.mode(t1, t2)
        if mode not in (1, 2, 4, 5, 7) or border_distance(t1, t2, profile) < profile.border_margin:
            continue
        lo, hi = cop_limit_surfaces(t1, t2, foot, profile)
        plo, phi = piecewise_limits(mode, foot)
        assert abs(lo - plo) < 1e-3 and abs(hi - phi) < 1e-3, (t1, t2, mode, lo, hi)
        seen.add(mode)
        checked += 1
    assert seen == {1, 2, 4, 5, 7}
    assert checked > 5000


def test_surfaces_smooth_and_ordered() -> None:
    foot = _foot()
    t1, t2 = ca.SX.sym("t1"), ca.SX.sym("t2")
    lo, hi = cop_limit_surfaces(t1, t2, foot)
    grad = ca.Function("g", [t1, t2], [ca.jacobian(ca.vertcat(lo, hi), ca.vertcat(t1, t2))])
    f = ca.Function("f", [t1, t2], [lo, hi])
    grid = np.linspace(-0.3, 0.5, 161)
    for a in grid:
        for b in np.linspace(-0.05, 0.6, 66):
            g = np.array(grad(a, b))
            assert np.all(np.isfinite(g))
            lo_v, hi_v = (float(v) for v in f(a, b))
            assert hi_v >= lo_v - 1e-9
    # continuity: a fine step changes the limits by a bounded amount (Lipschitz ~ fl / DELTA)
    x = np.linspace(-0.1, 0.1, 20001)
    lo_v = np.array([float(f(v, 0.0)[0]) for v in x[::10]])
    assert np.max(np.abs(np.diff(lo_v))) < 0.03


def test_smooth_step_serves_numbers_and_casadi_alike() -> None:
    z = np.linspace(-3.0, 3.0, 13)
    sym = ca.SX.sym("z")
    f = ca.Function("s", [sym], [smooth_step(sym)])
    np.testing.assert_allclose([float(f(v)) for v in z], smooth_step(z), rtol=0, atol=1e-15)
    assert smooth_step(0.0) == 0.5
