"""Drawing a stored stepping optimum: the row nearest the asked COM x, its spline, the frames."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from bobgym.labelers import dataset as ds
from bobgym.labelers import steppability as st
from bobgym.labelers.analysis.step_motion import render_motion, stored_optimum
from bobgym.labelers.ocp.transcription import PointResult, knot_times

CFG = st.StepConfig("darwin", 0.057, swing=(0.0, 0.01), boundaries=("ss",))


def _store(out, problem, x: float) -> np.ndarray:
    """One 'solved' SS point at ``x`` whose trajectory is the problem's guess; returns it."""
    opts = CFG.options()
    mesh = SimpleNamespace(problem=problem, n=opts["n_intervals"], mesh_power=opts["mesh_power"])
    par = st.parameters(CFG, problem, x)
    w = problem.guess(x, par[1], knot_times(1.0, mesh.n, mesh.mesh_power), par)
    res = PointResult("ok", 0.4, 0.4, 1.0, 1, 0.0, "none", w)
    row = st._row(CFG, "ss", x, par[1], "max", res, mesh)
    traj = {"model": "darwin", "x": x, "y": par[1], "direction": "max", "nv": problem.nv,
            "w": w.tolist()}  # fmt: skip
    ds.write_part(out, row, traj, st.STEP_SCHEMA)
    return w


def test_the_stored_optimum_nearest_x_is_drawn(tmp_path) -> None:
    out = tmp_path / "darwin.steps.parquet"
    problem = st.make_problem(CFG, "ss")
    home = problem.home_x()
    near = _store(out, problem, home)
    _store(out, problem, home + 0.02)
    row, _, (t, q, qd) = stored_optimum(out, "darwin", "ss", "max", x=home + 0.004)
    assert row["x"] == pytest.approx(home)
    assert t[0] == 0.0 and t[-1] == pytest.approx(problem.fixed_horizon)  # seconds, not tau
    np.testing.assert_allclose(q[0], near[: problem.n_joints], atol=1e-12)
    drawn = render_motion(out, "darwin", "ss", "max", [0.0, 1.5, 3.0], tmp_path / "m.png")
    assert drawn["x"] == pytest.approx(home)
    assert (tmp_path / "m.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="no solved ss min point"):
        stored_optimum(out, "darwin", "ss", "min")
