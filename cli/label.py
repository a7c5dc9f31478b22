"""``bobgym label``: ray margins of given states (issue 15): states in, margins and statuses out."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from bobgym import catalogue
from bobgym.parallel import BACKENDS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``label`` sub-command."""
    p = subparsers.add_parser(
        "label", help="recovery margins [s_min, s_max] of whole-body states along their velocity"
    )
    p.add_argument("--model", required=True, choices=catalogue.model_names(bob=True))
    p.add_argument(
        "--states", type=Path, required=True, help="Parquet: qpos, qvel[, mode, pulse_*, id]"
    )
    p.add_argument("--out", type=Path, default=None, help="Parquet margins (resumes if present)")
    p.add_argument("--profile", choices=("env", "paper"), default="env", help="contact profile")
    p.add_argument("--workers", type=int, default=1, help="solver processes (Ray actors)")
    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="local processes, or Ray (RAY_ADDRESS names a cluster)")  # fmt: skip
    p.add_argument("--max-solve-s", type=float, default=None,
                   help="CPU-time budget per solve, s (spent: max_time, no label)")  # fmt: skip
    p.add_argument("--trunk-pitch", type=float, default=None, metavar="DEG",
                   help="bound the trunk pitch to +-DEG (a variant: no env has it)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from bobgym.cli import print_result
    from bobgym.labelers.margins import check_states, label_states, read_states
    from bobgym.labelers.state import StateLabeler
    from bobgym.parallel import check_workers

    if not args.states.exists():
        raise ValueError(f"{args.states}: no such states file")
    check_workers(args.workers)
    trunk = None if args.trunk_pitch is None else math.radians(args.trunk_pitch)
    labeler = StateLabeler(args.model, args.profile, max_solve_s=args.max_solve_s,
                           trunk_pitch=trunk)  # fmt: skip
    check_states(labeler, read_states(args.states))  # before the progress bar shows
    with tqdm(desc=f"label {args.model}", unit="state", disable=args.json) as bar:
        result = label_states(args.model, args.states, args.out, args.workers, args.profile,
                              bar.update, labeler, args.backend, args.max_solve_s)  # fmt: skip
    f = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
    lines = [
        f"{result['states']} states of {args.model} (profile {result['profile']}): "
        f"{result['balanced']} balanced, {result['not_balanced']} not, {result['unknown']} "
        f"unknown (solver failures), {result['resumed']} resumed, wall {result['wall_s']:.1f} s"
    ]
    for r in result["rows"]:
        lines.append(
            f"state {r['id']}: s in [{f(r['s_min'])}, {f(r['s_max'])}] ({r['status_min']} / "
            f"{r['status_max']}), balanced {r['balanced']}, margin {f(r['velocity_margin'])} m/s"
        )
    print_result(result, args.json, "\n".join(lines))
    return 0
