"""``bobgym blipm``: the bLIPM paper's Fig. 5 runs (scenario, push sweep, constant force) and the
push comparison of a trained agent with the reactive controller (``compare``)."""

from __future__ import annotations

import argparse
import json

from bobgym import catalogue

DEFAULT_TORQUES = tuple(range(150, 951, 50))
AGENT_HELP = (
    "controller (the paper's reactive controller), pretrained (the agent shipped for --agent-env)"
    " or a run directory / model zip (SB3 pickles: only files you trust)"
)


def _add_agent(parser, default: str) -> None:
    parser.add_argument("--agent", default=default, metavar="AGENT", help=AGENT_HELP)
    parser.add_argument(
        "--agent-env",
        default="BLIPMStand-v0",
        metavar="ID",
        help="env the agent was trained on: "
        f"{' or '.join(catalogue.env_ids(family=catalogue.BLIPM))} (default BLIPMStand-v0)",
    )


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
    _add_agent(sweep, "controller")
    sweep.set_defaults(func=_push_sweep)

    comp = sub.add_parser(
        "compare",
        help="an agent vs the reactive controller: max 100 ms push standing and walking",
    )
    _add_agent(comp, "pretrained")
    comp.add_argument("--swing-torque-limit", type=float, default=None, metavar="NM")
    comp.add_argument("--target-speed", type=float, default=1.25, metavar="M_S",
                      help="walking speed of the walking pushes (default 1.25)")  # fmt: skip
    comp.add_argument("--push-step", type=float, default=20.0, help="push grid step, %% bw")
    comp.add_argument("--push-tol", type=float, default=1.0, help="refinement tolerance, %% bw")
    comp.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    comp.add_argument("--json", action="store_true", help="print one JSON object")
    comp.set_defaults(func=_compare)

    const = sub.add_parser("constant-force", help="Fig. 5C: max constant push / pull at 1.25 m/s")
    const.add_argument("--target-speed", type=float, default=1.25, metavar="M_S")
    const.add_argument("--tol", type=float, default=0.25, help="bisection tolerance, %% bw")
    const.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    const.add_argument("--json", action="store_true", help="print one JSON object")
    const.set_defaults(func=_constant_force)


def _scenario(args: argparse.Namespace) -> int:
    from bobgym.evaluation.blipm_fig5 import plot_scenario, scenario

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


def _policy(args: argparse.Namespace):
    from bobgym.evaluation.blipm_agent import BLIPMPolicy

    return BLIPMPolicy(args.agent, args.agent_env)


def _push_sweep(args: argparse.Namespace) -> int:
    from bobgym.evaluation.blipm_fig5 import PUSH_DURATION, plot_push_sweep, push_sweep

    rows = push_sweep(
        args.torques,
        args.push_step,
        args.push_tol,
        args.speed_tol,
        workers=args.workers,
        progress=not args.json,
        policy=_policy(args),
    )
    if args.plot:
        plot_push_sweep(rows, args.plot)
    if args.json:
        print(json.dumps({"push_duration_s": PUSH_DURATION, "agent": args.agent, "rows": rows}))
        return 0
    print(f"agent: {args.agent}")
    print("tau_max N m | max push fwd % bw | max push back % bw | max steady speed m/s")
    for r in rows:
        print(
            f"{r['tau_max']:11.0f} | {r['max_push_forward_bw']:17.1f} | "
            f"{r['max_push_backward_bw']:18.1f} | {r['max_steady_speed']:20.2f}"
        )
    return 0


def _constant_force(args: argparse.Namespace) -> int:
    from bobgym.evaluation.blipm_fig5 import constant_force_limits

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


def _compare(args: argparse.Namespace) -> int:
    from bobgym.evaluation.blipm_agent import BLIPMPolicy
    from bobgym.evaluation.blipm_fig5 import PUSH_DURATION, compare

    policies = [_policy(args)]
    if not policies[0].is_controller:  # the controller at 1 ms and at the agent's rate
        policies.append(BLIPMPolicy())
        if policies[0].frame_skip != 1:
            policies.append(BLIPMPolicy(decision_steps=policies[0].frame_skip))
    rows = compare(
        policies,
        args.swing_torque_limit,
        args.target_speed,
        args.push_step,
        args.push_tol,
        workers=args.workers,
        progress=not args.json,
    )
    if args.json:
        summary = {"push_duration_s": PUSH_DURATION, "target_speed": args.target_speed}
        print(json.dumps({**summary, "rows": rows}))
        return 0
    print(
        f"100 ms pushes, tau_max {rows[0]['tau_max']:.0f} N m; walking at {args.target_speed} m/s"
    )
    print("agent | stand fwd % bw (N s) | stand back | walk fwd | walk back | walking speed m/s")
    for r in rows:
        cells = [
            f"{r[f'{k}_bw']:.1f} ({r[f'{k}_Ns']:.1f})"
            for k in (
                "max_standing_push_forward",
                "max_standing_push_backward",
                "max_walking_push_forward",
                "max_walking_push_backward",
            )
        ]
        speed = "fell" if r["walking_speed"] is None else f"{r['walking_speed']:.3f}"
        print(" | ".join([r["agent"], *cells, speed]))
    return 0
