"""Speed of the stepping labeler: one label set (SS and DS BSB, SUB, CB1 at one step length) of a
model, wall time on 2 cores.

Goal (issue 16): the full label set of one model at one step length within 10 minutes. The peer
measured in the same run is the footed LIP's label set through the same code path (its SUB is
the closed form).

    python benchmarks/step_speed.py [--model darwin] [--step-length 0.06] [--swing 0,0.01]
                                    [--workers 2] [--spacing S] [--max-points N]
                                    [--max-solve-s S]

``--max-solve-s`` caps each solve's CPU time (a spent one leaves its point unlabeled,
``max_time``): the statuses say how many points a budget costs.
"""

from __future__ import annotations

import argparse
import json

from bobgym.labelers.steppability import StepConfig, run_steps, stepping_models


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="darwin", choices=stepping_models())
    ap.add_argument("--step-length", type=float, default=0.06)
    ap.add_argument("--swing", default="0,0.01", help="dx,dz of the swing ankle (m)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--spacing", type=float, default=None)
    ap.add_argument("--max-points", type=int, default=None)
    ap.add_argument("--max-solve-s", type=float, default=None)
    args = ap.parse_args()
    swing = tuple(float(v) for v in args.swing.split(","))
    peer = run_steps(StepConfig("lip", 0.4, max_points=args.max_points), workers=args.workers)
    cfg = StepConfig(args.model, args.step_length, swing=swing, spacing=args.spacing,
                     max_points=args.max_points, max_solve_s=args.max_solve_s)  # fmt: skip
    res = run_steps(cfg, workers=args.workers)
    report = {
        "model": args.model,
        "step_length": args.step_length,
        "swing": swing,
        "max_solve_s": args.max_solve_s,
        "wall_s": res["wall_s"],
        "solves": res["solves"],
        "statuses": res["statuses"],
        "median_solve_s": res["median_solve_s"],
        "lip_wall_s": peer["wall_s"],
        "ratio_wall_vs_lip": res["wall_s"] / peer["wall_s"],
        "goal_wall_s": 600.0,
    }
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
