"""Replay of a whole-body BoB dataset's optimal recoveries in MuJoCo (issue 4, "Replay").

Each ``ok`` point starts the MuJoCo model in its optimal trajectory's initial state with the
generalised velocities scaled by ``scale`` and is driven by the optimal actuator controls as
feedforward plus PD tracking of the optimal trajectory (below). The simulation runs inside
the standing env (``FlatFootStand-v0`` / ``SegmentedFootStand-v0``): its model and data, and
after every physics step (2 ms; the env's 10 ms control step is too coarse for the PD) its own
``_measure`` and ``_termination``, so a fall or a stance change ends the replay exactly as it
ends an episode.

Tracking: the wanted acceleration of every generalised coordinate (floating base included, so
the foot is held where the trajectory has it) is ``qdd*(t) + w^2 (q*(t) - q) + 2 w (qd*(t) - qd)``
(PD on the optimal trajectory, ``w`` = ``BANDWIDTH``, critically damped); the controls are the
optimal ones ``ctrl*(t)`` plus the correction that best produces it in MuJoCo, through MuJoCo's
own response of ``qacc`` to each control at the current state (contacts included, by finite
differences), least squares in the mass-matrix metric, bounded by the actuator ranges (the env's
action clip). Plain joint-torque PD does not hold even a static posture here: the near-massless
pelvis between hip and torso rings under a diagonal gain, and with the joint block of the mass
matrix as gain the foot, which no joint PD sees, tips within 0.5 s. After the 3 s trajectory the
last reference sample is held.

Recovered: no termination during the trajectory and a ``HOLD_S`` hold, and upright rest at its
end by the rule that ``bobgym evaluate`` uses (:class:`bobgym.envs.rest.RestRule`: the COM slower
than 0.02 m/s for the last 0.3 s, at least 0.95 of its initial height).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

from bobgym.envs.rest import RestRule, RestTracker
from bobgym.labelers.trajectory import Recovery, load_recoveries

ENV_IDS = {"flat": "bobgym:FlatFootStand-v0", "segmented": "bobgym:SegmentedFootStand-v0"}
BANDWIDTH = 20.0  # rad/s, PD natural frequency (critically damped)
PRELOAD = 1e-5  # m: the optimal state has the sole exactly on the ground, where MuJoCo finds no
#                 contact; the body starts this much lower so that the contacts exist at t = 0
HOLD_S = 1.0
OUTSIDE_SCALE = 1.05
FRAME_S = 0.02  # s between video frames


@dataclass(frozen=True)
class Outcome:
    """Result of one replay; ``reason`` is None when it recovered."""

    x: float
    direction: str
    scale: float
    reason: str | None

    @property
    def recovered(self) -> bool:
        return self.reason is None


class Replayer:
    """Replays recoveries of one whole-body model in its standing env."""

    def __init__(self, model: str, render: bool = False) -> None:
        if model not in ENV_IDS:
            raise ValueError(f"replay needs a whole-body model (flat, segmented), not {model!r}")
        self.env = gym.make(
            ENV_IDS[model],
            reset_noise_scale=0.0,
            random_pushes=False,
            render_mode="rgb_array" if render else None,
        )
        self.sim = self.env.unwrapped
        m = self.sim.model
        self._qpos = self.sim._joint_qpos
        self._lo, self._hi = m.actuator_ctrlrange.T
        self._root_z = int(m.joint("rootz").qposadr[0])
        self._mass = np.zeros((m.nv, m.nv))
        self._response = np.zeros((m.nv, m.nu))

    def replay(self, rec: Recovery, scale: float, frames: list | None = None) -> Outcome:
        """Replay ``rec`` from its initial state with velocities times ``scale``."""
        if not scale > 0:
            raise ValueError(f"velocity scale must be > 0, got {scale}")
        sim, m, d = self.sim, self.sim.model, self.sim.data
        sim.reset(seed=0)
        d.qpos[:] = rec.qpos[0]
        d.qpos[self._root_z] -= PRELOAD
        d.qvel[:] = rec.qvel[0] * scale
        mujoco.mj_forward(m, d)
        dt = m.opt.timestep
        steps = int(round((rec.t[-1] + HOLD_S) / dt))
        frame_every = max(1, int(round(FRAME_S / dt)))
        rest = RestTracker(RestRule(), dt, sim._measure()["com"][1])
        for k in range(steps):
            d.ctrl[:] = self._control(rec, k * dt)
            mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)
            state = sim._measure()
            termination = sim._termination(state)
            if frames is not None and k % frame_every == 0:
                frames.append(sim.render())
            if termination is not None:
                reason = f"{termination} at t={(k + 1) * dt:.3f}"
                return Outcome(rec.x, rec.direction, scale, reason)
            rest.update(state["com"], state["com_vel"])
        if not rest.at_rest:
            reason = (
                f"not in upright rest after {rec.t[-1] + HOLD_S:.1f} s: COM speed "
                f"{rest.speed:.3f} m/s, COM height {rest.height / rest.z0:.2f} of its start"
            )
            return Outcome(rec.x, rec.direction, scale, reason)
        return Outcome(rec.x, rec.direction, scale, None)

    def _control(self, rec: Recovery, t: float) -> np.ndarray:
        """Feedforward controls plus the correction that best gives the PD acceleration."""
        m, d = self.sim.model, self.sim.data
        moving = t < rec.t[-1]
        t = min(t, rec.t[-1])

        def ref(a: np.ndarray) -> np.ndarray:
            return np.array([np.interp(t, rec.t, col) for col in a.T])

        w = BANDWIDTH
        wanted = moving * ref(rec.qacc)
        wanted += w**2 * (ref(rec.qpos) - d.qpos) + 2 * w * (moving * ref(rec.qvel) - d.qvel)
        ff = ref(rec.ctrl)
        d.ctrl[:] = ff
        mujoco.mj_forward(m, d)
        base = d.qacc.copy()
        for a in range(m.nu):  # MuJoCo's response of qacc to each control, contacts included
            d.ctrl[a] = ff[a] + 1.0
            mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 0)
            self._response[:, a] = d.qacc - base
            d.ctrl[a] = ff[a]
        mujoco.mj_fullM(m, d, self._mass)
        metric = np.linalg.cholesky(self._mass).T  # |metric x|^2 = x^T M x
        delta = bounded_lstsq(
            metric @ self._response, metric @ (wanted - base), self._lo - ff, self._hi - ff
        )
        return ff + delta


def bounded_lstsq(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``argmin |a x - b|`` with ``lo <= x <= hi``: components that leave their bounds are fixed
    there and the rest solved again (exact for the few, nearly independent controls here)."""
    x = np.zeros(a.shape[1])
    free = np.ones(a.shape[1], dtype=bool)
    while free.any():
        x[free] = np.linalg.lstsq(a[:, free], b - a[:, ~free] @ x[~free], rcond=None)[0]
        out = free & ((x < lo) | (x > hi))
        if not out.any():
            break
        x[out] = np.clip(x[out], lo[out], hi[out])
        free &= ~out
    return x


