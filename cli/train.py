"""``bobgym train``: train a push-recovery policy with stable-baselines3 (see docs/training.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bobgym import catalogue
from bobgym.training.config import ALGOS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``train`` sub-command."""
    p = subparsers.add_parser(
        "train", help="train a policy (PPO or SAC, or distil the expert: dagger) on a bobgym env"
    )
    p.add_argument(
        "--env",
        required=True,
        help=f"env id: {', '.join(catalogue.env_ids())} (or any with hyperparameters)",
    )
    p.add_argument(
        "--algo",
        required=True,
        help=f"{', '.join(ALGOS)} or dagger (the expert distilled: behaviour cloning, then "
        "DAgger; whole-body standing envs)",
    )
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
    p.add_argument(
        "--init-from",
        type=Path,
        default=None,
        help="ppo: fine-tune the policy of this run directory (e.g. a dagger student)",
    )
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: YAML)")
    p.add_argument("--eval-freq", type=int, default=25_000, help="env steps between evaluations")
    p.add_argument("--save-freq", type=int, default=50_000, help="env steps between checkpoints")
    p.add_argument("--eval-episodes", type=int, default=5, help="episodes per evaluation")
    p.add_argument(
        "--iterations", type=int, default=3, help="dagger: iterations (the first is cloning)"
    )
    p.add_argument("--episodes", type=int, default=100, help="dagger: episodes per iteration")
    p.add_argument("--workers", type=int, default=1, help="dagger: processes collecting episodes")
    p.add_argument("--backend", default="local", help="dagger: local processes or ray")
    p.add_argument(
        "--noise",
        type=float,
        default=None,
        help="dagger: std of the noise on the expert's executed actions (default 0.03)",
    )
    p.add_argument(
        "--push",
        type=Path,
        default=None,
        help="dagger, or ppo with a protocol entry in its YAML: push-protocol boundary (default "
        "runs/<model>.push.parquet)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def command_line(args: argparse.Namespace) -> list[str]:
    """The ``bobgym train`` command with every setting spelled out (recorded in run.json)."""
    words = ["bobgym", "train", "--env", args.env, "--algo", args.algo, "--seed", str(args.seed)]
    for flag in ("timesteps", "hyperparams", "out", "n_envs", "eval_freq", "save_freq",
                 "eval_episodes", "init_from", "push"):  # fmt: skip
        value = getattr(args, flag)
        if value is not None:
            words += [f"--{flag.replace('_', '-')}", str(value)]
    return words + (["--resume"] if args.resume else [])


def dagger_command(args: argparse.Namespace) -> list[str]:
    """The ``bobgym train --algo dagger`` command with every setting spelled out."""
    words = ["bobgym", "train", "--env", args.env, "--algo", "dagger", "--seed", str(args.seed),
             "--iterations", str(args.iterations), "--episodes", str(args.episodes),
             "--workers", str(args.workers), "--out", str(args.out)]  # fmt: skip
    words += ["--noise", str(args.noise)] if args.noise is not None else []
    return words + (["--push", str(args.push)] if args.push else [])


def run_dagger(args: argparse.Namespace) -> int:
    from bobgym.cli import print_result
    from bobgym.training.distill import distill

    if args.out is None:
        args.out = Path("runs/train") / f"dagger_{args.env}_s{args.seed}"
    noise = {} if args.noise is None else {"noise": args.noise}
    record = distill(
        args.env, args.out, iterations=args.iterations, episodes_per_iteration=args.episodes,
        seed=args.seed, workers=args.workers, push=args.push, backend=args.backend,
        progress=not (args.no_progress or args.json), command=dagger_command(args), **noise,
    )  # fmt: skip
    lines = [f"dagger on {args.env}: {len(record['iterations'])} iterations in {args.out}"]
    lines += [
        f"  iteration {it['iteration']}: {it['episodes']} episodes ({it['recovered']} recovered), "
        f"{it['samples']} samples, fit R^2 {it['r2']:.3f}"
        for it in record["iterations"]
    ]
    print_result(record, args.json, "\n".join(lines))
    return 0


def run(args: argparse.Namespace) -> int:
    from bobgym.cli import print_result
    from bobgym.training.train import train

    if args.algo == "dagger":
        return run_dagger(args)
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
        init_from=args.init_from,
        push=args.push,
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
