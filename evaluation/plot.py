"""The ``bobgym evaluate --plot`` figure: the (x, xdot) plane with the BoB and every trial."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bobgym.evaluation.scoring import Evaluation, Region
from bobgym.labelers.analysis.plot import save_state_plane


def plot_evaluation(region: Region, evaluation: Evaluation, path: Path) -> None:
    """BoB segments, and each post-push state marked recovered (o) or not (x)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    ax.fill_between(region.x, region.v_min, region.v_max, color="tab:blue", alpha=0.12, lw=0)
    ax.plot(region.x, region.v_max, "-", color="tab:blue", lw=1.2, label="BoB")
    ax.plot(region.x, region.v_min, "-", color="tab:blue", lw=1.2)
    states = np.array([(o.x, o.xdot, o.recovered) for o in evaluation.outcomes]).reshape(-1, 3)
    ok = states[:, 2] > 0
    ax.plot(states[ok, 0], states[ok, 1], "o", ms=3.5, color="tab:green", label="recovered")
    ax.plot(states[~ok, 0], states[~ok, 1], "x", ms=3.5, color="tab:red", label="not recovered")
    s = evaluation.scores
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f} %"  # noqa: E731
    ax.set_title(
        f"{s['env']}, agent {s['agent']}: coverage {pct(s['coverage'])}, excess {pct(s['excess'])}",
        fontsize=10,
    )
    save_state_plane(
        fig, ax, path, "COM x after the push (m)", "COM x-velocity after the push (m/s)"
    )