def summary(outcomes: list[Outcome]) -> dict:
    """Counts of a list of outcomes (one velocity scale)."""
    n = len(outcomes)
    recovered = sum(o.recovered for o in outcomes)
    return {"n": n, "recovered": recovered, "recovered_fraction": recovered / n}


def replay_dataset(
    path: Path, model: str, shrink: float = 0.95, video: Path | None = None, n_videos: int = 3
) -> dict:
    """Replay every ``ok`` point at ``shrink`` and at :data:`OUTSIDE_SCALE`; the CLI's JSON.

    With ``video``, the first ``n_videos`` points (at ``shrink``) are also written there as GIFs.
    """
    if not shrink > 0:
        raise ValueError(f"--shrink must be > 0, got {shrink}")
    recs = load_recoveries(Path(path), model)
    if not recs:
        raise ValueError(f"{path}: no ok points to replay")
    replayer = Replayer(model)
    inside = [replayer.replay(r, shrink) for r in recs]
    outside = [replayer.replay(r, OUTSIDE_SCALE) for r in recs]
    result = {
        **summary(inside),
        "shrink": shrink,
        "failures": [
            {"x": o.x, "direction": o.direction, "reason": o.reason}
            for o in inside
            if not o.recovered
        ],
        "outside": {"scale": OUTSIDE_SCALE, **summary(outside)},
    }
    if video is not None:
        result["videos"] = [str(p) for p in write_videos(model, recs[:n_videos], shrink, video)]
    return result


def write_videos(model: str, recs: list[Recovery], scale: float, out: Path) -> list[Path]:
    """Render replays as GIFs in ``out``; returns the files."""
    import imageio.v2 as imageio

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    replayer = Replayer(model, render=True)
    paths = []
    for rec in recs:
        frames: list = []
        replayer.replay(rec, scale, frames)
        path = out / f"replay_{model}_{rec.direction}_{rec.x:+.3f}.gif"
        imageio.mimsave(path, frames, duration=FRAME_S)
        paths.append(path)
    replayer.env.close()
    return paths
