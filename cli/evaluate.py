"""``bobgym evaluate``: score an agent against the Boundary of Balance (docs/training.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bobgym import catalogue


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``evaluate`` sub-command."""
    p = subparsers.add_parser("evaluate", help="score an agent against the BoB of its model")
    p.add_argument("--env", required=True, help=", ".join(catalogue.env_ids(scored=True)))
    p.add_argument(
        "--agent",
        required=True,
        help="pretrained, baseline, or a run directory / model zip (a pickle: trusted files only)",
    )
    p.add_argument(
        "--bob", type=Path, default=None, help="BoB dataset (default runs/<model>.parquet)"
    )
    p.add_argument("--workers", type=int, default=1, help="processes")
    p.add_argument("--plot", type=Path, default=None, help="(x, xdot) figure of the trials (PNG)")
    p.add_argument("--trials", type=Path, default=None, help="write every trial as JSON lines")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    from functools import partial

    from bobgym.cli import print_result
    from bobgym.evaluation.scoring import benchmark, evaluate, load_region, trial_rows
    from bobgym.training.agents import AgentSpec
    from bobgym.training.train import make_env

    _, bracket = benchmark(args.env)
    region = load_region(args.env, args.bob)
    env_factory = partial(make_env, args.env, {"random_pushes": False, "reset_noise_scale": 0.0})
    agent = AgentSpec(args.agent, args.env)
    env = env_factory()
    agent(env)  # load once here: a bad agent fails before any worker starts
    joint = env.unwrapped.LEAN_JOINT
    env.close()
    result = evaluate(args.env, args.agent, region, env_factory, agent, (joint, bracket),
                      workers=args.workers)  # fmt: skip
    if args.plot is not None:
        from bobgym.evaluation.plot import plot_evaluation

        plot_evaluation(region, result, args.plot)
    if args.trials is not None:
        rows = trial_rows(region, result.outcomes)
        args.trials.write_text("".join(json.dumps(r) + "\n" for r in rows))
    s = result.scores
    pct = lambda v: "n/a" if v is None else f"{100 * v:.1f} %"  # noqa: E731
    human = "\n".join(
        [
            f"{s['env']}, agent {s['agent']}: {len(result.outcomes)} trials in "
            f"{result.wall_s:.1f} s ({result.trials_per_s:.1f} trials/s, {args.workers} workers)",
            f"coverage {pct(s['coverage'])} of {s['n_inside']} states inside the BoB, "
            f"excess {pct(s['excess'])} of {s['n_outside']} outside ({s['n_unlabeled']} "
            "unlabelled: the BoB is unknown there)",
            f"largest survivable 100 ms push at home: forward {s['max_impulse_forward_Ns']:.2f} "
            f"N s, backward {s['max_impulse_backward_Ns']:.2f} N s",
        ]
        + ([f"lean cannot reach x~ = {result.skipped} m (skipped)"] if result.skipped else [])
    )
    print_result(s, args.json, human)
    return 0
