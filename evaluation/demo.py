"""Push-recovery demo of the baseline controller: frames, a GIF and a COM/COP plot."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

import bobgym  # noqa: F401  (registers the envs)
from bobgym.envs.baseline import StandingController
from bobgym.envs.rest import RestRule, RestTracker


def push_recovery_demo(
    env_id: str,
    out: Path,
    push: dict,
    seconds: float = 3.0,
    fps: int = 25,
    video: bool = True,
    seed: int = 0,
) -> dict:
    """Run the baseline controller through one push; write frames, a GIF and a plot to ``out``."""
    for name, value in (("seconds", seconds), ("fps", fps)):
        if not value > 0:
            raise ValueError(f"{name} must be positive, got {value}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = gym.make(env_id, render_mode="rgb_array" if video else None, random_pushes=False)
    controller = StandingController(env)
    obs, info = env.reset(seed=seed, options={"push": push})
    dt = env.unwrapped.dt
    rest = RestTracker(RestRule(), dt, info["com"][1])
    every = max(1, int(round(1.0 / (fps * dt))))
    frames, log = [], []
    termination = None
    for step in range(int(round(seconds / dt))):
        obs, _, terminated, truncated, info = env.step(controller(obs))
        log.append((info["time"], *info["com"], *info["com_vel"], info["cop"], info["push_force"],
                    info["contact_mode"]))  # fmt: skip
        rest.update(info["com"], info["com_vel"])
        if video and step % every == 0:
            frames.append(env.render())
        if terminated or truncated:
            termination = info["termination"]
            break
    env.close()
    t, x, z, xd, _, cop, force, mode = np.array(log).T
    frames_dir = out / "frames"
    if frames:
        import imageio.v3 as iio

        frames_dir.mkdir(exist_ok=True)
        for i, frame in enumerate(frames):
            iio.imwrite(frames_dir / f"frame_{i:04d}.png", frame)
        iio.imwrite(out / "demo.gif", np.stack(frames), duration=1000 / fps, loop=0)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax1.plot(t, x, label="COM x")
    ax1.plot(t, cop, label="COP x", alpha=0.8)
    ax1.set_ylabel("x (m)")
    ax1.legend(loc="best")
    ax1.set_title(f"{env_id}: baseline controller, {push['magnitude']:g} N push")
    ax2.plot(t, xd, label="COM x-velocity")
    ax2.set_ylabel("m/s")
    ax2b = ax2.twinx()
    ax2b.fill_between(t, force, step="pre", color="tab:red", alpha=0.2, label="push force")
    ax2b.set_ylabel("push (N)")
    ax2.set_xlabel("time (s)")
    fig.tight_layout()
    plot = out / "com_cop.png"
    fig.savefig(plot, dpi=120)
    plt.close(fig)
    recovered = termination is None and rest.at_rest
    return {
        "env": env_id,
        "recovered": bool(recovered),
        "termination": termination,
        "seconds": float(t[-1]),
        "max_com_speed": float(np.max(np.abs(xd))),
        "contact_modes": sorted({int(m) for m in mode}),
        "plot": str(plot),
        "frames": len(frames),
        "frames_dir": str(frames_dir) if frames else None,
    }
