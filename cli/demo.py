"""``bobgym demo``: the baseline controller recovering from a push, as images and a COM/COP plot."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from bobgym import catalogue
from bobgym.cli import print_result

#: the envs of the baseline standing controller
STAND_ENVS = catalogue.env_ids(baseline=catalogue.STANDING)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="push-recovery demo of the baseline standing controller")
    p.add_argument("--env", default="SegmentedFootStand-v0", choices=STAND_ENVS)
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output directory")
    p.add_argument("--push", type=float, default=50.0, help="push force magnitude (N)")
    p.add_argument("--direction", type=float, default=-1.0, choices=(-1.0, 1.0))
    p.add_argument("--duration", type=float, default=0.1, help="push duration (s)")
    p.add_argument("--onset", type=float, default=0.5, help="push onset (s)")
    p.add_argument("--seconds", type=float, default=3.0, help="length of the run (s)")
    p.add_argument("--fps", type=int, default=25, help="frames per second of the image sequence")
    p.add_argument("--no-video", action="store_true", help="skip rendering (plot and JSON only)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from bobgym.evaluation.demo import push_recovery_demo

    summary = push_recovery_demo(
        env_id=args.env,
        out=args.out,
        push={"magnitude": args.push, "direction": args.direction, "duration": args.duration,
              "onset": args.onset},
        seconds=args.seconds,
        fps=args.fps,
        video=not args.no_video,
        seed=args.seed,
    )  # fmt: skip
    human = (
        f"{args.env}: {'recovered' if summary['recovered'] else 'did not recover'} from a "
        f"{args.push:g} N x {args.duration:g} s push "
        f"({summary['termination'] or 'upright at the end'}); wrote {summary['plot']}"
        + (
            f" and {summary['frames']} frames in {summary['frames_dir']}"
            if summary["frames"]
            else ""
        )
    )
    (Path(args.out) / "summary.json").write_text(json.dumps(summary, indent=2))
    print_result(summary, args.json, human)
    return 0
