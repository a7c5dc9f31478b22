"""Steps/s and realtime factor of bobgym's envs against Gymnasium's Walker2d-v5, in one run.

    python benchmarks/env_speed.py [--steps 2000] [--rounds 5] [--json]

Each env takes random actions (scaled by 0.1, resets on termination) for ``--steps`` steps per
round; the median over rounds is reported. The ratio compares simulated seconds per wall second
(realtime factor), since the envs' control steps differ in length (ours 10 ms, Walker2d 8 ms).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import gymnasium as gym
import numpy as np

import bobgym  # noqa: F401  (registers the envs)

ENVS = ["SegmentedFootStand-v0", "FlatFootStand-v0", "LIPStand-v0"]
PEER = "Walker2d-v5"


def steps_per_second(env_id: str, steps: int, seed: int = 0) -> tuple[float, float]:
    """(env steps per wall second, simulated seconds per env step) of one round."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-0.1, 0.1, (steps, env.action_space.shape[0]))
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    dt = env.unwrapped.dt
    env.close()
    return steps / elapsed, dt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = {}
    for env_id in [PEER, *ENVS]:
        rounds = [steps_per_second(env_id, args.steps, seed) for seed in range(args.rounds)]
        sps = statistics.median(r[0] for r in rounds)
        dt = rounds[0][1]
        results[env_id] = {"steps_per_s": sps, "dt": dt, "realtime_factor": sps * dt}
    peer = results[PEER]["realtime_factor"]
    for r in results.values():
        r["ratio_vs_walker2d_per_sim_second"] = r["realtime_factor"] / peer
        r["ratio_vs_walker2d_per_step"] = r["steps_per_s"] / results[PEER]["steps_per_s"]
    if args.json:
        print(json.dumps(results))
        return
    print(f"{'env':24s} {'steps/s':>9s} {'dt (s)':>7s} {'realtime x':>10s} {'ratio/sim-s':>11s}")
    for env_id, r in results.items():
        print(
            f"{env_id:24s} {r['steps_per_s']:9.0f} {r['dt']:7.3f} {r['realtime_factor']:10.1f} "
            f"{r['ratio_vs_walker2d_per_sim_second']:11.2f}"
        )
    print(f"(median of {args.rounds} rounds of {args.steps} steps; ratio > 1: faster than {PEER})")


if __name__ == "__main__":
    main()
