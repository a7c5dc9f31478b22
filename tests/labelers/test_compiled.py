"""Compiled CasADi functions: same values, cached on disk, a fallback without a compiler, and the
block-assembled NLP derivatives equal to CasADi's own."""

from __future__ import annotations

import shutil

import casadi as ca
import numpy as np
import pytest

from bobgym.labelers.bob import make_problem, transcription_options
from bobgym.labelers.ocp.compiled import cache_dir, compiled
from bobgym.labelers.ocp.transcription import Transcription


def _toy() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("toy", [x], [ca.sin(x) * x[0] + x[2] ** 3])


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler on this machine")
def test_compiled_matches_and_is_cached(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("BOBGYM_CACHE", str(tmp_path))
    f = _toy()
    g = compiled(f)
    assert g.class_name() == "External"
    x = np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(np.array(g(x)), np.array(f(x)), rtol=1e-14)
    libs = list(cache_dir().glob("toy_*.so"))
    assert len(libs) == 1
    stamp = libs[0].stat().st_mtime_ns
    compiled(f)  # reused, not rebuilt
    assert list(cache_dir().glob("toy_*.so")) == libs and libs[0].stat().st_mtime_ns == stamp
    assert not list(cache_dir().glob("*.part"))


def test_without_a_working_compiler_the_function_is_kept(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("BOBGYM_CACHE", str(tmp_path))
    f = _toy()
    monkeypatch.setenv("CC", "no-such-compiler-anywhere")
    assert compiled(f) is f
    monkeypatch.setenv("CC", "false")  # exists, always fails
    with pytest.warns(UserWarning, match="uncompiled"):
        assert compiled(f) is f
    assert not list(cache_dir().glob("*.so"))


@pytest.mark.parametrize("name", ["flat", "segmented"])
def test_block_derivatives_equal_casadi(name: str) -> None:
    """The constraint Jacobian and the Lagrangian's Hessian assembled from per-point blocks equal
    CasADi's own at a random point (a short mesh with interior points)."""
    problem = make_problem(name)
    cfg = {**transcription_options(name), "n_intervals": 5, "block_derivatives": False}
    tr = Transcription(problem, **cfg)
    ref = tr.solver
    ours = Transcription(problem, **{**cfg, "block_derivatives": True}).solver
    rng = np.random.default_rng(3)
    w = problem.guess(problem.home_x(), 1.12, tr.t)
    w = w + 0.05 * rng.standard_normal(w.shape)
    par = np.array([0.02, 1.12, 1.0, -1.0])
    lam_g = rng.standard_normal(ref.get_function("nlp_jac_g").size1_out(0))
    for fname, args in (("nlp_jac_g", (w, par)), ("nlp_hess_l", (w, par, 0.8, lam_g))):
        a = ref.get_function(fname)(*args)
        b = ours.get_function(fname)(*args)
        a, b = (a, b) if isinstance(a, tuple) else ((a,), (b,))
        for x, y in zip(a, b):
            x, y = np.array(ca.DM(x)), np.array(ca.DM(y))
            assert np.abs(y).max() > 0
            np.testing.assert_allclose(y, x, rtol=0, atol=1e-9 * np.abs(x).max())
