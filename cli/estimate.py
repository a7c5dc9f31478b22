"""``bobgym estimate`` (the learned balance estimator on states, or its held-out metrics) and
``bobgym train-estimator`` (reproduce one from scratch, resumable)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bobgym import catalogue
from bobgym.parallel import BACKENDS


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``estimate`` and ``train-estimator`` sub-commands."""
    models = catalogue.model_names(bob=True)
    p = subparsers.add_parser("estimate", help="balance class and margin of states, learned")
    p.add_argument("--model", required=True, choices=models)
    p.add_argument("--estimator", type=Path, default=None,
                   help="artifact directory (default: the shipped one)")  # fmt: skip
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--state", help="'qpos,...;qvel,...;mode' of one state (mode default 1)")
    what.add_argument("--states", type=Path, help="Parquet states file (qpos, qvel[, mode])")
    what.add_argument(
        "--evaluate",
        action="store_true",
        help="metrics on the artifact's held-out samples, beside the peers",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run_estimate)

    t = subparsers.add_parser("train-estimator", help="label states and train an estimator")
    t.add_argument("--model", required=True, choices=models)
    t.add_argument(
        "--episodes",
        default="5,2,2",
        help="episodes per agent for the train, test and shift splits (%(default)s)",
    )
    t.add_argument(
        "--chains",
        default=None,
        help="keep only these chains per split, e.g. 'train=0-7,10;shift=0,5'",
    )
    t.add_argument("--active", type=int, default=0,
                   help="states an active-learning round adds (%(default)s: none)")  # fmt: skip
    t.add_argument("--active-episodes", type=int, default=10,
                   help="the round's pool: episodes per agent (%(default)s)")  # fmt: skip
    t.add_argument("--max-solve-s", type=float, default=None,
                   help="the labeler's CPU-time budget per solve, s (default: none)")  # fmt: skip
    t.add_argument("--members", type=int, default=5, help="ensemble size (%(default)s)")
    t.add_argument("--hidden", type=int, default=32, help="units per layer (%(default)s)")
    t.add_argument("--epochs", type=int, default=300, help="(%(default)s)")
    t.add_argument("--workers", type=int, default=1, help="labeling processes or Ray actors")
    t.add_argument("--backend", choices=BACKENDS, default="local")
    t.add_argument(
        "--work",
        type=Path,
        default=None,
        help="work directory: states, labels, members (runs/estimator/<model>)",
    )
    t.add_argument("--out", type=Path, default=None, help="artifact (<work>/artifact)")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=run_train)


def _parse_state(text: str) -> tuple[list[float], list[float], int]:
    parts = text.split(";")
    if len(parts) not in (2, 3):
        raise ValueError("--state needs 'qpos,...;qvel,...' and optionally ';mode'")
    try:
        qpos, qvel = ([float(v) for v in p.split(",")] for p in parts[:2])
        mode = int(parts[2]) if len(parts) == 3 else 1
    except ValueError:
        raise ValueError(f"--state is not numbers: {text!r}") from None
    return qpos, qvel, mode


def run_estimate(args: argparse.Namespace) -> int:
    import numpy as np

    from bobgym.cli import print_result
    from bobgym.estimator.features import com_state
    from bobgym.estimator.network import Estimator
    from bobgym.models import load_model

    est = Estimator.load(args.estimator or args.model)
    if est.model != args.model:
        raise ValueError(f"{args.estimator}: an estimator of {est.model}, not {args.model}")
    if args.evaluate:
        from bobgym.estimator.network import artifact_dir
        from bobgym.training.estimator_card import metrics_table
        from bobgym.training.estimator_run import evaluate_artifact, read_heldout

        path = Path(args.estimator or artifact_dir(args.model)) / "heldout.parquet"
        if not path.exists():
            raise ValueError(f"{path}: no held-out samples to evaluate on")
        metrics = evaluate_artifact(est, read_heldout(path))

        print_result({"model": est.model, "metrics": metrics}, args.json, metrics_table(metrics))
        return 0
    if args.state is not None:
        rows = [dict(zip(("qpos", "qvel", "mode"), _parse_state(args.state)))]
    else:
        from bobgym.labelers.margins import read_states

        rows = read_states(args.states)
    qpos = np.array([r["qpos"] for r in rows], dtype=float)
    qvel = np.array([r["qvel"] for r in rows], dtype=float)
    lay = est.layout
    if qpos.shape[1:] != (lay.nq,) or qvel.shape[1:] != (lay.nv,):
        raise ValueError(f"a {est.model} state needs qpos of {lay.nq} and qvel of {lay.nv} values")
    com = com_state(load_model(est.model), qpos, qvel)
    mode = np.array([r.get("mode") or 1 for r in rows])
    out = est.estimate(qpos, qvel, com[:, :2], com[:, 2:], mode)
    states = [{k: (str(v[i]) if k == "balance_class" else float(v[i])) for k, v in out.items()}
              for i in range(len(rows))]  # fmt: skip
    lines = [f"state {i}: {s['balance_class']} (confidence {s['confidence']:.2f}), margin "
             f"{s['margin']:+.3f} m/s, s in [{s['s_min']:.3f}, {s['s_max']:.3f}]"
             for i, s in enumerate(states)]  # fmt: skip
    result = {"model": est.model, "states": states}
    print_result(result, args.json, "\n".join(lines))
    return 0


def run_train(args: argparse.Namespace) -> int:
    from bobgym.cli import print_result
    from bobgym.training.estimator import TrainConfig
    from bobgym.training.estimator_card import metrics_table
    from bobgym.training.estimator_run import RunConfig, parse_chains, run

    try:
        episodes = tuple(int(v) for v in args.episodes.split(","))
    except ValueError:
        raise ValueError(f"--episodes needs 3 integers, got {args.episodes!r}") from None
    if args.members < 1 or args.hidden < 1 or args.epochs < 1:
        raise ValueError("--members, --hidden and --epochs must be >= 1")
    chains = parse_chains(args.chains) if args.chains else None
    cfg = RunConfig(args.model, episodes, args.workers, args.backend, args.work, args.out,
                    TrainConfig(args.members, args.hidden, args.epochs), chains, args.active,
                    args.active_episodes, args.max_solve_s)  # fmt: skip
    card = run(cfg, quiet=args.json)
    human = f"estimator of {args.model} written to {cfg.out_dir}\n" + metrics_table(card["metrics"])
    print_result(card, args.json, human)
    return 0
