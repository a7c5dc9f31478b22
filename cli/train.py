"""``bobgym train``: train a push-recovery policy with stable-baselines3 (see docs/training.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bobgym import catalogue
from bobgym.training.config import ALGOS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``train`` sub-command."""
    p = subparsers.add_parser("train", help="train a policy (PPO or SAC) on a bobgym env")
    p.add_argument(
        "--env",
        required=True,
        help=f"env id: {', '.join(catalogue.env_ids())} (or any with hyperparameters)",
    )
    p.add_argument("--algo", required=True, help=" or ".join(ALGOS))
    p.add_argument("--timesteps", type=int, default=None, help="total env steps (default: YAML)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--hyperparams", type=Path, default=None, help="YAML per env id (default: shipped file)"
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="run directory (default runs/train/<algo>_<env>_s<seed>)",
    )
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: YAML)")
    p.add_argument("--eval-freq", type=int, default=25_000, help="env steps between evaluations")
    p.add_argument("--save-freq", type=int, default=50_000, help="env steps between checkpoints")
    p.add_argument("--eval-episodes", type=int, default=5, help="episodes per evaluation")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def command_line(args: argparse.Namespace) -> list[str]:
    """The ``bobgym train`` command with every setting spelled out (recorded in run.json)."""
    words = ["bobgym", "train", "--env", args.env, "--algo", args.algo, "--seed", str(args.seed)]
    for flag in ("timesteps", "hyperparams", "out", "n_envs", "eval_freq", "save_freq",
                 "eval_episodes"):  # fmt: skip
        value = getattr(args, flag)
        if value is not None:
            words += [f"--{flag.replace('_', '-')}", str(value)]
    return words + (["--resume"] if args.resume else [])


def run(args: argparse.Namespace) -> int:
    from bobgym.cli import print_result
    from bobgym.training.train import train

    record = train(
        env_id=args.env,
        algo=args.algo,
        timesteps=args.timesteps,
        seed=args.seed,
        hyperparams=args.hyperparams,
        out=args.out,
        resume=args.resume,
        n_envs=args.n_envs,
        eval_freq=args.eval_freq,
        save_freq=args.save_freq,
        eval_episodes=args.eval_episodes,
        progress=not (args.no_progress or args.json),
        command=command_line(args),
    )
    last = record["sessions"][-1]
    human = (
        f"{record['algo']} on {record['env']} (seed {record['seed']}): "
        f"{record['timesteps']} steps in {record['run_dir']}"
        + (
            f"; this session {last['end_timesteps'] - last['start_timesteps']} steps in "
            f"{last['wall_s']:.1f} s ({last['steps_per_s']} steps/s)"
            if last.get("steps_per_s")
            else ""
        )
    )
    print_result(record, args.json, human)
    return 0
