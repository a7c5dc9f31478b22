"""The ``bobgym`` command: one entry point for users.

Each command family is a module of this package with ``add_parser(subparsers)``, which registers
its sub-command and sets ``func(args) -> int``. Errors are one line on stderr with exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering unless the user chose a backend

#: modules of this package that add sub-commands
COMMANDS = (
    "demo", "blipm", "bob", "steps", "label", "indicators", "report", "train", "evaluate",
    "replay", "estimate",
)  # fmt: skip


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2, as for every other user error
        raise CLIError(message)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every sub-command."""
    parser = _Parser(prog="bobgym", description=__doc__.splitlines()[0])
    from bobgym import __version__

    parser.add_argument("--version", action="version", version=f"bobgym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    return parser


def add_dataset_arguments(p: argparse.ArgumentParser, use: str) -> None:
    """``--dataset`` (a BoB dataset to ``use``, computed there if absent) and the ``--spacing``
    and ``--workers`` of that computation."""
    from pathlib import Path

    from bobgym.labelers import DEFAULT_SPACING

    p.add_argument(
        "--dataset",
        type=Path,
        default=None,
        help=f"BoB dataset to {use}, or to write if absent (default runs/<model>.parquet)",
    )
    p.add_argument(
        "--spacing",
        type=float,
        default=DEFAULT_SPACING,
        help="x~ spacing in m if the BoB is computed (%(default)s)",
    )
    p.add_argument("--workers", type=int, default=1, help="worker processes (solves, replays)")


def print_result(result: dict, as_json: bool, human: str) -> None:
    """Print ``human`` text, or ``result`` as one JSON object with ``--json`` (standard JSON:
    a non-finite float is written as a string, ``"inf"``)."""
    print(json.dumps(_finite(result)) if as_json else human)


def _finite(value):
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def main(argv: list[str] | None = None) -> int:
    """Run the ``bobgym`` command line; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args) or 0)
    except (CLIError, ValueError, FileNotFoundError) as err:
        print(f"bobgym: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bobgym: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
