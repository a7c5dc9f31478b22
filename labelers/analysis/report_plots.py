"""Figures of the state-space report: optimal recoveries (paper Fig. 7) and line fits (Fig. 8).

Stick figures are drawn from MuJoCo's forward kinematics (``mj_kinematics``) of each recovery's
``qpos``: trunk with head, thigh, shank, and the foot triangle ankle-heel-ball with the toe.
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from bobgym.labelers.analysis.indicators import Boundary, Indicators
from bobgym.labelers.analysis.plot import style
from bobgym.labelers.trajectory import Recovery
from bobgym.models import load_model

if TYPE_CHECKING:
    import matplotlib.axes
    import matplotlib.figure

#: times (s) of the stick-figure snapshots, denser early where the push is absorbed
SNAPSHOT_TIMES = (0.0, 0.1, 0.2, 0.35, 0.6, 1.0, 1.6, 3.0)
#: horizontal offset (m) between consecutive stick figures of a strip
STRIP_STEP = 0.7
PUSH = {"max": "forward push (v_max)", "min": "backward push (v_min)"}


def _pyplot() -> ModuleType:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def stick_figure(model: mujoco.MjModel, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """Polylines ``(k, 2)`` in the sagittal (x, z) plane of the body at ``qpos``."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)

    def body(name: str) -> np.ndarray:
        return data.xpos[model.body(name).id][[0, 2]]

    def site(name: str) -> np.ndarray:
        return data.site_xpos[model.site(name).id][[0, 2]]

    head = data.geom_xpos[model.geom("head").id][[0, 2]]
    return {
        "body": np.array([head, body("trunk"), body("pelvis"), body("thigh"), body("shank")]),
        "foot": np.array([body("foot"), site("heel"), body("toe"), body("foot")]),
        "toe": np.array([body("toe"), site("toe_tip")]),
        "head": head[None, :],
    }


def snapshot_indices(t: np.ndarray, times: tuple[float, ...] = SNAPSHOT_TIMES) -> list[int]:
    """Indices of the samples nearest to ``times`` (within the recovery's horizon), no repeats."""
    idx = [int(np.argmin(np.abs(t - s))) for s in times if s <= t[-1] + 1e-9]
    return sorted(set(idx))


def _strip(ax: matplotlib.axes.Axes, model: mujoco.MjModel, rec: Recovery, color: str) -> None:
    for k, i in enumerate(snapshot_indices(rec.t)):
        dx = k * STRIP_STEP
        for name, pts in stick_figure(model, rec.qpos[i]).items():
            if name == "head":
                ax.plot(pts[0, 0] + dx, pts[0, 1], "o", ms=9, mfc="white", color=color)
            else:
                ax.plot(pts[:, 0] + dx, pts[:, 1], "-", lw=2, color=color)
        ax.plot(rec.com[i, 0] + dx, rec.com[i, 1], "o", ms=5, color="k")
        ax.plot(rec.cop[i] + dx, 0.0, "+", ms=9, mew=2, color="tab:orange")
        ax.text(
            dx, -0.04, f"t={rec.t[i]:.2f} s\nmode {rec.modes[i]}", ha="center", va="top", fontsize=7
        )
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_ylim(-0.25, 1.95)
    ax.axis("off")


def plot_recoveries(
    recoveries: list[Recovery],
    foot: tuple[float, float],
    path: Path,
    labels: list[str] | None = None,
) -> None:
    """One row per recovery: COM and COP x over time, and its stick-figure strip (``labels``:
    a prefix of each strip's title)."""
    plt = _pyplot()
    models = {r.model: load_model(r.model) for r in recoveries}
    fig, axes = plt.subplots(
        len(recoveries),
        2,
        figsize=(15, 3.2 * len(recoveries)),
        gridspec_kw={"width_ratios": (1, 3.2)},
        squeeze=False,
    )
    for (ax_t, ax_s), rec, label in zip(axes, recoveries, labels or [""] * len(recoveries)):
        color = style(rec.model)[0]
        ax_t.plot(rec.t, rec.com[:, 0], "o", ms=2.5, color=color, label="COM x")
        ax_t.plot(rec.t, rec.cop, "+", ms=4, color="tab:orange", label="COP x")
        for edge in foot:
            ax_t.axhline(edge, color="0.6", lw=0.8, ls="--")
        ax_t.set_xlabel("t (s)")
        ax_t.set_ylabel("x (m)")
        ax_t.grid(alpha=0.3)
        ax_t.legend(fontsize=7, loc="best")
        seq = " -> ".join(str(m) for m in rec.mode_sequence())
        ax_t.set_title(
            f"{rec.model}, {PUSH[rec.direction]}: x0 = {rec.x:.4f} m, xdot0 = {rec.value:.3f} m/s",
            fontsize=9,
        )
        _strip(ax_s, models[rec.model], rec, color)
        ax_s.set_title(f"{label}contact modes: {seq}", fontsize=9)
    fig.tight_layout()
    _save(fig, path, plt)


def plot_fits(
    boundaries: dict[str, Boundary], indicators: dict[str, Indicators], path: Path
) -> None:
    """One panel per model: BoB samples and the least-squares lines of both segments."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(boundaries), figsize=(5 * len(boundaries), 4.2), squeeze=False)
    for ax, (name, b) in zip(axes[0], boundaries.items()):
        ind = indicators[name]
        color, marker = style(name)
        for v, fit, label in ((b.v_max, ind.upper, "upper"), (b.v_min, ind.lower, "lower")):
            ax.plot(b.x, v, marker, ms=3, color=color, alpha=0.6)
            xs = np.array(fit.x_range)
            ax.plot(
                xs,
                fit.slope * xs + fit.intercept,
                "k-" if label == "upper" else "k--",
                lw=1.2,
                label=f"{label}: {fit.slope:.3f} x {fit.intercept:+.3f} (R^2 {fit.r2:.4f})",
            )
        for edge in (ind.lip.heel, ind.lip.toe):
            ax.axvline(edge, color="0.6", lw=0.8)
        ax.set_title(f"{name} BoB: linear fits (m/s)", fontsize=10)
        ax.set_xlabel("COM x (m)")
        ax.set_ylabel("COM x-velocity (m/s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    _save(fig, path, plt)


def _save(fig: matplotlib.figure.Figure, path: Path, plt: ModuleType) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
