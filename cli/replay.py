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
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from bobgym.cli import print_result
    from bobgym.evaluation.replay import check_shrink, replay_dataset
    from bobgym.labelers.bob import default_dataset, ensure_dataset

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
