"""The shipped hyperparameters as rl-zoo3 reads them (``training/hyperparams/rl_zoo3/<algo>.yml``).

rl-zoo3 evaluates a ``policy_kwargs`` string as Python, so an activation is the class
(``nn.Tanh``), where our files name it (``tanh``) and evaluate nothing. :func:`zoo_table` turns
each entry into rl-zoo3's form: ``policy_kwargs`` becomes a ``dict(...)`` expression, everything
else is kept (YAML anchors resolved). With these files rl-zoo3 trains bobgym's envs::

    python -m rl_zoo3.train --algo ppo --env SegmentedFootStand-v0 --gym-packages bobgym \\
        -conf training/hyperparams/rl_zoo3/ppo.yml

``python -m bobgym.training.zoo`` writes them; ``--check`` fails if the shipped ones are stale.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

import yaml

from bobgym.training.config import ACTIVATIONS, ALGOS, default_file, load_hyperparams

ZOO_DIR = Path(__file__).parent / "hyperparams" / "rl_zoo3"
HEADER = (
    "# rl-zoo3's copy of ../{algo}.yml, written by `python -m bobgym.training.zoo`: do not edit.\n"
    "# python -m rl_zoo3.train --algo {algo} --env ENV_ID --gym-packages bobgym -conf THIS_FILE\n"
)


def zoo_entry(entry: dict) -> dict:
    """One hyperparameter entry in rl-zoo3's form."""
    out = copy.deepcopy(entry)  # no shared mappings: the file has no YAML aliases
    if "policy_kwargs" in out:
        kwargs = dict(out["policy_kwargs"])
        if "activation_fn" in kwargs:
            kwargs["activation_fn"] = _Name(f"nn.{ACTIVATIONS[kwargs['activation_fn']]}")
        out["policy_kwargs"] = _python(kwargs)
    return out


class _Name(str):
    """A Python name, written unquoted."""


def _python(value) -> str:
    """``value`` (YAML data) as a Python expression; mappings as ``dict(key=value, ...)``."""
    if isinstance(value, dict):
        return "dict(" + ", ".join(f"{k}={_python(v)}" for k, v in value.items()) + ")"
    if isinstance(value, list):
        return "[" + ", ".join(_python(v) for v in value) + "]"
    return str(value) if isinstance(value, _Name) else repr(value)


def zoo_table(algo: str) -> dict:
    """Every entry of the shipped ``<algo>.yml`` (each checked as ``bobgym train`` checks it) in
    rl-zoo3's form."""
    table = yaml.safe_load(default_file(algo).read_text())
    for env_id in table:
        load_hyperparams(algo, env_id)
    return {env_id: zoo_entry(entry) for env_id, entry in table.items()}


def zoo_text(algo: str) -> str:
    """The rl-zoo3 file of ``algo``."""
    body = yaml.safe_dump(zoo_table(algo), sort_keys=False, width=1000)
    return HEADER.format(algo=algo) + body


def main(argv: list[str] | None = None) -> int:
    """Write (or ``--check``) the rl-zoo3 files of every algorithm."""
    parser = argparse.ArgumentParser(prog="python -m bobgym.training.zoo", description=__doc__)
    parser.add_argument("--out", type=Path, default=ZOO_DIR, help="directory (default: shipped)")
    parser.add_argument("--check", action="store_true", help="fail if a file differs")
    args = parser.parse_args(argv)
    stale = []
    for algo in ALGOS:
        path, text = args.out / f"{algo}.yml", zoo_text(algo)
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(str(path))
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
    if stale:
        print(f"stale rl-zoo3 files (run python -m bobgym.training.zoo): {stale}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
