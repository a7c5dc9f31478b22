"""``bobgym indicators``: balance indicators of a model's BoB and the margins of one COM state."""

from __future__ import annotations

import argparse

from bobgym import catalogue
from bobgym.cli import add_dataset_arguments

#: the paper's example state of Table 2 (m, m/s)
DEFAULT_STATE = (-0.1, 0.5)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``indicators`` sub-command."""
    p = subparsers.add_parser("indicators", help="BoB balance indicators and state margins")
    p.add_argument("--model", required=True, choices=catalogue.model_names(bob=True))
    p.add_argument(
        "--state",
        nargs=2,
        type=float,
        metavar=("X", "XDOT"),
        default=DEFAULT_STATE,
        help="COM state in m and m/s (default: the paper's Table 2 state %(default)s)",
    )
    add_dataset_arguments(p, "reuse")
    p.add_argument(
        "--y", type=float, default=None, help="COM height y~ of the BoB in m (default: lip_y0)"
    )
    p.add_argument(
        "--fit-range",
        nargs=2,
        type=float,
        metavar=("LO", "HI"),
        default=None,
        help="x-window of the line fits in m (default: inner half of the BoB's x-extent)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from bobgym.cli import print_result
    from bobgym.labelers.analysis.indicators import Boundary, check_state, from_boundary
    from bobgym.labelers.bob import default_dataset, default_y, ensure_dataset

    check_state(*args.state)  # before a missing dataset is computed
    path = args.dataset or default_dataset(args.model)
    y = default_y(args.model) if args.y is None else args.y
    rows = ensure_dataset(args.model, path, y, args.spacing, args.workers)
    b = Boundary.from_rows(rows, y)
    ind = from_boundary(args.model, b, tuple(args.fit_range) if args.fit_range else None)
    res = ind.to_json(tuple(args.state))
    s = res["state"]
    lines = [
        f"Balance indicators of {args.model} (BoB {path}; foot edges heel {ind.lip.heel:.3f} m, "
        f"toe {ind.lip.toe:.3f} m; equivalent LIP y0 {ind.lip.y0} m, "
        f"omega {ind.lip.omega:.3f} 1/s)",
        f"Omega_upper {res['omega_upper']:8.4f} 1/s  R^2 {res['r2_upper']:.5f}  "
        f"fit x in [{ind.upper.x_range[0]:.3f}, {ind.upper.x_range[1]:.3f}] m  "
        f"y0' = g/Omega^2 = {res['y0_upper']:.4f} m",
        f"Omega_lower {res['omega_lower']:8.4f} 1/s  R^2 {res['r2_lower']:.5f}  "
        f"fit x in [{ind.lower.x_range[0]:.3f}, {ind.lower.x_range[1]:.3f}] m  "
        f"y0' = g/Omega^2 = {res['y0_lower']:.4f} m",
        f"reachable margins (rest position beyond the foot edge): "
        f"Delta_R- {res['dR_minus']:.4f} m, Delta_R+ {res['dR_plus']:.4f} m",
        f"stabilising moment Delta_R m g: rear {res['moment_minus']:.2f} N m, "
        f"front {res['moment_plus']:.2f} N m",
        f"viable margins (BoB x-extent beyond the foot edge): Delta_V- {res['dV_minus']:.4f} m, "
        f"Delta_V+ {res['dV_plus']:.4f} m",
        f"state (x, xdot) = ({s['x']}, {s['xdot']}): XCoM {s['xcom']:.4f} m, "
        f"MOS {s['mos']:.4f} m ({s['mos_side']}), MOS' {s['mos_prime']:.4f} m, "
        f"eMOS = MOS' + Delta_R {s['emos']:.4f} m ({s['side']}); negative = unbalanced",
    ]
    print_result(res, args.json, "\n".join(lines))
    return 0
