"""Steps/s and realtime factor of bobgym's envs against Gymnasium's Walker2d-v5, in one run.

    python benchmarks/env_speed.py [--steps 2000] [--rounds 5] [--json]

Two cases, each env running ``--steps`` steps per round and resetting on episode end; the median
over rounds is reported:

* ``small``: uniform random actions scaled by 0.1 (episodes last; stepping dominates);
* ``uniform``: uniform random actions over the whole action space (the standing envs fall in a
  few steps, so resets weigh as much as steps: ``steps_per_episode`` says how many).

The ratio compares simulated seconds per wall second (realtime factor), since the envs' control
steps differ in length (ours 10 ms, Walker2d 8 ms). ``reset_us`` is the median time of a
``reset()`` alone.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import gymnasium as gym
import numpy as np

from bobgym.catalogue import env_ids

PEER = "Walker2d-v5"
CASES = {"small": 0.1, "uniform": 1.0}  # case -> action scale
RESETS = 500  # resets timed per round


def run_round(env_id: str, scale: float, steps: int, seed: int) -> dict:
    """Steps per wall second, simulated seconds per step and episodes of one round."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    space = env.action_space
    actions = scale * np.random.default_rng(seed).uniform(
        space.low, space.high, (steps, *space.shape)
    )
    episodes = 1
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            episodes += 1
    elapsed = time.perf_counter() - start
    dt = env.unwrapped.dt
    env.close()
    return {"steps_per_s": steps / elapsed, "dt": dt, "steps_per_episode": steps / episodes}


def reset_time(env_id: str, seed: int) -> float:
    """Wall time (us) of one ``reset()``, averaged over :data:`RESETS` resets."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    start = time.perf_counter()
    for _ in range(RESETS):
        env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return elapsed / RESETS * 1e6


def measure(env_id: str, steps: int, rounds: int) -> dict:
    out = {"reset_us": statistics.median(reset_time(env_id, s) for s in range(rounds))}
    for case, scale in CASES.items():
        runs = [run_round(env_id, scale, steps, seed) for seed in range(rounds)]
        sps = statistics.median(r["steps_per_s"] for r in runs)
        dt = runs[0]["dt"]
        out[case] = {
            "steps_per_s": sps,
            "dt": dt,
            "realtime_factor": sps * dt,
            "steps_per_episode": statistics.median(r["steps_per_episode"] for r in runs),
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.steps < 1 or args.rounds < 1:
        parser.error("--steps and --rounds must be >= 1")
    results = {env_id: measure(env_id, args.steps, args.rounds) for env_id in [PEER, *env_ids()]}
    for case in CASES:
        peer = results[PEER][case]
        for r in results.values():
            r[case]["ratio_vs_walker2d_per_sim_second"] = (
                r[case]["realtime_factor"] / peer["realtime_factor"]
            )
            r[case]["ratio_vs_walker2d_per_step"] = r[case]["steps_per_s"] / peer["steps_per_s"]
    if args.json:
        print(json.dumps(results))
        return
    print(
        f"{'env':22s} {'reset us':>8s} {'dt (s)':>6s} | {'case':7s} {'steps/s':>8s} "
        f"{'realtime x':>10s} {'ratio/sim-s':>11s} {'steps/ep':>8s}"
    )
    for env_id, r in results.items():
        for k, case in enumerate(CASES):
            c = r[case]
            head = f"{env_id:22s} {r['reset_us']:8.1f} {c['dt']:6.3f}" if k == 0 else " " * 38
            print(
                f"{head} | {case:7s} {c['steps_per_s']:8.0f} {c['realtime_factor']:10.1f} "
                f"{c['ratio_vs_walker2d_per_sim_second']:11.2f} {c['steps_per_episode']:8.1f}"
            )
    print(
        f"(medians of {args.rounds} rounds of {args.steps} steps; cases: actions uniform x "
        f"{', '.join(f'{s:g} ({c})' for c, s in CASES.items())}; ratio > 1: faster than {PEER})"
    )


if __name__ == "__main__":
    main()
