"""The ``bobgym evaluate --plot`` figure: the trials against the push-protocol boundary, and
their post-pulse states in the (x, xdot) plane with the BoB."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bobgym.evaluation.scoring import Evaluation, Outcome, Protocol, Region
from bobgym.labelers.analysis.plot import save_state_plane


def plot_evaluation(evaluation: Evaluation, path: Path, region: Region | None = None) -> None:
    """Left: signed impulse (forward > 0) against x~, with J*, J_agent and each trial marked
    recovered (o), not (x) or excess (*). Right: the post-pulse states and the BoB if given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, plane) = plt.subplots(1, 2, figsize=(12, 5))
    for d in (1, -1):
        rows = [(r.point.x, r.point.impulse, r.j_agent) for r in evaluation.points
                if r.point.direction == d]  # fmt: skip
        if rows:
            x, j_star, j_agent = np.array(rows).T
            ax.plot(x, d * j_star, "-", color="tab:blue", lw=1.2, label="J*" if d > 0 else None)
            ax.plot(x, d * j_agent, "--", color="tab:purple", lw=1.2,
                    label="J_agent" if d > 0 else None)  # fmt: skip
    trials = np.array([_trial(o) for o in evaluation.outcomes]).reshape(-1, 6)
    ok, beyond = trials[:, 4] > 0, trials[:, 5] > 0
    for mask, style, color, label in (
        (ok & ~beyond, "o", "tab:green", "recovered"),
        (~ok, "x", "tab:red", "not recovered"),
        (ok & beyond, "*", "tab:orange", "excess"),
    ):
        ax.plot(trials[mask, 0], trials[mask, 1], style, ms=4, color=color, label=label)
        plane.plot(trials[mask, 2], trials[mask, 3], style, ms=4, color=color, label=label)
    s = evaluation.scores
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f} %"  # noqa: E731
    ax.set_title(
        f"{s['env']}, agent {s['agent']}: coverage {pct(s['coverage'])}, excess {pct(s['excess'])}",
        fontsize=10,
    )
    ax.set_xlabel("x~ of the lean (m)")
    ax.set_ylabel("impulse (N s, forward > 0)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    if region is not None:
        plane.fill_between(region.x, region.v_min, region.v_max, color="tab:blue", alpha=0.12,
                           lw=0)  # fmt: skip
        plane.plot(region.x, region.v_max, "-", color="tab:blue", lw=1.2, label="BoB")
        plane.plot(region.x, region.v_min, "-", color="tab:blue", lw=1.2)
        plane.set_title(
            f"BoB coverage {pct(s['bob_coverage'])}, excess {pct(s['bob_excess'])}", fontsize=10
        )
    save_state_plane(
        fig, plane, path, "COM x after the push (m)", "COM x-velocity after the push (m/s)"
    )


def _trial(o: Outcome) -> tuple:
    """(x~, signed J, post-pulse x, xdot, recovered, beyond the excess threshold) of a trial."""
    t = o.trial
    beyond = t.impulse > Protocol().over * t.target
    return (t.x_target, t.direction * t.impulse, o.x, o.xdot, o.recovered, beyond)
