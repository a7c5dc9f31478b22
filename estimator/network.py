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
import threading
from pathlib import Path

import numpy as np

from bobgym.estimator.features import FeatureLayout, features, xcom_ends
from bobgym.models.contact_modes import FEASIBLE_MODES

ARTIFACT_DIR = Path(__file__).resolve().parent.parent / "training" / "estimators"
CLASSES = ("balanced", "steppable", "falling")
CHUNK = 4096  # states per block of a batched estimate (its hidden layers stay in cache)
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
        # Every layer carries a constant unit per member, so every bias is a row of a product:
        # the first layer of all members is one matrix (the standardisation folded in) giving
        # [h_1, 1, h_2, 1, ...]; member m's second layer maps [h_m, 1] to [h'_m, 1], its last
        # layer [h'_m, 1] to its two corrections (the scale folded in).
        m_, h = self.members, self.hidden
        w1 = w["w1"] / w["std"][None, :, None]  # (m, n_in, h)
        b1 = w["b1"][:, 0] - np.einsum("i,mih->mh", w["mean"] / w["std"], w["w1"])
        first = np.zeros((n_in + 1, m_, h + 1), dtype=np.float32)
        first[:n_in, :, :h] = w1.transpose(1, 0, 2)
        first[n_in, :, :h], first[n_in, :, h] = b1, 1.0
        self.w1 = first.reshape(n_in + 1, -1)
        self.w2 = np.zeros((m_, h + 1, h + 1), dtype=np.float32)
        self.w2[:, :h, :h], self.w2[:, h, :h], self.w2[:, h, h] = w["w2"], w["b2"][:, 0], 1.0
        self.w3 = np.concatenate([w["w3"], w["b3"]], axis=1) * w["scale"]  # (m, h + 1, 2)
        width = m_ * (h + 1)
        self._zeros1 = np.zeros((CHUNK, width), dtype=np.float32)  # ReLU's other operand
        self._zeros2 = np.zeros((m_, CHUNK, h + 1), dtype=np.float32)
        self._buffers = threading.local()  # each thread's block arrays (callers may use threads)
        # one state: the second layer one stacked product over the members (a block-diagonal
        # matrix would be five times the bytes, and evict the env's data from the L1 cache),
        # the last one block-diagonal with two more columns, the members' mean corrections
        w3_one = _block_diagonal(self.w3)
        self.w3_one = np.hstack([w3_one, w3_one.reshape(width, m_, 2).mean(axis=1)])
        self._onehot = {m: [float(m == n) for n in FEASIBLE_MODES] + [1.0] for m in FEASIBLE_MODES}
        self._h1 = np.empty(width, dtype=np.float32)
        self._h1_stacked = self._h1.reshape(m_, 1, h + 1)  # views of one array
        self._h2_stacked = np.empty((m_, 1, h + 1), dtype=np.float32)
        self._h2 = self._h2_stacked.reshape(width)
        self._out = np.empty(2 * m_ + 2, dtype=np.float32)
        self._z1 = np.zeros(width, np.float32)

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
        ``[x, 1]`` (float32): the first layer one product, the others one per member, in this
        thread's arrays (the result is valid until the thread's next call)."""
        n, m_, h = len(xa), self.members, self.hidden + 1
        buf = self._buffers.__dict__
        if not buf:  # allocated once per thread: fresh pages cost more than the products
            buf["first"] = np.empty((CHUNK, m_ * h), dtype=np.float32)
            buf["hidden"] = np.empty((m_, CHUNK, h), dtype=np.float32)
            buf["out"] = np.empty((m_, CHUNK, 2), dtype=np.float32)
        first, hidden, out = buf["first"][:n], buf["hidden"][:, :n], buf["out"][:, :n]
        np.matmul(xa, self.w1, out=first)
        np.maximum(first, self._zeros1[:n], out=first)  # an array operand: faster than 0.0
        for m in range(m_):
            np.matmul(first[:, m * h : (m + 1) * h], self.w2[m], out=hidden[m])
        np.maximum(hidden, self._zeros2[:, :n], out=hidden)
        for m in range(m_):
            np.matmul(hidden[m], self.w3[m], out=out[m])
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

    def logit(self, margin: np.ndarray, spread: np.ndarray) -> np.ndarray:
        """The calibrated logit of ``balanced``, ``m / sqrt((a s)^2 + b^2)``, of the ensemble's
        mean margin and spread."""
        return margin / np.sqrt((self.a * spread) ** 2 + self.b**2)

    def summarise(self, ends: np.ndarray, com_vel_x: np.ndarray) -> dict[str, np.ndarray]:
        """The estimate from the members' ends ``(members, ..., 2)`` (module docstring)."""
        lo, hi = ends[..., 0], ends[..., 1]
        margins = np.minimum(lo, hi)
        mu, spread = margins.mean(axis=0), margins.std(axis=0)
        d_lo, d_hi = lo.mean(axis=0), hi.mean(axis=0)
        p = 0.5 + 0.5 * np.tanh(0.5 * self.logit(mu, spread))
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
        results), in blocks of ``CHUNK`` states (one thread: the products use the BLAS's own;
        two blocks on two threads were slower on the 2-core machine, docs/estimator.md)."""
        qpos, qvel = np.atleast_2d(qpos), np.atleast_2d(qvel)
        com, com_vel = np.atleast_2d(com), np.atleast_2d(com_vel)
        n = len(qpos)
        mode = np.broadcast_to(np.asarray(mode), (n,))
        out = {k: np.empty(n, dtype=np.float32) for k in SUMMARY}
        out["balance_class"] = np.empty(n, dtype="<U8")
        xa = np.empty((min(n, CHUNK), self.layout.size + 1), dtype=np.float32)
        xa[:, -1] = 1.0
        for a in range(0, n, CHUNK):
            c = slice(a, a + CHUNK)
            x = xa[: len(qpos[c])]
            features(self.layout, qpos[c], qvel[c], com[c], com_vel[c], mode[c], out=x[:, :-1])
            part = self.summarise(self._forward(x) + xcom_ends(self.layout, x), com_vel[c, 0])
            for k, v in part.items():
                out[k][c] = v
        return out

    def estimate_one(self, qpos, qvel, com, com_vel, mode: int) -> dict:
        """The estimate of one state as Python scalars (:meth:`estimate`'s keys but
        ``margin_spread``): the single-state path, the features one Python list and the
        network six numpy calls."""
        vx, lo0, hi0, e = self._network_one(qpos, qvel, com, com_vel, mode)
        mu, p = self._members_one(lo0, hi0, e)
        d_lo, d_hi = lo0 + e[-2], hi0 + e[-1]
        speed = abs(vx)
        moving = speed > 1e-9
        return {
            "balance_class": "balanced" if mu > 0 else "falling", "margin": mu,
            "d_lo": d_lo, "d_hi": d_hi,
            "s_min": 1.0 - d_lo / speed if moving else -math.inf,
            "s_max": 1.0 + d_hi / speed if moving else math.inf,
            "p_balanced": p, "confidence": p if mu > 0 else 1.0 - p,
        }  # fmt: skip

    def margin_one(self, qpos, qvel, com, com_vel, mode: int) -> tuple[float, float]:
        """One state's ``(margin, p_balanced)`` only, as :meth:`estimate_one` gives them: the
        env wrapper's path (it builds no dict and no ray ends)."""
        _, lo0, hi0, e = self._network_one(qpos, qvel, com, com_vel, mode)
        return self._members_one(lo0, hi0, e)

    def _network_one(self, qpos, qvel, com, com_vel, mode: int):
        """One state through the network: its COM x-velocity, the XCoM rule's ends along its
        ray ``(lo0, hi0)`` and the outputs, every member's two corrections then their means."""
        lay = self.layout
        cx, cz = com.tolist() if isinstance(com, np.ndarray) else map(float, com)
        vx, vz = com_vel.tolist() if isinstance(com_vel, np.ndarray) else map(float, com_vel)
        omega = math.sqrt(lay.gravity / (cz if cz > 1e-3 else 1e-3))
        front, back = omega * (lay.toe - cx) - vx, vx - omega * (lay.heel - cx)
        onehot = self._onehot.get(mode)
        if onehot is None:
            raise ValueError(f"contact mode must be one of {FEASIBLE_MODES}")
        row = qpos.tolist() if isinstance(qpos, np.ndarray) else [float(a) for a in qpos]
        n_q = len(row)
        row += qvel.tolist() if isinstance(qvel, np.ndarray) else [float(a) for a in qvel]
        if n_q != lay.nq or len(row) != lay.nq + lay.nv:
            raise ValueError(f"a state needs qpos of {lay.nq} and qvel of {lay.nv} values")
        row += (cx, cz, vx, vz, front, back)
        if not math.isfinite(sum(row)):  # Python's sum: no floating-point warnings
            raise ValueError("the state has non-finite values")
        row += onehot
        h1, h2, zeros = self._h1, self._h2, self._z1
        np.maximum(np.dot(np.array(row, dtype=np.float32), self.w1, out=h1), zeros, out=h1)
        np.matmul(self._h1_stacked, self.w2, out=self._h2_stacked)
        np.maximum(h2, zeros, out=h2)
        e = np.dot(h2, self.w3_one, out=self._out).tolist()
        return (vx, back, front, e) if vx >= 0 else (vx, front, back, e)

    def _members_one(self, lo0: float, hi0: float, e: list) -> tuple[float, float]:
        """The members' mean margin and the calibrated ``p_balanced`` (one state)."""
        s = s2 = 0.0
        for i in range(0, 2 * self.members, 2):
            m = lo0 + e[i]
            hi = hi0 + e[i + 1]
            if hi < m:
                m = hi
            s += m
            s2 += m * m
        mu = s / self.members
        var = s2 / self.members - mu * mu
        scale = math.sqrt(self.a * self.a * (var if var > 0.0 else 0.0) + self.b * self.b)
        return mu, 0.5 + 0.5 * math.tanh(0.5 * mu / scale)


def _block_diagonal(w: np.ndarray) -> np.ndarray:
    """Members' matrices ``(m, r, c)`` as one block-diagonal ``(m r, m c)``."""
    m, r, c = w.shape
    out = np.zeros((m * r, m * c), dtype=w.dtype)
    for i in range(m):
        out[i * r : (i + 1) * r, i * c : (i + 1) * c] = w[i]
    return out
