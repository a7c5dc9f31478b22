"""Training the balance estimator (torch), its calibration and its export to numpy weights.

An ensemble of ``members`` MLPs (two ReLU layers of ``hidden``), each on a bootstrap of the
training rays, learns the ray ends ``(d_lo, d_hi)`` of :mod:`bobgym.training.estimator_set` as a
correction of the XCoM rule's (:func:`~bobgym.estimator.features.xcom_ends`; the correction
starts at 0):
a Huber loss on both ends and on their minimum (the margin), and for rays that fall at every
scale (no margin to learn) a logistic loss on the margin's sign. Each finished member is saved
to ``<out>/members/``, so a killed run resumes at the next member. The confidence's ``(a, b)``
(:mod:`bobgym.estimator.network`) is fitted on validation rays never trained on.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from bobgym.estimator.features import FeatureLayout, xcom_ends
from bobgym.training.estimator_set import Samples

TARGET_SCALE = 0.3  # m/s: the ends are learned in this unit
CLASS_TEMPERATURE = 0.02  # m/s: the logistic class loss's margin unit
HUBER = 0.05  # in TARGET_SCALE units
# m, rad, m/s: a feature that barely moves in training (the foot's place, creeping a fraction of
# a mm on the soft contact) is not blown up into noise by its standardisation
STD_FLOOR = 0.01


@dataclass(frozen=True)
class TrainConfig:
    """Hyperparameters of the ensemble."""

    members: int = 5
    hidden: int = 32
    epochs: int = 300
    batch: int = 512
    lr: float = 3e-3
    weight_decay: float = 1e-5
    seed: int = 0


def _member(x, ends, prior, cfg: TrainConfig, seed: int, mean, std):
    import torch
    from torch import nn

    torch.manual_seed(seed)
    n_in = x.shape[1]
    net = nn.Sequential(nn.Linear(n_in, cfg.hidden), nn.ReLU(), nn.Linear(cfg.hidden, cfg.hidden),
                        nn.ReLU(), nn.Linear(cfg.hidden, 2))  # fmt: skip
    nn.init.zeros_(net[-1].weight)  # the ensemble starts as the XCoM rule, then corrects it
    nn.init.zeros_(net[-1].bias)
    xt = torch.tensor((x - mean) / std, dtype=torch.float32)
    yt = torch.tensor(ends / TARGET_SCALE, dtype=torch.float32)
    pt = torch.tensor(prior / TARGET_SCALE, dtype=torch.float32)
    has = ~torch.isnan(yt[:, 0])
    y0 = torch.nan_to_num(yt)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps = cfg.epochs * max(1, len(xt) // cfg.batch)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    huber = nn.HuberLoss(reduction="none", delta=HUBER)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(cfg.epochs):
        order = torch.randperm(len(xt), generator=gen)
        for idx in order.split(cfg.batch):
            pred, target, ok = net(xt[idx]) + pt[idx], y0[idx], has[idx]
            margin = pred.min(dim=1).values
            fit = huber(pred, target).sum(1) + huber(margin, target.min(dim=1).values)
            falls = nn.functional.softplus(margin * TARGET_SCALE / CLASS_TEMPERATURE)
            loss = torch.where(ok, fit, 0.1 * falls).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
    layers = [m for m in net if isinstance(m, nn.Linear)]
    return [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in layers]


def train(
    train_set: Samples, layout: FeatureLayout, cfg: TrainConfig, out: Path, progress=None
) -> dict[str, np.ndarray]:
    """The ensemble's weights (``bobgym.estimator.network.WEIGHTS`` but the calibration), each
    member checkpointed in ``out/members`` (a member already there is reused if it was trained
    with the same configuration on the same standardisation, i.e. the same samples)."""
    import torch

    torch.set_num_threads(1)
    members_dir = Path(out) / "members"
    members_dir.mkdir(parents=True, exist_ok=True)
    x = train_set.x
    mean, std = x.mean(axis=0), x.std(axis=0)
    std = np.maximum(std, STD_FLOOR)
    rays = np.unique(train_set.ray)
    prior = xcom_ends(layout, x)
    layers = []
    for k in range(cfg.members):
        path = members_dir / f"member_{k}.npz"
        if path.exists():
            with np.load(path, allow_pickle=False) as z:
                same = str(z["config"]) == repr(asdict(cfg)) and "mean" in z.files
                if same and np.array_equal(z["mean"], mean) and np.array_equal(z["std"], std):
                    layers.append([(z[f"w{i}"], z[f"b{i}"]) for i in range(3)])
                    if progress:
                        progress(1)
                    continue
        rng = np.random.default_rng(cfg.seed + k)
        pick = rng.choice(rays, len(rays))  # a bootstrap over rays
        counts = np.bincount(pick, minlength=train_set.ray.max() + 1)
        rows = np.repeat(np.arange(len(x)), counts[train_set.ray])
        member = _member(x[rows], train_set.ends[rows], prior[rows], cfg, cfg.seed + k, mean, std)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, config=repr(asdict(cfg)), mean=mean, std=std,
                 **{f"w{i}": w for i, (w, _) in enumerate(member)},
                 **{f"b{i}": b for i, (_, b) in enumerate(member)})  # fmt: skip
        tmp.replace(path)
        layers.append(member)
        if progress:
            progress(1)
    stack = lambda i, j: np.stack([m[i][j] for m in layers])  # noqa: E731
    return {
        "mean": mean, "std": std,
        "w1": stack(0, 0), "b1": stack(0, 1)[:, None], "w2": stack(1, 0),
        "b2": stack(1, 1)[:, None], "w3": stack(2, 0), "b3": stack(2, 1)[:, None],
        "scale": np.array(TARGET_SCALE),
    }  # fmt: skip


def calibrate(margin: np.ndarray, spread: np.ndarray, balanced: np.ndarray) -> tuple[float, float]:
    """``(a, b)`` of ``p = sigmoid(m / sqrt((a s)^2 + b^2))`` minimising the log loss of the
    classes ``balanced`` (a grid: the loss is smooth and two-dimensional)."""
    best, arg = np.inf, (1.0, 0.02)
    y = balanced.astype(float)
    for a in np.geomspace(0.1, 10.0, 21):
        for b in np.geomspace(1e-3, 0.3, 25):
            z = margin / np.sqrt((a * spread) ** 2 + b**2)
            loss = np.mean(np.logaddexp(0.0, -z) * y + np.logaddexp(0.0, z) * (1 - y))
            if loss < best:
                best, arg = loss, (float(a), float(b))
    return arg
