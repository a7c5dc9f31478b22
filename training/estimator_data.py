"""States the envs visit, to be labeled for the learned estimator (issue 17).

Three sources, each a set of *chains* (neighbouring states of one episode, labeled one after the
other so that each solve warm-starts the next):

* ``rollout``: the baseline and the shipped agents under the env's random pushes, a state every
  ``every`` control steps while no pulse acts (a state under a pulse needs the pulse to be
  labeled; the estimator answers for the state alone);
* ``post_push``: the protocol's pulse (``PULSE_S`` on the env's push body) from rest at random
  magnitudes, the state as the pulse ends and the next ones of the recovery;
* ``direction``: a visited posture in flat stance with a random velocity direction of its
  hinges (the foot at rest), the ray's whole line being labeled by one solve.

A split is one push distribution and seed range: ``train``, ``test`` and ``active`` share the
env's own pushes (test on other seeds, never trained on; active is the pool that active learning
picks from), ``shift`` pushes another body with pulses of other durations. The states file is
the labeler's (:mod:`bobgym.labelers.margins`) with columns ``chain``, ``source``, ``split``,
``agent`` added; states the labeler refuses (off the stance, mostly mid-fall) are dropped and
counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np
import pyarrow as pa

from bobgym import catalogue
from bobgym.labelers import dataset as ds
from bobgym.labelers.state import StateLabeler
from bobgym.training.agents import load_agent, pretrained_dir

PULSE_S = 0.1  # s: the push protocol's pulse (issue 15)
CHAIN_LENGTH = 16  # states per chain at most: one cold solve (10-50 warm ones) per chain
DIRECTION_SPEED = 0.5  # rad/s: standard deviation of a random hinge velocity
DIRECTION_JOINTS = ("ankle", "knee", "hip", "torso", "lip_x")  # hinges a direction moves


@dataclass(frozen=True)
class Split:
    """One push distribution: the env's keyword arguments and the protocol pulse's body."""

    name: str
    seed: int
    env_kwargs: dict
    body: str | None = None  # the post-push pulse's body (None: the env's push body)
    durations: tuple[float, ...] = (PULSE_S,)


SPLITS = {
    "train": Split("train", 0, {}),
    "test": Split("test", 10_000, {}),
    # the active-learning pool (:mod:`bobgym.training.estimator_active`): the training pushes
    "active": Split("active", 30_000, {}),
    # another body (the thigh; the LIP has one body) and pulses of other durations
    "shift": Split("shift", 20_000, {"push_duration_range": (0.02, 0.05)}, "thigh", (0.05, 0.2)),
}


def agents_of(env_id: str) -> list[str]:
    """The agents that visit states: the baseline and the shipped PPO agent where there is one
    (the one the shipped estimators were trained with)."""
    shipped = (pretrained_dir(env_id, "ppo") / "model.zip").exists()
    return ["baseline", "ppo"] if shipped else ["baseline"]


def _make(env_id: str, split: Split, **extra):
    kwargs = dict(split.env_kwargs)
    model = catalogue.model(catalogue.env(env_id).model)
    if model.family == catalogue.LIP:
        kwargs.pop("push_body", None)
    elif split.body is not None:
        kwargs["push_body"] = split.body
    return gym.make(env_id, **kwargs, **extra)


def _episode(env, agent, seed: int, steps: int, every: int, options: dict | None, first: int):
    """States ``(qpos, qvel, mode)`` of one episode: every ``every`` steps from step ``first``,
    while no pulse acts, until it ends."""
    obs, _ = env.reset(seed=seed, options=options)
    data, out = env.unwrapped.data, []
    for k in range(steps):
        obs, _, terminated, truncated, info = env.step(agent(obs))
        if terminated or truncated:
            break
        if k >= first and (k - first) % every == 0 and not info["push_active"]:
            out.append((data.qpos.copy(), data.qvel.copy(), int(info["contact_mode"])))
    return out


def _chunks(states: list, n: int) -> list[list]:
    return [states[i : i + n] for i in range(0, len(states), n)]


def collect(
    env_id: str,
    split: str,
    episodes: int,
    steps: int = 300,
    every: int = 20,
    directions: float = 0.3,
) -> tuple[list[dict], dict]:
    """The states file rows of ``split`` for ``env_id``: ``episodes`` random-push episodes per
    agent, as many post-push episodes, and ``directions`` random directions per state of those;
    and a summary (counts per source, refused states). Chains are runs of consecutive states of
    one source (episodes follow each other: every one starts standing), the directions sorted by
    their COM so that neighbours are near."""
    sp = SPLITS[split]
    model = catalogue.env(env_id).model
    labeler = StateLabeler(model)
    rng = np.random.default_rng(sp.seed)
    chains: list[tuple[str, str, list]] = []
    for agent_name in agents_of(env_id):
        env = _make(env_id, sp)
        agent = load_agent(agent_name, env_id, env)
        rollout, post = [], []
        for e in range(episodes):
            rollout += _episode(env, agent, sp.seed + e, steps, every, None, every)
            # post-push: the protocol pulse from rest, the state as it ends and after
            duration = float(rng.choice(sp.durations))
            options = {"push": {"magnitude": float(rng.uniform(2.0, 25.0)) / duration,
                                "direction": int(rng.choice([-1, 1])), "duration": duration,
                                "onset": 0.0}}  # fmt: skip
            first = int(round(duration / env.unwrapped.dt))
            post += _episode(env, agent, sp.seed + e, 100, every // 2, options, first)
        env.close()
        chains += [("rollout", agent_name, c) for c in _chunks(rollout, CHAIN_LENGTH)]
        chains += [("post_push", agent_name, c) for c in _chunks(post, CHAIN_LENGTH)]
    mjmodel = labeler.mjmodel
    moved = [int(mjmodel.joint(n).dofadr[0]) for n in DIRECTION_JOINTS
             if mujoco.mj_name2id(mjmodel, mujoco.mjtObj.mjOBJ_JOINT, n) >= 0]  # fmt: skip
    flat = [s for _, _, c in chains for s in c if s[2] == 1]
    picked = []
    for _ in range(int(directions * sum(len(c) for _, _, c in chains)) if flat else 0):
        q, _, mode = flat[int(rng.integers(len(flat)))]
        v = np.zeros(mjmodel.nv)
        v[moved] = rng.normal(0.0, DIRECTION_SPEED, len(moved))
        picked.append((q, v, mode))
    data = mujoco.MjData(mjmodel)

    def com_x(q: np.ndarray) -> float:
        data.qpos[:] = q
        mujoco.mj_kinematics(mjmodel, data)
        mujoco.mj_comPos(mjmodel, data)
        return float(data.subtree_com[0, 0])

    picked.sort(key=lambda s: com_x(s[0]))
    extra = [("direction", "none", c) for c in _chunks(picked, CHAIN_LENGTH)]
    rows, refused = [], 0
    for chain, (source, agent_name, states) in enumerate(chains + extra):
        for q, v, mode in states:
            try:
                labeler.stance_state(q, v, mode)
            except ValueError:
                refused += 1
                continue
            rows.append({"id": len(rows), "chain": chain, "qpos": q.tolist(), "qvel": v.tolist(),
                         "mode": mode, "source": source, "split": split,
                         "agent": agent_name})  # fmt: skip
    counts = {s: sum(r["source"] == s for r in rows) for s in ("rollout", "post_push", "direction")}
    return rows, {"env": env_id, "split": split, "states": len(rows), "refused": refused, **counts}


def write_states(path, rows: list[dict]) -> None:
    """Write a states file (atomically: a killed collection leaves none)."""
    ds.atomic_write(pa.Table.from_pylist(rows), path)
