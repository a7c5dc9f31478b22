"""What a stepping label asks of the body: side-view MuJoCo snapshots of a stored optimum.

The optimum is read from a label set's dataset (merged file or part files), its spline integrated
on a fine grid from the stored knots, and the whole-body posture at each requested time rendered
offscreen (``MUJOCO_GL=egl`` or ``osmesa`` headless), one panel per time, in one PNG.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from bobgym import catalogue
from bobgym.labelers import dataset as ds
from bobgym.labelers import steppability as st
from bobgym.labelers.ocp.transcription import knot_times, spline
from bobgym.models import model_hash


def stored_optimum(path: Path, model: str, boundary: str, direction: str, x: float | None = None):
    """The solved row of ``boundary``/``direction`` nearest the COM position ``x`` (default: the
    home COM) in the label set at ``path``, its problem, and its spline ``(t, q, qd)`` in seconds:
    ``(row, problem, (t, q, qd))``."""
    rows, trajs = ds.read_all(Path(path), model, model_hash(model), st.STEP_SCHEMA)
    solved = [
        r for r in rows
        if r["boundary"] == boundary and r["direction"] == direction and r["status"] == "ok"
    ]  # fmt: skip
    if not solved:
        raise ValueError(f"{path}: no solved {boundary} {direction} point of {model}")
    r0 = solved[0]
    cfg = st.StepConfig(
        model, r0["step_length"], swing=(r0["swing_dx"], r0["swing_dz"]), stance=r0["stance"],
        arms=r0["arms"], min_swing_time=r0["min_swing_time"], trunk_pitch=r0.get("trunk_pitch"),
    )  # fmt: skip
    if cfg.family != catalogue.TWO_LEG:
        raise ValueError(f"{model} has no whole body to draw")
    problem = st.make_problem(cfg, boundary)
    at = problem.home_x() if x is None else float(x)
    row = min(solved, key=lambda r: abs(r["x"] - at))
    w = {ds.key(t): t["w"] for t in trajs}[ds.key(row)]
    pulse = st.TOUCHDOWN if boundary == "cb1" else None
    knots = knot_times(problem.horizon, row["n_intervals"], row["mesh_power"], pulse)
    tau, q, qd, _ = spline(knots, np.asarray(w), problem.nv, 8)
    horizon = float(q[0, problem.i_T])
    n = problem.n_joints
    return row, problem, (problem.seconds(tau, q), q[:, :n], qd[:, :n] / horizon)


def render_motion(
    path: Path, model: str, boundary: str, direction: str, times: list[float], out: Path,
    x: float | None = None, size: int = 320, title: str | None = None,
) -> dict:  # fmt: skip
    """Snapshots at ``times`` (s) of :func:`stored_optimum`, seen from the side, as one PNG at
    ``out`` (``title`` before the row's own); returns the row drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    row, problem, (t, q, qd) = stored_optimum(path, model, boundary, direction, x)
    m = problem.model
    data = mujoco.MjData(m)
    camera = mujoco.MjvCamera()
    camera.azimuth, camera.elevation = 90.0, 0.0
    home = problem.home
    camera.lookat[:] = (home[0], 0.0, 0.9 * home[1])
    camera.distance = 4.2 * home[1]
    fig, axes = plt.subplots(1, len(times), figsize=(2.0 * len(times), 2.4), squeeze=False)
    with mujoco.Renderer(m, size, size) as renderer:
        for ax, when in zip(axes[0], times):
            i = int(np.argmin(np.abs(t - when)))
            data.qpos[:], data.qvel[:], _ = problem.feet.full(q[i], qd[i])
            mujoco.mj_forward(m, data)
            renderer.update_scene(data, camera)
            ax.imshow(renderer.render())
            ax.set_axis_off()
            ax.set_title(f"t = {t[i]:.2f} s", fontsize=8)
    name = f"{model} {boundary} {direction} at x = {row['x']:+.4f} m: {row['value']:+.3f} m/s"
    fig.suptitle(f"{title}: {name}" if title else name, fontsize=9)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return row
