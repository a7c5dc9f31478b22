"""``bobgym train-estimator``: states, labels, samples, ensemble, calibration, metrics, artifact.

Every stage keeps what it made in the work directory and skips it when it is there, so a killed
run resumes where it stopped: the states files (one per split), the labels (the resumable margin
datasets of :mod:`bobgym.labelers.margins`), the BoB of the COM-plane peer
(``runs/<model>.parquet``), and the ensemble's members. The artifact directory gets
``weights.npz``, ``card.json``, ``MODEL_CARD.md`` and ``heldout.parquet`` (the held-out
samples, so that ``bobgym estimate --evaluate`` recomputes the card's metrics).

With ``active = k``, one round of active learning follows the first ensemble
(:mod:`bobgym.training.estimator_active`): ``k`` states picked from a pool of
``active_episodes`` episodes per agent (``pool_active.parquet``, scored once), labeled
(``states_active.parquet``, ``labels_active``), and the ensemble trained again on both
(``active/members``); the card keeps the first ensemble's metrics beside the final ones.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from bobgym import catalogue
from bobgym.estimator.features import FeatureLayout
from bobgym.estimator.network import Estimator
from bobgym.evaluation.estimator import BOB_FIELDS, compare
from bobgym.evaluation.scoring import region_of_rows
from bobgym.training.estimator import TrainConfig, calibrate, train
from bobgym.training.estimator_set import Samples, read_rays, samples

SPLITS = ("train", "test", "shift")
VALIDATION = 0.15  # fraction of the training chains held out for the calibration
HELDOUT_COLUMNS = tuple(Samples.__dataclass_fields__)


@dataclass(frozen=True)
class RunConfig:
    """One estimator run: the model, how many episodes per split and agent, the labeling's
    workers and backend, the ensemble's configuration and where things go."""

    model: str
    episodes: tuple[int, int, int] = (5, 2, 2)
    workers: int = 1
    backend: str = "local"
    work: Path | None = None
    out: Path | None = None
    train: TrainConfig = field(default_factory=TrainConfig)
    chains: dict[str, list[int]] | None = None  # per split, the chains kept (None: all)
    active: int = 0  # states an active-learning round adds (0: none)
    active_episodes: int = 10  # its pool: episodes per agent
    max_solve_s: float | None = None  # the labeler's CPU-time budget per solve (None: none)

    def __post_init__(self):
        catalogue.model(self.model)
        if self.model not in catalogue.model_names(bob=True):
            raise ValueError(f"model {self.model!r} has no BoB ground truth to learn")
        if len(self.episodes) != 3 or min(self.episodes) < 1:
            raise ValueError(f"episodes need 3 counts >= 1 (train, test, shift), got "
                             f"{self.episodes}")  # fmt: skip
        if self.active < 0 or self.active_episodes < 1:
            raise ValueError(f"active needs k >= 0 states from >= 1 episodes, got "
                             f"{self.active} from {self.active_episodes}")  # fmt: skip
        from bobgym.labelers.ocp.ipopt_options import cpu_budget

        cpu_budget(self.max_solve_s)  # refused before any stage runs

    @property
    def work_dir(self) -> Path:
        return Path(self.work or Path("runs") / "estimator" / self.model)

    @property
    def out_dir(self) -> Path:
        return Path(self.out or self.work_dir / "artifact")


def _stage_states(cfg: RunConfig, env_id: str, quiet: bool) -> dict:
    from bobgym.training.estimator_data import collect, write_states

    counts = {}
    for split, n in zip(SPLITS, cfg.episodes):
        path = cfg.work_dir / f"states_{split}.parquet"
        keep = (cfg.chains or {}).get(split)
        if not path.exists():
            rows, counts[split] = collect(env_id, split, n)
            write_states(path, rows)
            chains = _keep_chains(path, keep)
            if keep is not None:
                counts[split].update(states=len(chains), chains=sorted(keep))
            if not quiet:
                print(f"states {split}: {counts[split]}")
        else:
            chains = _keep_chains(path, keep)
            counts[split] = {"states": len(chains), "chains": sorted(set(chains)),
                             "resumed": True}  # fmt: skip
    return counts


