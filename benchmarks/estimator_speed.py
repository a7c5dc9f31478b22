"""Speed of the learned balance estimator against its peers, measured in the same run.

    python benchmarks/estimator_speed.py --model flat [--estimator DIR] [--batch 1000000]

Prints (medians of ``--repeats``): batched states/s and single-state microseconds of the
estimator (goals: >= 1,000,000 states/s on 2 cores, <= 20 us) and of the XCoM rule on the same
states; the labeler's ray margin of one of those states (s, a cold solve); and an env step with
and without the ``BalanceEstimate`` wrapper (goal: <= 10 % more; runs of the two alternate, the
overhead is the median paired ratio), both replaying the baseline's actions of one episode under
the env's random pushes, so that every step is in a stance and estimated (``estimated``: the
fraction that was). The states are the baseline's under the env's random pushes, tiled to the
batch size.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import gymnasium as gym
import numpy as np

import bobgym  # noqa: F401  (registers the envs)
from bobgym import catalogue
from bobgym.envs.wrappers import BalanceEstimate
from bobgym.estimator import Estimator
from bobgym.estimator.features import xcom_margins


def visited(env_id: str, n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """``n`` states of the baseline under random pushes (qpos, qvel, com, com_vel, mode)."""
    env = gym.make(env_id)
    agent = catalogue.load_baseline(env_id, env)
    out = {k: [] for k in ("qpos", "qvel", "com", "com_vel", "mode")}
    obs, info = env.reset(seed=seed)
    while len(out["mode"]) < n:
        obs, _, terminated, truncated, info = env.step(agent(obs))
        if terminated or truncated:
            obs, info = env.reset(seed=seed + len(out["mode"]))
            continue
        d = env.unwrapped.data
        for k, v in (("qpos", d.qpos), ("qvel", d.qvel), ("com", info["com"]),
                     ("com_vel", info["com_vel"]), ("mode", info["contact_mode"])):  # fmt: skip
            out[k].append(np.array(v, copy=True))
    return {k: np.array(v) for k, v in out.items()}


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def baseline_actions(env_id: str, steps: int, seed: int = 0) -> list[np.ndarray]:
    """The baseline's actions of one episode from ``reset(seed)`` under the env's random pushes
    (at most ``steps``): replayed, they give both envs the same standing motion."""
    env = gym.make(env_id)
    agent = catalogue.load_baseline(env_id, env)
    obs, _ = env.reset(seed=seed)
    actions = []
    while len(actions) < steps:
        actions.append(agent(obs))
        obs, _, terminated, truncated, _ = env.step(actions[-1])
        if terminated or truncated:
            break
    return actions


def _env_steps_us(plain, wrapped, actions, repeats: int) -> tuple[float, float, float, float]:
    """Median step time (us) of both envs replaying ``actions`` from ``reset(seed=0)``, the median
    of the paired ratios minus 1 (the runs alternate, so that a drift of the machine's speed hits
    both alike) and the fraction of the wrapped steps that had an estimate (in a stance)."""

    def run(env) -> float:
        env.reset(seed=0)
        t = time.perf_counter()
        for a in actions:
            env.step(a)
        return (time.perf_counter() - t) / len(actions) * 1e6

    pairs = [(run(plain), run(wrapped)) for _ in range(repeats)]
    ratio = statistics.median(w / p for p, w in pairs)
    steps = statistics.median(p for p, _ in pairs), statistics.median(w for _, w in pairs)
    wrapped.reset(seed=0)
    seen = [wrapped.step(a)[-1]["balance_class"] is not None for a in actions]
    return *steps, ratio - 1, sum(seen) / len(seen)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", default="flat", choices=catalogue.model_names(bob=True))
    p.add_argument("--estimator", default=None, help="artifact directory (default: shipped)")
    p.add_argument("--batch", type=int, default=1_000_000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--no-labeler", action="store_true", help="skip the labeler's solve")
    args = p.parse_args()
    est = Estimator.load(args.estimator or args.model)
    env_id = catalogue.benchmark_env(args.model)
    base = visited(env_id, 200)
    reps = -(-args.batch // 200)
    batch = {k: np.concatenate([v] * reps)[: args.batch] for k, v in base.items()}
    res: dict = {"model": args.model, "batch": args.batch}
    t = _median_time(lambda: est.estimate(**batch), args.repeats)
    res["estimator_states_per_s"] = args.batch / t
    t = _median_time(lambda: xcom_margins(est.layout, batch["com"], batch["com_vel"]),
                     args.repeats)  # fmt: skip
    res["xcom_states_per_s"] = args.batch / t
    one = {k: v[0] for k, v in base.items()}
    n = 20_000

    def singles(fn) -> float:
        return _median_time(lambda: [fn() for _ in range(n)], args.repeats) / n * 1e6

    res["estimator_single_us"] = singles(lambda: est.estimate_one(**one))
    res["xcom_single_us"] = singles(lambda: xcom_margins(est.layout, one["com"], one["com_vel"]))
    if not args.no_labeler:
        from bobgym.labelers.state import StateLabeler

        labeler = StateLabeler(args.model)
        q, v, mode = base["qpos"][50], base["qvel"][50], int(base["mode"][50])
        t = time.perf_counter()
        labeler.margin(q, v, None, mode)
        res["labeler_single_s"] = time.perf_counter() - t
        res["speedup_single_vs_labeler"] = res["labeler_single_s"] / (
            res["estimator_single_us"] * 1e-6
        )
    actions = baseline_actions(env_id, 200)
    plain, wrapped = gym.make(env_id), BalanceEstimate(gym.make(env_id), est)
    res["env_steps"] = len(actions)
    res["env_step_us"], res["wrapped_step_us"], res["wrapper_overhead"], res["estimated"] = (
        _env_steps_us(plain, wrapped, actions, 4 * args.repeats)
    )
    res["batched_ratio_vs_xcom"] = res["estimator_states_per_s"] / res["xcom_states_per_s"]
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
