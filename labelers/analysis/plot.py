"""State-space figure of BoBs (paper Fig. 6): BoB segments, analytic LIP lines, foot edges."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bobgym import catalogue

if TYPE_CHECKING:
    import matplotlib.axes
    import matplotlib.figure

#: colour and marker of each model's points (others: :data:`OTHER`)
STYLE = {"segmented": ("tab:red", "o"), "flat": ("tab:blue", "s"), "lip": ("tab:green", "^")}
OTHER = ("tab:gray", "x")


def style(model: str) -> tuple[str, str]:
    """Colour and marker of ``model``'s points."""
    return STYLE.get(model, OTHER)


def plot_bob(results: dict | list[dict], path: Path) -> None:
    """Plot the valid points of one or more ``run_bob`` summaries with the LIP's Eq. 15 lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bobgym.labelers.analysis.lip import lip_boundary, lip_params_from_model
    from bobgym.models import load_model

    results = [results] if isinstance(results, dict) else results
    lp = lip_params_from_model(load_model("lip"))
    fig, ax = plt.subplots(figsize=(7, 5))
    xs = np.linspace(*lp.x_limits, 400)
    vmin, vmax = lip_boundary(xs, lp)
    ax.plot(xs, vmax, "k--", lw=1, label="LIP analytic (Eq. 15 + friction)")
    ax.plot(xs, vmin, "k--", lw=1)
    for res in results:
        color, marker = style(res["model"])
        for key in ("v_max", "v_min"):
            pts = sorted((p["x"], p[key]) for p in res["points"] if p[key] is not None)
            if pts:
                x, v = zip(*pts)
                label = f"{res['model']} BoB" if key == "v_max" else None
                ax.plot(x, v, marker=marker, ms=3, lw=1, color=color, label=label)
    whole_body = catalogue.model_names(family=catalogue.WHOLE_BODY)
    body = [p["x"] for r in results if r["model"] in whole_body for p in r["points"]]
    if body:  # whole-body regions are far narrower than the LIP's friction limits: zoom in
        ax.set_xlim(min(body) - 0.15, max(body) + 0.15)
        ax.set_ylim(-2.0, 2.0)
    for edge in (lp.heel, lp.toe):
        ax.axvline(edge, color="0.6", lw=0.8)
    save_state_plane(fig, ax, path, "COM x (m)", "COM x-velocity (m/s)")


def save_state_plane(
    fig: matplotlib.figure.Figure, ax: matplotlib.axes.Axes, path: Path, xlabel: str, ylabel: str
) -> None:
    """Label, legend and grid an (x, xdot) axes, write the figure to ``path`` and close it."""
    import matplotlib.pyplot as plt

    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
