"""``bobgym evaluate``: score an agent against the push-protocol boundary (docs/training.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bobgym import catalogue


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``evaluate`` sub-command."""
    p = subparsers.add_parser(
        "evaluate", help="score an agent against the push-protocol boundary of its model"
    )
    p.add_argument("--env", required=True, help=", ".join(catalogue.env_ids(scored=True)))
    p.add_argument(
        "--agent",
        required=True,
        help="pretrained (the best shipped agent), ppo (the shipped PPO agent), baseline, expert "
        "(the labeler's plans tracked: slow), or a run "
        "directory / model zip (a pickle: trusted files only)",
    )
    p.add_argument(
        "--push",
        type=Path,
        default=None,
        help="push-protocol boundary (default runs/<model>.push.parquet)",
    )
    p.add_argument(
        "--bob",
        type=Path,
        default=None,
        help="BoB dataset for the secondary scores (default runs/<model>.parquet if present)",
    )
    p.add_argument(
        "--every",
        type=int,
        default=1,
        help="score every N-th point of each direction, counted from the home posture (a cheaper "
        "subset for slow agents; compare agents on the same N)",
    )
    p.add_argument("--workers", type=int, default=1, help="processes")
    p.add_argument("--plot", type=Path, default=None, help="figure of the trials (PNG)")
    p.add_argument("--trials", type=Path, default=None, help="write every trial as JSON lines")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from bobgym.cli import print_result
    from bobgym.evaluation import scoring as S
    from bobgym.labelers.push_boundary import thinned
    from bobgym.training.agents import AgentSpec

    boundary = thinned(S.load_push(args.env, args.push), args.every)
    region = S.find_region(args.env, args.bob)
    make_env = S.env_factory(args.env, boundary)
    agent = AgentSpec(args.agent, args.env, S.push_path(args.env, args.push))
    env = make_env()
    agent(env)  # load once here: a bad agent fails before any worker starts
    env.close()
    result = S.evaluate(args.env, args.agent, boundary, make_env, agent, workers=args.workers,
                        region=region)  # fmt: skip
    if args.plot is not None:
        from bobgym.evaluation.plot import plot_evaluation

        plot_evaluation(result, args.plot, region)
    if args.trials is not None:
        rows = S.trial_rows(result.outcomes, region)
        args.trials.write_text("".join(json.dumps(r) + "\n" for r in rows))
    print_result(result.scores, args.json, summary(result, boundary, args.workers))
    return 0


def summary(result, boundary, workers: int) -> str:
    """The human-readable scores."""
    from bobgym.evaluation.scoring import Protocol

    s = result.scores
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f} %"  # noqa: E731
    num = lambda v, unit="": "n/a" if v is None else f"{v:.2f}{unit}"  # noqa: E731
    pulse = f"{1000 * boundary.duration:.0f} ms pulse on {boundary.body}"
    lines = [
        f"{s['env']}, agent {s['agent']}: {s['n_trials']} trials ({result.runs} runs with the "
        f"searches) in {result.wall_s:.1f} s ({result.runs_per_s:.1f} runs/s, {workers} workers)",
        f"push-protocol boundary ({pulse}): {s['n_points']} points, "
        f"{s['n_points_unsolved']} unsolved by the labeler",
        f"coverage {pct(s['coverage'])} of {s['n_within']} trials with J <= J*, "
        f"excess {pct(s['excess'])} of {s['n_beyond']} with J > {Protocol().over} J* "
        f"({s['n_excess_trials']} excess trials)",
        f"median efficiency J_agent / J*: forward {num(s['median_efficiency_forward'])}, "
        f"backward {num(s['median_efficiency_backward'])}",
        f"largest survivable impulse at home: forward {num(s['max_impulse_forward_Ns'], ' N s')}, "
        f"backward {num(s['max_impulse_backward_Ns'], ' N s')}",
    ]
    if s["n_bob_inside"] is None:
        lines.append("COM-plane BoB: no dataset (pass --bob PATH)")
    else:
        lines.append(
            f"COM-plane BoB: coverage {pct(s['bob_coverage'])} of {s['n_bob_inside']} inside, "
            f"excess {pct(s['bob_excess'])} of {s['n_bob_outside']} outside "
            f"({s['n_bob_unlabeled']} unlabelled)"
        )
    return "\n".join(lines)
