"""``bobgym replay``: replay a whole-body BoB's optimal recoveries in MuJoCo."""

from __future__ import annotations

import argparse
from pathlib import Path

from bobgym import catalogue
from bobgym.cli import add_dataset_arguments


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``replay`` sub-command."""
    p = subparsers.add_parser("replay", help="replay BoB optimal recoveries in the MuJoCo env")
    whole_body = catalogue.model_names(family=catalogue.WHOLE_BODY, bob=True)
    p.add_argument("--model", required=True, choices=whole_body)
    add_dataset_arguments(p, "replay")
    p.add_argument("--shrink", type=float, default=0.95, help="initial velocity scale (> 0)")
    p.add_argument("--video", type=Path, default=None, help="write a few replay GIFs here")
    p.add_argument(
        "--push",
        type=Path,
        default=None,
        help="replay this push-protocol boundary instead (bobgym bob --protocol push) at 0.95 "
        "and 1.05 J*",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run_push(args: argparse.Namespace) -> int:
    """``bobgym replay --push PATH``: the push-protocol boundary's recoveries in the env."""
    from bobgym.cli import print_result
    from bobgym.evaluation.push_replay import replay_boundary
    from bobgym.labelers.push_boundary import load_push_boundary, load_push_trajectories

    if not args.push.exists():
        raise ValueError(f"{args.push}: no such push-protocol dataset")
    boundary = load_push_boundary(args.push, args.model)
    trajectories = load_push_trajectories(args.push, args.model)
    res = replay_boundary(boundary, trajectories, workers=args.workers)
    lines = [
        f"Replay of the {args.model} push-protocol boundary {args.push}: {res['points']} points"
    ]
    for f in ("0.95", "1.05"):
        r = res[f]
        lines.append(f"  at {f} J*: {r['recovered']} recovered ({r['planned']} with a plan)")
        lines += [
            f"    x~ {o['x']:+.3f} dir {o['direction']:+d}: {o['reason']}"
            for o in r["outcomes"]
            if (o["reason"] is None) == (f == "1.05")
        ]
    print_result(res, args.json, "\n".join(lines))
    return 0


def run(args: argparse.Namespace) -> int:
    from bobgym.cli import print_result
    from bobgym.evaluation.replay import check_shrink, replay_dataset
    from bobgym.labelers.bob import default_dataset, ensure_dataset

    if args.push is not None:
        return run_push(args)
    check_shrink(args.shrink)  # before a missing dataset is computed
    path = args.dataset or default_dataset(args.model)
    ensure_dataset(args.model, path, spacing=args.spacing, workers=args.workers)
    res = replay_dataset(path, args.model, args.shrink, args.video, workers=args.workers)
    out = res["outside"]
    lines = [
        f"Replay of {args.model} BoB {path} in MuJoCo: {res['recovered']} of {res['n']} recovered "
        f"at velocity x{args.shrink} ({res['recovered_fraction']:.0%}); "
        f"{out['recovered']} of {out['n']} at x{out['scale']} ({out['recovered_fraction']:.0%}; "
        f"{out['planned']} with a feasible plan)",
        *(f"  x~ {f['x']:+.3f} {f['direction']}: {f['reason']}" for f in res["failures"]),
        *(f"  video {v}" for v in res.get("videos", [])),
    ]
    print_result(res, args.json, "\n".join(lines))
    return 0
