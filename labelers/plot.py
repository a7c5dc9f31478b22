"""State-space figure of a BoB (paper Fig. 6): BoB segments, analytic LIP lines, foot edges."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_bob(result: dict, path: Path) -> None:
    """Plot the valid BoB points of ``result`` (``run_bob`` summary) with the LIP's Eq. 15 lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bobgym.labelers.lip import lip_boundary, lip_params_from_model
    from bobgym.models import load_model

    lp = lip_params_from_model(load_model("lip"))
    fig, ax = plt.subplots(figsize=(7, 5))
    xs = np.linspace(*lp.x_limits, 400)
    vmin, vmax = lip_boundary(xs, lp)
    ax.plot(xs, vmax, "k--", lw=1, label="LIP analytic (Eq. 15 + friction)")
    ax.plot(xs, vmin, "k--", lw=1)
    pts = result["points"]
    for key, mk in (("v_max", "o"), ("v_min", "s")):
        x = [p["x"] for p in pts if p[key] is not None]
        v = [p[key] for p in pts if p[key] is not None]
        ax.plot(x, v, mk, ms=4, label=f"{result['model']} BoB {key}")
    for edge in (lp.heel, lp.toe):
        ax.axvline(edge, color="0.6", lw=0.8)
    ax.set_xlabel("COM x (m)")
    ax.set_ylabel("COM x-velocity (m/s)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
