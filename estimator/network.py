"""The shipped estimator: an ensemble of small ReLU networks evaluated in plain numpy.

Each member maps standardised features (:mod:`bobgym.estimator.features`) to a correction of the
XCoM rule's estimate of the two ends of the state's velocity ray in COM-velocity units
(:func:`~bobgym.estimator.features.xcom_ends`): ``d_lo`` (how much the COM x-velocity may fall, or
reverse, and a recovery still exist) and ``d_hi`` (how much it may grow), so the ray margin is
``[s_min, s_max] = [1 - d_lo / |v|, 1 + d_hi / |v|]`` and the velocity margin
``min(d_lo, d_hi)`` (m/s; balanced iff positive). The ensemble's mean is the estimate; its
spread, calibrated on held-out labels, the confidence ``p_balanced = sigmoid(m / sqrt((a s)^2 +
b^2))``. An artifact is a ``weights.npz`` and a ``card.json`` (model, model hash, metrics,
commands) in one directory; one for another model hash is refused.
"""

from __future__ import annotations

import json
import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from bobgym.estimator.features import FeatureLayout, features, xcom_ends
from bobgym.models.contact_modes import FEASIBLE_MODES

ARTIFACT_DIR = Path(__file__).resolve().parent.parent / "training" / "estimators"
CLASSES = ("balanced", "steppable", "falling")
CHUNK = 4096  # states per block of a batched estimate (its hidden layers stay in cache)
THREADS = 2  # blocks evaluated at once
SUMMARY = ("margin", "margin_spread", "d_lo", "d_hi", "s_min", "s_max", "p_balanced", "confidence")
WEIGHTS = ("mean", "std", "w1", "b1", "w2", "b2", "w3", "b3", "scale", "calibration")


def artifact_dir(model: str) -> Path:
    """Where the shipped estimator of ``model`` lies (it may not exist)."""
    return ARTIFACT_DIR / model