def _keep_chains(path: Path, keep: list[int] | None) -> list[int]:
    """The chain of each state of a collected states file, after dropping the chains not in
    ``keep`` (None: all kept); a one-line ValueError if a kept chain is not in the file."""
    chains = pq.read_table(path, columns=["chain"])["chain"].to_pylist()
    if keep is None:
        return chains
    missing = sorted(set(keep) - set(chains))
    if missing:
        raise ValueError(f"{path} has no chains {missing} (delete it to collect the states again)")
    if set(chains) <= set(keep):
        return chains
    from bobgym.training.estimator_data import write_states

    rows = [r for r in pq.read_table(path).to_pylist() if r["chain"] in keep]  # ids kept
    write_states(path, rows)
    return [r["chain"] for r in rows]


def _stage_labels(cfg: RunConfig, quiet: bool, splits=SPLITS) -> dict:
    from tqdm import tqdm

    from bobgym.labelers.margins import label_states

    out = {}
    for split in splits:
        states = cfg.work_dir / f"states_{split}.parquet"
        labels = cfg.work_dir / f"labels_{split}.parquet"
        n = pq.read_metadata(states).num_rows
        with tqdm(total=n, desc=f"label {split}", unit="state", disable=quiet) as bar:
            res = label_states(cfg.model, states, labels, cfg.workers, progress=bar.update,
                               backend=cfg.backend, max_solve_s=cfg.max_solve_s)  # fmt: skip
        out[split] = {k: res[k] for k in ("states", "balanced", "not_balanced", "unknown",
                                          "median_solve_s", "wall_s")}  # fmt: skip
    return out


def _stage_active(cfg: RunConfig, env_id: str, est: Estimator, mj, quiet: bool) -> dict:
    """The active round's pool (collected and scored once: ``pool_active.parquet``), its
    selection (``states_active.parquet``, pool ids) and their labels."""
    from bobgym.training.estimator_active import acquisition, select
    from bobgym.training.estimator_data import collect, write_states

    pool_path, info = cfg.work_dir / "pool_active.parquet", cfg.work_dir / "active.json"
    if not pool_path.exists():
        pool, counts = collect(env_id, "active", cfg.active_episodes)
        for r, a in zip(pool, acquisition(est, mj, pool) if pool else []):
            r["acquisition"] = float(a)
        write_states(pool_path, pool)
        info.write_text(json.dumps({**counts, "episodes": cfg.active_episodes}) + "\n")
    counts = json.loads(info.read_text())
    if counts["episodes"] != cfg.active_episodes:
        raise ValueError(f"{pool_path} is a pool of {counts['episodes']} episodes per agent, not "
                         f"{cfg.active_episodes}: pass --active-episodes {counts['episodes']} or "
                         "remove it and labels_active.parquet")  # fmt: skip
    rows = select(pq.read_table(pool_path).to_pylist(), cfg.active)
    write_states(cfg.work_dir / "states_active.parquet", rows)
    pool_states = counts["states"]  # collect's count: the pool's
    counts.update(pool=pool_states, states=len(rows), chains=len({r["chain"] for r in rows}))
    if not quiet:
        print(f"states active: {counts}")
    return {"states": counts, "labels": _stage_labels(cfg, quiet, ("active",))["active"]}


def _calibrated(weights: dict, card: dict, layout: FeatureLayout, val: Samples) -> Estimator:
    """The estimator of ``weights`` with ``(a, b)`` fitted on the validation samples (written
    into ``weights``)."""
    est = Estimator({**weights, "calibration": np.array([1.0, 0.02])}, card, layout)
    e = est.summarise(est.ends(val.x), val.com_vx)
    weights["calibration"] = np.array(calibrate(e["margin"], e["margin_spread"], val.balanced))
    return Estimator(weights, card, layout)


def _split_chains(rays: list[dict], seed: int) -> np.ndarray:
    """A validation mask over the rays, by whole chains (neighbours never straddle it)."""
    chains = np.array([r.get("chain", r["id"]) for r in rays])
    unique = np.unique(chains)
    rng = np.random.default_rng(seed)
    val = rng.choice(unique, max(1, int(VALIDATION * len(unique))), replace=False)
    return np.isin(chains, val)


