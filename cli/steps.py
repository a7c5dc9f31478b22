"""``bobgym steps``: the stepping boundaries (SS and DS BSB, SUB, CB1) of one label set, and the
3-class label of COM states against them."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from bobgym.labelers.steppability import ARMS, BOUNDARIES, stepping_models


def _pair(text: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two numbers 'a,b', got {text!r}") from None
    return a, b


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``steps`` sub-command."""
    p = subparsers.add_parser(
        "steps", help="balanced / steppable / falling: SS and DS BSB, SUB and CB1 of a model"
    )
    p.add_argument("--model", required=True, choices=stepping_models())
    p.add_argument("--step-length", type=float, required=True, help="ankle to ankle, m")
    p.add_argument("--swing", type=_pair, default=(0.0, 0.0),
                   help="swing ankle from the stance ankle at t = 0: 'dx,dz' m (0,0)")  # fmt: skip
    p.add_argument("--stance", choices=("r", "l"), default="r", help="stance leg (r)")
    p.add_argument("--arms", choices=ARMS, default="free", help="arms free or locked (free)")
    p.add_argument("--min-swing-time", type=float, default=None, help="s (default 0.2)")
    p.add_argument("--trunk-pitch", type=float, default=None, metavar="DEG",
                   help="bound the trunk pitch to +-DEG (a variant: no env has it)")  # fmt: skip
    p.add_argument("--boundaries", default=",".join(BOUNDARIES), help="subset of ss,ds,sub,cb1")
    p.add_argument("--spacing", type=float, default=None, help="x grid, m (a tenth of the foot)")
    p.add_argument("--max-points", type=int, default=None, help="cap points per outward chain")
    p.add_argument("--out", type=Path, default=None, help="Parquet dataset (resumes if present)")
    p.add_argument("--plot", type=Path, default=None, help="the regions' figure (PNG)")
    p.add_argument("--label", type=_pair, action="append", default=[],
                   help="label the single-support COM state 'x,xdot' (repeatable)")  # fmt: skip
    p.add_argument("--workers", type=int, default=1, help="solver processes")
    p.add_argument("--max-solve-s", type=float, default=None,
                   help="CPU-time budget per solve, s (spent: max_time, no label)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from bobgym.cli import print_result
    from bobgym.labelers import steppability as st
    from bobgym.parallel import check_workers

    extra = {} if args.min_swing_time is None else {"min_swing_time": args.min_swing_time}
    if args.trunk_pitch is not None:
        extra["trunk_pitch"] = math.radians(args.trunk_pitch)
    cfg = st.StepConfig(
        model=args.model, step_length=args.step_length, swing=args.swing, stance=args.stance,
        arms=args.arms, spacing=args.spacing, max_points=args.max_points,
        max_solve_s=args.max_solve_s,
        boundaries=tuple(b for b in args.boundaries.split(",") if b), **extra,
    )  # fmt: skip
    check_workers(args.workers)
    st.check_step_length(cfg)
    with tqdm(desc=f"steps {cfg.model}", unit="solve", disable=args.json) as bar:
        result = st.run_steps(cfg, out=args.out, workers=args.workers, progress=bar.update)
    regions = st.regions(result.pop("rows"))
    result["labels"] = [{"x": x, "xdot": v, "label": regions.label(x, v)} for x, v in args.label]
    if args.plot is not None:
        st.plot(regions, args.plot)
    names = [f"{b}_{d}" for b in BOUNDARIES for d in ("min", "max") if b in cfg.boundaries]
    lines = [
        f"stepping boundaries of {cfg.model} (hash {result['model_hash']}): step length "
        f"{cfg.step_length} m, swing {cfg.swing}, arms {cfg.arms}; {result['solves']} solves "
        f"{result['statuses']}, wall {result['wall_s']:.1f} s",
        f"{'x (m)':>8} " + " ".join(f"{n:>8}" for n in names),
    ]
    if result["ds_reach_m"] is not None:
        lo, hi = result["ds_reach_m"]
        lines.insert(1, f"DS states (both feet flat at the sampled height) only for x in "
                        f"[{lo:.3f}, {hi:.3f}] m")  # fmt: skip
    for p in result["points"]:
        f = lambda v: f"{v:8.3f}" if isinstance(v, float) else f"{v or '-':>8}"  # noqa: E731
        lines.append(f"{p['x']:8.3f} " + " ".join(f(p.get(n)) for n in names))
    lines += [f"state ({r['x']}, {r['xdot']}): {r['label']}" for r in result["labels"]]
    print_result(result, args.json, "\n".join(lines))
    return 0