class Estimator:
    """A loaded estimator (module docstring)."""

    def __init__(self, arrays: dict[str, np.ndarray], card: dict, layout: FeatureLayout):
        missing = [k for k in WEIGHTS if k not in arrays]
        if missing:
            raise ValueError(f"estimator weights lack {', '.join(missing)}")
        self.card, self.layout = card, layout
        w = {k: np.asarray(arrays[k], dtype=np.float32) for k in WEIGHTS}
        self.a, self.b = (float(c) for c in arrays["calibration"])
        self.members, n_in, self.hidden = w["w1"].shape
        if n_in != layout.size or w["mean"].shape != (layout.size,):
            raise ValueError(
                f"estimator weights take {n_in} features, the model gives {layout.size}"
            )
        # every member's first layer as one matrix, the standardisation folded in and a constant
        # input unit carrying the biases: [x, 1] w1 = [h_1 .. h_M, 1]; the scale folded into the
        # last layer
        w1 = (w["w1"] / w["std"][None, :, None]).transpose(1, 0, 2).reshape(n_in, -1)
        b1 = (w["b1"] - ((w["mean"] / w["std"]) @ w["w1"])[:, None]).reshape(-1)
        self.w1 = _with_bias(w1, b1)
        self.w2, self.b2 = w["w2"], w["b2"]
        self.w3, self.b3 = w["w3"] * w["scale"], w["b3"] * w["scale"]
        width = self.members * self.hidden
        self._zeros1 = np.zeros((CHUNK, width + 1), dtype=np.float32)  # ReLU's other operand
        self._zeros2 = np.zeros((self.members, CHUNK, self.hidden), dtype=np.float32)
        # one state: the later layers block-diagonal too (one product per layer)
        self.w2_one = _with_bias(_block_diagonal(self.w2), self.b2.reshape(-1))
        self.w3_one = _with_bias(_block_diagonal(self.w3), self.b3.reshape(-1), last=True)
        k = layout.nq + layout.nv
        self._tail = slice(k, layout.size + 1)  # COM, XCoM margins, mode one-hot, constant
        self._onehot = {m: [float(m == n) for n in FEASIBLE_MODES] + [1.0] for m in FEASIBLE_MODES}
        self._x = np.empty(n_in + 1, dtype=np.float32)
        self._h1 = np.empty(width + 1, dtype=np.float32)
        self._h2 = np.empty(width + 1, dtype=np.float32)
        self._out = np.empty(2 * self.members, dtype=np.float32)
        self._z1 = np.zeros(width + 1, np.float32)

    @classmethod
    def load(cls, path_or_model: str | Path) -> Estimator:
        """The estimator in a directory, or the shipped one of a model name; a one-line
        ValueError for a missing or corrupt artifact, or one trained for another model hash."""
        from bobgym import catalogue
        from bobgym.models import load_model, model_hash

        path = Path(path_or_model)
        if not path.is_dir() and len(path.parts) == 1:  # a model name
            catalogue.model(str(path_or_model))  # an unknown one is named as such
            path = artifact_dir(str(path_or_model))
        try:
            card = json.loads((path / "card.json").read_text())
            with np.load(path / "weights.npz") as z:
                arrays = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise ValueError(
                f"no estimator at {path} (train one: bobgym train-estimator --model M)"
            ) from None
        except (OSError, ValueError, KeyError) as exc:
            raise ValueError(f"{path}: not a readable estimator ({exc})") from None
        name = card.get("model")
        if name not in catalogue.model_names():
            raise ValueError(f"{path}: estimator of an unknown model {name!r}")
        if card.get("model_hash") != model_hash(name):
            raise ValueError(
                f"{path}: estimator trained for model hash {card.get('model_hash')}, but "
                f"{name} is now {model_hash(name)}: retrain it (bobgym train-estimator)"
            )
        return cls(arrays, card, FeatureLayout.from_model(load_model(name)))

    @property
    def model(self) -> str:
        return self.card["model"]

    def _forward(self, xa: np.ndarray) -> np.ndarray:
        """Every member's learned correction ``(members, n, 2)`` for at most ``CHUNK`` rows
        ``[x, 1]`` (float32): the first layer one product, the second one per member."""
        n, h = len(xa), self.hidden
        first = xa @ self.w1
        np.maximum(first, self._zeros1[:n], out=first)  # an array operand: faster than 0.0
        hidden = np.empty((self.members, n, h), dtype=np.float32)
        for m in range(self.members):
            np.matmul(first[:, m * h : (m + 1) * h], self.w2[m], out=hidden[m])
        hidden += self.b2
        np.maximum(hidden, self._zeros2[:, :n], out=hidden)
        out = hidden @ self.w3
        out += self.b3
        return out

    def _augmented(self, x: np.ndarray) -> np.ndarray:
        xa = np.empty((len(x), self.layout.size + 1), dtype=np.float32)
        xa[:, :-1], xa[:, -1] = x, 1.0
        return xa

    def ends(self, x: np.ndarray) -> np.ndarray:
        """Every member's ``(d_lo, d_hi)`` (m/s) for feature rows ``x``: ``(members, n, 2)``."""
        x = np.asarray(x)
        out = np.empty((self.members, len(x), 2), dtype=np.float32)
        for a in range(0, len(x), CHUNK):
            xa = self._augmented(x[a : a + CHUNK])
            out[:, a : a + CHUNK] = self._forward(xa) + xcom_ends(self.layout, xa)
        return out

    def summarise(self, ends: np.ndarray, com_vel_x: np.ndarray) -> dict[str, np.ndarray]:
        """The estimate from the members' ends ``(members, ..., 2)`` (module docstring)."""
        lo, hi = ends[..., 0], ends[..., 1]
        margins = np.minimum(lo, hi)
        mu, spread = margins.mean(axis=0), margins.std(axis=0)
        d_lo, d_hi = lo.mean(axis=0), hi.mean(axis=0)
        p = 0.5 + 0.5 * np.tanh(0.5 * mu / np.sqrt((self.a * spread) ** 2 + self.b**2))
        speed = np.abs(np.asarray(com_vel_x, dtype=mu.dtype))
        moving = speed > 1e-9
        with np.errstate(divide="ignore", invalid="ignore"):
            s_min = np.where(moving, 1.0 - d_lo / speed, -np.inf)
            s_max = np.where(moving, 1.0 + d_hi / speed, np.inf)
        balanced = mu > 0
        return {
            "balance_class": np.where(balanced, "balanced", "falling"),
            "margin": mu, "margin_spread": spread, "d_lo": d_lo, "d_hi": d_hi,
            "s_min": s_min, "s_max": s_max, "p_balanced": p,
            "confidence": np.where(balanced, p, 1.0 - p),
        }  # fmt: skip

    def estimate(self, qpos, qvel, com, com_vel, mode) -> dict[str, np.ndarray]:
        """The estimate of a batch of states (arrays with a leading batch axis; float32
        results), in blocks of ``CHUNK`` states evaluated by ``THREADS`` threads (numpy releases
        the interpreter lock in its loops and products)."""
        qpos, qvel = np.atleast_2d(qpos), np.atleast_2d(qvel)
        com, com_vel = np.atleast_2d(com), np.atleast_2d(com_vel)
        n = len(qpos)
        mode = np.broadcast_to(np.asarray(mode), (n,))
        out = {k: np.empty(n, dtype=np.float32) for k in SUMMARY}
        out["balance_class"] = np.empty(n, dtype="<U8")

        def block(a: int) -> None:
            c = slice(a, a + CHUNK)
            xa = np.empty((len(qpos[c]), self.layout.size + 1), dtype=np.float32)
            xa[:, -1] = 1.0
            features(self.layout, qpos[c], qvel[c], com[c], com_vel[c], mode[c], out=xa[:, :-1])
            part = self.summarise(self._forward(xa) + xcom_ends(self.layout, xa), com_vel[c, 0])
            for k, v in part.items():
                out[k][c] = v

        starts = range(0, n, CHUNK)
        if len(starts) > 1:
            with ThreadPoolExecutor(THREADS) as pool:
                list(pool.map(block, starts))  # list(): a block's error is raised here
        elif n:
            block(0)
        return out

    def estimate_one(self, qpos, qvel, com, com_vel, mode: int) -> dict:
        """The estimate of one state as Python scalars (:meth:`estimate`'s keys but
        ``margin_spread``): the single-state path, a few numpy calls."""
        lay = self.layout
        cx, cz = float(com[0]), float(com[1])
        vx, vz = float(com_vel[0]), float(com_vel[1])
        omega = math.sqrt(lay.gravity / max(cz, 1e-3))
        front, back = omega * (lay.toe - cx) - vx, vx - omega * (lay.heel - cx)
        onehot = self._onehot.get(mode)
        if onehot is None:
            raise ValueError(f"contact mode must be one of {FEASIBLE_MODES}")
        x, h1, h2, out = self._x, self._h1, self._h2, self._out
        if len(qpos) != lay.nq or len(qvel) != lay.nv:
            raise ValueError(f"a state needs qpos of {lay.nq} and qvel of {lay.nv} values")
        x[: lay.nq], x[lay.nq : lay.nq + lay.nv] = qpos, qvel
        x[self._tail] = [cx, cz, vx, vz, front, back, *onehot]
        if not math.isfinite(sum(x.tolist())):  # Python's sum: no floating-point warnings
            raise ValueError("the state has non-finite values")
        np.maximum(np.dot(x, self.w1, out=h1), self._z1, out=h1)
        np.maximum(np.dot(h1, self.w2_one, out=h2), self._z1, out=h2)
        ends = np.dot(h2, self.w3_one, out=out).tolist()  # the corrections, m/s
        lo0, hi0 = (back, front) if vx >= 0 else (front, back)
        lo, hi = [lo0 + v for v in ends[0::2]], [hi0 + v for v in ends[1::2]]
        margins = [a if a < b else b for a, b in zip(lo, hi)]
        n = len(margins)
        mu = sum(margins) / n
        spread = math.sqrt(sum((m - mu) ** 2 for m in margins) / n)
        d_lo, d_hi = sum(lo) / n, sum(hi) / n
        p = 0.5 + 0.5 * math.tanh(0.5 * mu / math.sqrt((self.a * spread) ** 2 + self.b**2))
        speed = abs(vx)
        return {
            "balance_class": "balanced" if mu > 0 else "falling", "margin": mu,
            "d_lo": d_lo, "d_hi": d_hi,
            "s_min": 1.0 - d_lo / speed if speed > 1e-9 else -math.inf,
            "s_max": 1.0 + d_hi / speed if speed > 1e-9 else math.inf,
            "p_balanced": p, "confidence": p if mu > 0 else 1.0 - p,
        }  # fmt: skip


def _with_bias(w: np.ndarray, b: np.ndarray, last: bool = False) -> np.ndarray:
    """``[[w, 0], [b, 1]]``: the product of ``[x, 1]`` is ``[x w + b, 1]`` (``last``: without the
    constant unit)."""
    r, c = w.shape
    out = np.zeros((r + 1, c + (not last)), dtype=np.float32)
    out[:r, :c], out[r, :c] = w, b
    if not last:
        out[r, c] = 1.0
    return out


def _block_diagonal(w: np.ndarray) -> np.ndarray:
    """Members' matrices ``(m, r, c)`` as one block-diagonal ``(m r, m c)``."""
    m, r, c = w.shape
    out = np.zeros((m * r, m * c), dtype=w.dtype)
    for i in range(m):
        out[i * r : (i + 1) * r, i * c : (i + 1) * c] = w[i]
    return out