def write_heldout(path: Path, parts: dict[str, Samples]) -> None:
    tables = []
    for split, s in parts.items():
        cols = {c: getattr(s, c) for c in HELDOUT_COLUMNS}
        cols["x"], cols["ends"] = list(cols["x"]), list(cols["ends"])
        cols["source"] = cols["source"].astype(str)
        tables.append(pa.table({**cols, "split": [split] * len(s.x)}))
    pq.write_table(pa.concat_tables(tables), path)


def read_heldout(path: Path) -> dict[str, Samples]:
    """The held-out samples of an artifact, per split."""
    try:
        t = pq.read_table(path).to_pydict()
    except (OSError, pa.ArrowInvalid) as exc:
        raise ValueError(f"{path}: not a readable held-out set ({exc})") from None
    split = np.array(t["split"])
    out = {}
    for name in np.unique(split):
        sel = split == name
        cols = {c: np.asarray(t[c], dtype=object if c == "source" else None)[sel]
                for c in HELDOUT_COLUMNS}  # fmt: skip
        cols["x"] = np.stack(cols["x"]).astype(float)
        cols["ends"] = np.stack(cols["ends"]).astype(float)
        out[str(name)] = Samples(**cols)
    return out


def evaluate_artifact(est: Estimator, heldout: dict[str, Samples]) -> dict:
    """The card's metrics: every predictor on each held-out split, on the visited states
    (``s = 1``) and on every sample (the near-boundary ones included)."""
    bob = region_of_rows(est.card["bob_rows"])
    out = {}
    for split, s in heldout.items():
        for subset, sel in (("visited", s.visited), ("all", np.ones(len(s.x), bool))):
            part = s.take(sel)
            estimate = est.summarise(est.ends(part.x), part.com_vx)
            out[f"{split}_{subset}"] = compare(estimate, part, est.layout, bob)
    return out


def run(cfg: RunConfig, quiet: bool = False) -> dict:
    """The whole run (module docstring); the card's JSON object (``quiet``: no progress)."""
    from bobgym.labelers.dataset import package_version
    from bobgym.models import load_model, model_hash

    t0 = time.perf_counter()
    cfg.work_dir.mkdir(parents=True, exist_ok=True)
    env_id = catalogue.benchmark_env(cfg.model)
    states = _stage_states(cfg, env_id, quiet)
    labels = _stage_labels(cfg, quiet)
    bob = [{k: r[k] for k in BOB_FIELDS} for r in bob_rows(cfg.model, cfg.workers)]
    mj = load_model(cfg.model)
    layout = FeatureLayout.from_model(mj)
    sets, rays_counts = {}, {}
    for k, split in enumerate(SPLITS):
        rays, rays_counts[split] = read_rays(
            cfg.work_dir / f"states_{split}.parquet", cfg.work_dir / f"labels_{split}.parquet"
        )
        if split == "train":
            val = _split_chains(rays, cfg.train.seed)
            train_rays = [r for r, v in zip(rays, val) if not v]
            sets["train"] = samples(mj, layout, train_rays, k)
            sets["validation"] = samples(mj, layout, [r for r, v in zip(rays, val) if v], 7)
        else:
            sets[split] = samples(mj, layout, rays, k)
    if not quiet:
        print(f"samples: {', '.join(f'{k} {len(v.x)}' for k, v in sets.items())}")
    weights = train(sets["train"], layout, cfg.train, cfg.work_dir)
    card = {
        "model": cfg.model, "model_hash": model_hash(cfg.model), "version": package_version(),
        "env": env_id, "features": layout.names(), "train_config": asdict(cfg.train),
        "episodes": list(cfg.episodes), "states": states, "labels": labels,
        "rays": rays_counts, "samples": {k: len(v.x) for k, v in sets.items()},
        "bob_rows": bob,
    }  # fmt: skip
    est = _calibrated(weights, card, layout, sets["validation"])
    heldout = {k: sets[k] for k in ("test", "shift")}
    labeled = list(SPLITS)
    if cfg.active:
        card["metrics_before_active"] = evaluate_artifact(est, heldout)
        card["active"] = _stage_active(cfg, env_id, est, mj, quiet)
        # every labeled state of the pool (a smaller round than an earlier one keeps its labels)
        rays, card["active"]["rays"] = read_rays(
            cfg.work_dir / "pool_active.parquet", cfg.work_dir / "labels_active.parquet"
        )
        # one call over both lists: the training part's samples are those of the first round
        sets["train"] = samples(mj, layout, train_rays + rays, 0)
        card["samples"]["train"] = len(sets["train"].x)
        weights = train(sets["train"], layout, cfg.train, cfg.work_dir / "active")
        est = _calibrated(weights, card, layout, sets["validation"])
        labeled.append("active")
    card["calibration"] = [est.a, est.b]
    card["metrics"] = evaluate_artifact(est, heldout)
    card["train_wall_s"] = time.perf_counter() - t0
    solves = np.concatenate([pq.read_table(cfg.work_dir / f"labels_{s}.parquet",
                                           columns=["solve_s"])["solve_s"].to_numpy()
                             for s in labeled])  # fmt: skip
    card["label_cpu_s"], card["label_median_s"] = float(solves.sum()), float(np.median(solves))
    card["command"] = command_of(cfg)
    export(cfg.out_dir, weights, card, heldout)
    return card


