"""Speed of the per-state labeler: the push-protocol boundary's wall time and the ray margin's
seconds per solve.

Goals (issue 15): the segmented model's push-protocol boundary over its grid, both directions,
within 60 s on 2 cores; a ray margin within 1 s per solve (median). The peer measured in the
same run is the LIP's push-protocol boundary through the same code path.

    python benchmarks/push_speed.py [--model segmented] [--workers 2] [--states 6]
                                    [--max-points N]
"""

from __future__ import annotations

import argparse
import json
import statistics

import mujoco
import numpy as np

from bobgym import catalogue
from bobgym.labelers.push_boundary import PushConfig, run_push
from bobgym.labelers.state import StateLabeler
from bobgym.models.posture import stand


def ray_solves(model: str, n: int) -> list[float]:
    """Seconds per solve of the ray margins of ``n`` states: canonical leans (ankle at -0.05
    to 0.05 rad) with the velocities of a rigid ankle rotation at +-0.2 rad/s."""
    lab = StateLabeler(model)
    m, d = lab.mjmodel, mujoco.MjData(lab.mjmodel)
    seconds = []
    for lean, rate in zip(np.linspace(-0.05, 0.05, n), np.resize([0.2, -0.2], n)):
        stand(m, d, {"ankle": float(lean)})
        qvel = np.zeros(m.nv)
        qvel[m.joint("ankle").dofadr[0]] = rate
        margin = lab.margin(d.qpos.copy(), qvel)
        seconds.append(margin.solve_s / 2)  # two solves
    return seconds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="segmented", choices=catalogue.model_names(bob=True))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--states", type=int, default=6, help="states for the ray-margin timing")
    ap.add_argument("--max-points", type=int, default=None)
    args = ap.parse_args()
    peer = run_push(PushConfig("lip", max_points=args.max_points), workers=args.workers)
    res = run_push(PushConfig(args.model, max_points=args.max_points), workers=args.workers)
    rays = ray_solves(args.model, args.states) if args.states else []
    report = {
        "model": args.model,
        "push_wall_s": res["wall_s"],
        "push_solves": res["solves"],
        "push_valid": sum(p["status"] == "ok" for p in res["points"]),
        "push_median_solve_s": res["median_solve_s"],
        "lip_push_wall_s": peer["wall_s"],
        "ratio_wall_vs_lip": res["wall_s"] / peer["wall_s"],
        "ray_median_solve_s": statistics.median(rays) if rays else None,
        "ray_solve_s": rays,
        "goal_push_wall_s": 60.0,
        "goal_ray_solve_s": 1.0,
    }
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
