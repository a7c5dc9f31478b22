"""``bobgym blipm``: the bLIPM paper's Fig. 5 runs (scenario, push sweep, constant force)."""

from __future__ import annotations

import argparse
import json

from bobgym.cli import CLIError

DEFAULT_TORQUES = tuple(range(150, 951, 50))


def add_parser(subparsers) -> None:
    """Register ``bobgym blipm scenario|push-sweep|constant-force``."""
    parser = subparsers.add_parser("blipm", help="bipedal LIP model: reproduce the paper's Fig. 5")
    sub = parser.add_subparsers(dest="blipm_command", required=True, parser_class=type(parser))

    scen = sub.add_parser("scenario", help="Fig. 5A: walk, stop, pushes, restart (15 s)")
    scen.add_argument("--plot", metavar="PNG", help="save a Fig. 5A-style plot")
    scen.add_argument("--swing-torque-limit", type=float, default=None, metavar="NM")
    scen.add_argument("--json", action="store_true", help="print one JSON object")
    scen.set_defaults(func=_scenario)

    sweep = sub.add_parser("push-sweep", help="Fig. 5B: max 100 ms standing push vs tau_max")
    sweep.add_argument(
        "--torques",
        type=float,
        nargs="+",
        default=list(DEFAULT_TORQUES),
        metavar="NM",
        help="swing torque limits (default 150 to 950 N m in steps of 50)",
    )
    sweep.add_argument("--push-step", type=float, default=20.0, help="push grid step, %% bw")
    sweep.add_argument("--push-tol", type=float, default=1.0, help="refinement tolerance, %% bw")
    sweep.add_argument("--speed-tol", type=float, default=0.02, help="bisection tolerance, m/s")
    sweep.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    sweep.add_argument("--plot", metavar="PNG", help="save a Fig. 5B-style plot")
    sweep.add_argument("--json", action="store_true", help="print one JSON object")
    sweep.set_defaults(func=_push_sweep)

    const = sub.add_parser("constant-force", help="Fig. 5C: max constant push / pull at 1.25 m/s")
    const.add_argument("--target-speed", type=float, default=1.25, metavar="M_S")
    const.add_argument("--tol", type=float, default=0.25, help="bisection tolerance, %% bw")
    const.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    const.add_argument("--json", action="store_true", help="print one JSON object")
    const.set_defaults(func=_constant_force)


def _positive(name: str, value: float) -> None:
    if not value > 0:
        raise CLIError(f"{name} must be positive, got {value}")


def _scenario(args: argparse.Namespace) -> int:
    from bobgym.training.blipm_experiments import plot_scenario, scenario

    if args.swing_torque_limit is not None:
        _positive("--swing-torque-limit", args.swing_torque_limit)
    result = scenario(args.swing_torque_limit)
    if args.plot:
        plot_scenario(result, args.plot)
    out = {"summary": result["summary"], "events": result["events"]}
    if args.json:
        print(json.dumps(out))
        return 0
    s = result["summary"]
    lines = ["bLIPM Fig. 5A scenario (15 s)"] + [f"  {k}: {v}" for k, v in s.items()]
    steps = sum(1 for e in result["events"] if e["type"] == "touchdown")
    lines.append(f"  touch-downs in all: {steps}")
    if args.plot:
        lines.append(f"  plot: {args.plot}")
    print("\n".join(lines))
    return 0


def _push_sweep(args: argparse.Namespace) -> int:
    from bobgym.training.blipm_experiments import plot_push_sweep, push_sweep

    for t in args.torques:
        _positive("--torques", t)
    _positive("--push-step", args.push_step)
    _positive("--push-tol", args.push_tol)
    _positive("--speed-tol", args.speed_tol)
    _positive("--workers", args.workers)
    rows = push_sweep(
        args.torques,
        args.push_step,
        args.push_tol,
        args.speed_tol,
        workers=args.workers,
        progress=not args.json,
    )
    if args.plot:
        plot_push_sweep(rows, args.plot)
    if args.json:
        print(json.dumps({"push_duration_s": 0.1, "rows": rows}))
        return 0
    print("tau_max N m | max push fwd % bw | max push back % bw | max steady speed m/s")
    for r in rows:
        print(
            f"{r['tau_max']:11.0f} | {r['max_push_forward_bw']:17.1f} | "
            f"{r['max_push_backward_bw']:18.1f} | {r['max_steady_speed']:20.2f}"
        )
    return 0


def _constant_force(args: argparse.Namespace) -> int:
    from bobgym.training.blipm_experiments import constant_force_limits

    _positive("--tol", args.tol)
    _positive("--workers", args.workers)
    if not 0 < args.target_speed <= 2.5:
        raise CLIError(f"--target-speed must lie in (0, 2.5] m/s, got {args.target_speed}")
    result = constant_force_limits(
        args.target_speed, args.tol, workers=args.workers, progress=not args.json
    )
    if args.json:
        print(json.dumps(result))
        return 0
    print(
        f"walking at {result['target_speed']} m/s: max constant push "
        f"{result['max_push_bw']:+.2f} % bw, max constant pull {result['max_pull_bw']:+.2f} % bw"
    )
    return 0