def bob_rows(model: str, workers: int) -> list[dict]:
    """The COM-plane BoB of the peer, under the labels' own (``env``) contact profile: the
    whole-body one in ``runs/<model>.env.parquet`` (the report's default BoB has the paper's),
    the LIP's (one rule) in ``runs/lip.parquet``; solved there first if absent."""
    from bobgym.labelers.bob import DATA_DIR, default_dataset, ensure_dataset

    if catalogue.model(model).family != catalogue.WHOLE_BODY:
        return ensure_dataset(model, default_dataset(model), workers=workers)
    path = Path(DATA_DIR) / f"{model}.env.parquet"
    return ensure_dataset(model, path, workers=workers, options={"profile": "env"})


def command_of(cfg: RunConfig) -> str:
    t = cfg.train
    chains = ""
    if cfg.chains:
        chains = (
            " --chains '"
            + ";".join(f"{k}={','.join(map(str, v))}" for k, v in sorted(cfg.chains.items()))
            + "'"
        )
    if cfg.active:
        chains += f" --active {cfg.active} --active-episodes {cfg.active_episodes}"
    if cfg.max_solve_s is not None:
        chains += f" --max-solve-s {cfg.max_solve_s:g}"
    return (f"bobgym train-estimator --model {cfg.model} --episodes "
            f"{','.join(map(str, cfg.episodes))}{chains} --members {t.members} --hidden "
            f"{t.hidden} --epochs {t.epochs} --workers {cfg.workers} --work {cfg.work_dir} --out "
            f"{cfg.out_dir}")  # fmt: skip


def parse_chains(text: str) -> dict[str, list[int]]:
    """``'train=0-7,10;shift=0,5'`` as ``{"train": [0, ..., 7, 10], "shift": [0, 5]}``."""
    out: dict[str, list[int]] = {}
    try:
        for part in filter(None, text.split(";")):
            split, _, ids = part.partition("=")
            if split not in SPLITS:
                raise ValueError(f"unknown split {split!r}")
            out[split] = []
            for item in ids.split(","):
                lo, _, hi = item.partition("-")
                out[split] += list(range(int(lo), int(hi or lo) + 1))
    except ValueError as exc:
        raise ValueError(f"--chains {text!r}: {exc} (e.g. 'train=0-7,10;shift=0,5')") from None
    return out


def export(out: Path, weights: dict, card: dict, heldout: dict[str, Samples]) -> None:
    """Write the artifact (module docstring)."""
    from bobgym.training.estimator_card import model_card

    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / "weights.npz", **weights)
    (out / "card.json").write_text(json.dumps(card, indent=1) + "\n")
    (out / "MODEL_CARD.md").write_text(model_card(card))
    write_heldout(out / "heldout.parquet", heldout)
