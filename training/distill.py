"""Distil the expert into a fast policy: behaviour cloning, then DAgger (``bobgym train --algo
dagger``).

The expert (:class:`bobgym.evaluation.expert.ExpertAgent`) plans with the labeler and is far too
slow for a control loop; the student is a stable-baselines3 PPO policy (the env's PPO
architecture from ``hyperparams/ppo.yml``) whose deterministic action imitates the expert's.

- **Episodes.** Each is one push of the protocol: a boundary point's lean and direction
  (``runs/<model>.push.parquet``), an impulse ``f J*`` with ``f`` uniform in :data:`FRACTIONS`
  (beyond J*, so that the student also meets the expert's fallback where no recovery exists),
  the boundary's pulse on its body from t = 0, until :data:`HOLD_S` s after upright rest, a
  termination or :data:`HORIZON_S` s. Every draw comes from a generator seeded by (seed,
  iteration, episode).
- **Noise.** Where the expert acts, the env gets its action plus Gaussian noise of std
  ``noise`` (default :data:`NOISE`, the size of the student's errors), while the label stays the
  clean action: the data then shows the expert correcting the errors a student makes (DART,
  Laskey et al. 2017). The ``executed`` column holds what the env got.
- **Iterations.** Iteration 0 is behaviour cloning: the expert acts. In iteration ``k > 0`` the
  student of iteration ``k - 1`` acts, except at a fraction ``BETA ** k`` of the steps (drawn per
  step) where the expert does; the expert runs alongside every step (it keeps or re-plans its
  plan from the state the student put it in) and its action is the label (DAgger, Ross et al.
  2011). After each iteration the student is trained on all the data so far.
- **Files** (the run directory): ``data/iter<k>/ep<n>.parquet`` (one per episode, written
  atomically by this process: the observations, the expert's actions, who acted, the push and
  the outcome, the model hash), ``iter<k>/`` (that iteration's student: ``model.zip``,
  ``vecnormalize.pkl``, ``run.json`` as it stood) and the latest's three files at the top, so
  that ``bobgym evaluate --agent RUN_DIR`` and ``load_agent`` take it (or any ``iter<k>``) like
  a PPO run, and ``bobgym train --algo ppo --init-from`` fine-tunes it. A resumed run skips the
  episodes and students that exist: a killed run loses nothing it had written.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from bobgym.parallel import check_workers, map_tasks
from bobgym.training.protocol import FRACTIONS, HORIZON_S, draw_trial, pushed_points

HOLD_S = 1.0  # s an episode goes on at upright rest: the student must also learn to stand still
NOISE = 0.03  # std of the noise added to the expert's executed actions (normalised units)
BETA = 0.5  # the expert acts at BETA ** k of the steps of iteration k
EPOCHS = 40  # passes over the data per student fit
BATCH = 256
LEARNING_RATE = 1e-3
SCHEMA = pa.schema([
    ("step", pa.int32()), ("obs", pa.list_(pa.float64())), ("action", pa.list_(pa.float32())),
    ("executed", pa.list_(pa.float32())), ("expert_acted", pa.bool_()),
    ("expert_planned", pa.bool_()),
])  # fmt: skip


@dataclass(frozen=True)
class Episode:
    """One episode's push: a boundary point and an impulse (N s)."""

    iteration: int
    index: int
    x: float
    lean: float
    direction: int
    j_star: float
    impulse: float
    noise: float = NOISE


def episodes(
    boundary,
    iteration: int,
    count: int,
    seed: int,
    fractions: tuple[float, float] = FRACTIONS,
    noise: float = NOISE,
) -> list[Episode]:
    """The pushes of one iteration (module docstring), reproducible from ``seed``."""
    points = pushed_points(boundary)
    out = []
    for i in range(count):
        p, f = draw_trial(points, np.random.default_rng([seed, iteration, i]), fractions)
        out.append(Episode(iteration, i, p.x, p.lean, p.direction, p.impulse, f * p.impulse, noise))
    return out


# --- worker side ------------------------------------------------------------------------------
class Collector:
    """One env, its expert and (once there is one) the current student, in a worker process."""

    def __init__(
        self, env_id: str, env_kwargs: dict, lean_joint: str, duration: float, push: Path
    ) -> None:
        from bobgym.evaluation.expert import ExpertAgent
        from bobgym.training.train import make_env

        self.env_id, self.env = env_id, make_env(env_id, env_kwargs)
        self.expert = ExpertAgent(self.env, push=push)
        self.lean_joint, self.duration = lean_joint, duration
        self._student: tuple[str, object] | None = None

    def student(self, path: str):
        if self._student is None or self._student[0] != path:
            from bobgym.training.agents import load_policy

            self._student = (path, load_policy(path, self.env_id, self.env))
        return self._student[1]

    def run(self, episode: Episode, student: str | None, seed: int) -> dict:
        """The episode's rows and outcome."""
        from bobgym.envs.rest import RestRule, RestTracker

        push = {"magnitude": episode.impulse / self.duration, "direction": episode.direction,
                "duration": self.duration, "onset": 0.0}  # fmt: skip
        obs, info = self.env.reset(
            seed=0, options={"push": push, "joints": {self.lean_joint: episode.lean}}
        )
        rng = np.random.default_rng([seed, episode.iteration, episode.index, 1])
        beta = BETA**episode.iteration
        policy = self.student(student) if student else None
        dt = float(self.env.unwrapped.dt)
        rest = RestTracker(RestRule(), dt, info["com"][1])
        rows = {k: [] for k in SCHEMA.names}
        termination, tic = None, time.perf_counter()
        pulse_steps, hold_steps = round(self.duration / dt), round(HOLD_S / dt)
        for k in range(round(HORIZON_S / dt)):
            label = self.expert(obs)
            by_expert = policy is None or bool(rng.random() < beta)
            action = (np.clip(label + rng.normal(0.0, episode.noise, np.shape(label)), -1, 1)
                      if by_expert else policy(obs))  # fmt: skip
            for key, value in (("step", k), ("obs", obs.tolist()),
                               ("action", np.asarray(label, np.float32).tolist()),
                               ("executed", np.asarray(action, np.float32).tolist()),
                               ("expert_acted", by_expert),
                               ("expert_planned", self.expert.margins is not None)):  # fmt: skip
                rows[key].append(value)
            obs, _, terminated, _, info = self.env.step(action)
            if terminated:
                termination = info.get("termination") or "terminated"
                break
            if k + 1 >= pulse_steps and rest.update(info["com"], info["com_vel"]):
                if rest.still - rest.needed >= hold_steps:  # settled for HOLD_S s
                    break
        return {
            "episode": episode, "rows": rows, "termination": termination,
            "recovered": termination is None and rest.at_rest, "plans": self.expert.plans,
            "plan_s": self.expert.plan_s, "wall_s": time.perf_counter() - tic,
        }  # fmt: skip


def _collect(collector: Collector, task: tuple[Episode, str | None, int]) -> dict:
    return collector.run(*task)


# --- this process -----------------------------------------------------------------------------
def episode_path(run_dir: Path, episode: Episode) -> Path:
    return Path(run_dir) / "data" / f"iter{episode.iteration}" / f"ep{episode.index}.parquet"


def write_episode(run_dir: Path, result: dict, env_id: str, model: str, digest: str) -> None:
    """One episode's rows, with the push and the outcome in the file's metadata."""
    from bobgym.labelers.dataset import atomic_write

    e: Episode = result["episode"]
    meta = {"env": env_id, "model": model, "model_hash": digest, "iteration": e.iteration,
            "episode": e.index, "x": e.x, "lean": e.lean, "direction": e.direction,
            "J_star_Ns": e.j_star, "impulse_Ns": e.impulse, "noise": e.noise,
            "recovered": result["recovered"],
            "termination": result["termination"], "plans": result["plans"],
            "plan_s": result["plan_s"], "wall_s": result["wall_s"]}  # fmt: skip
    table = pa.table(result["rows"], schema=SCHEMA).replace_schema_metadata(
        {"bobgym.expert_episode": json.dumps(meta)}
    )
    atomic_write(table, episode_path(run_dir, e))


def read_episodes(run_dir: Path, digest: str) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """Every episode written so far: observations, expert actions and the episodes' metadata;
    a one-line ValueError for a corrupt file or one of another model hash."""
    obs, act, meta = [], [], []
    for path in sorted((Path(run_dir) / "data").glob("iter*/ep*.parquet")):
        try:
            table = pq.read_table(path)
            info = json.loads(table.schema.metadata[b"bobgym.expert_episode"])
        except (OSError, pa.ArrowException, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: not a readable expert episode ({exc})") from None
        if info.get("model_hash") != digest:
            raise ValueError(
                f"{path}: expert data of model hash {info.get('model_hash')}, not {digest}"
            )
        meta.append(info)
        if table.num_rows:
            obs.append(np.array(table.column("obs").to_pylist(), dtype=np.float64))
            act.append(np.array(table.column("action").to_pylist(), dtype=np.float32))
    if not obs:
        return np.empty((0, 0)), np.empty((0, 0), np.float32), meta
    return np.concatenate(obs), np.concatenate(act), meta


def fit_student(env_id: str, obs: np.ndarray, actions: np.ndarray, seed: int, out: Path) -> dict:
    """A PPO policy (the env's PPO architecture) regressed on the expert's actions; saved as
    ``model.zip`` and ``vecnormalize.pkl`` in ``out``. Returns the fit's training error."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from bobgym.training.config import load_hyperparams
    from bobgym.training.train import make_env

    hp = load_hyperparams("ppo", env_id)
    venv = VecNormalize(DummyVecEnv([lambda: make_env(env_id, hp.env_kwargs)]),
                        norm_obs=True, norm_reward=False, gamma=hp.gamma)  # fmt: skip
    venv.obs_rms.mean, venv.obs_rms.var = obs.mean(axis=0), obs.var(axis=0) + 1e-8
    venv.obs_rms.count = float(len(obs))
    model = PPO(hp.policy, venv, seed=seed, device="cpu", policy_kwargs=hp.policy_kwargs,
                **hp.algo_kwargs)  # fmt: skip
    policy = model.policy
    x = torch.as_tensor(venv.normalize_obs(obs), dtype=torch.float32)
    y = torch.as_tensor(np.clip(actions, -1.0, 1.0), dtype=torch.float32)
    generator = torch.Generator().manual_seed(seed)
    params = [*policy.features_extractor.parameters(),
              *policy.mlp_extractor.policy_net.parameters(),
              *policy.action_net.parameters()]  # fmt: skip
    optimiser = torch.optim.Adam(params, lr=LEARNING_RATE)

    def mean_action(batch: torch.Tensor) -> torch.Tensor:
        latent = policy.mlp_extractor.forward_actor(policy.extract_features(batch))
        return policy.action_net(latent)

    losses = []
    for _ in range(EPOCHS):
        order = torch.randperm(len(x), generator=generator)
        total = 0.0
        for a in range(0, len(x), BATCH):
            idx = order[a : a + BATCH]
            loss = torch.mean((mean_action(x[idx]).clamp(-1.0, 1.0) - y[idx]) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(x))
    with torch.no_grad():
        fitted = mean_action(x).clamp(-1.0, 1.0)
        mse = float(torch.mean((fitted - y) ** 2))
    out.mkdir(parents=True, exist_ok=True)
    model.save(str(out / "model.zip"))
    venv.save(str(out / "vecnormalize.pkl"))
    variance = float(np.mean(np.var(np.clip(actions, -1, 1), axis=0)))
    return {"samples": len(x), "mse": mse, "r2": 1.0 - mse / variance if variance else None,
            "final_epoch_loss": losses[-1]}  # fmt: skip


def distill(
    env_id: str,
    out: Path,
    iterations: int = 3,
    episodes_per_iteration: int = 100,
    seed: int = 0,
    workers: int = 1,
    push: Path | None = None,
    backend: str = "local",
    fractions: tuple[float, float] = FRACTIONS,
    noise: float = NOISE,
    progress: bool = True,
    command: list[str] | None = None,
) -> dict:
    """Run (or resume) a distillation into ``out`` (module docstring); the run record."""
    import shutil

    from bobgym import __version__
    from bobgym.evaluation.scoring import env_factory, load_push, push_path
    from bobgym.models import model_hash
    from bobgym.training.train import model_of_env

    check_workers(workers)
    if iterations < 1 or episodes_per_iteration < 1:
        raise ValueError("iterations and episodes per iteration must be >= 1")
    if not 0.0 <= noise < 1.0:
        raise ValueError(f"the expert's action noise must be in [0, 1), got {noise}")
    boundary = load_push(env_id, push)
    model = model_of_env(env_id)
    digest = model_hash(model)
    out = Path(out)
    record_path = out / "run.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else None
    settings = {"iterations": iterations, "episodes_per_iteration": episodes_per_iteration,
                "seed": seed, "fractions": list(fractions), "beta": BETA, "epochs": EPOCHS,
                "horizon_s": HORIZON_S, "hold_s": HOLD_S, "noise": noise}  # fmt: skip
    if record is not None and (record.get("env") != env_id or record.get("model_hash") != digest):
        raise ValueError(f"{out} holds a run of {record.get('env')} hash "
                         f"{record.get('model_hash')}, not {env_id} {digest}")  # fmt: skip
    if record is None:
        record = {"env": env_id, "algo": "ppo", "trainer": "dagger", "model": model,
                  "model_hash": digest, "bobgym_version": __version__, "seed": seed,
                  "push_boundary": {"duration_s": boundary.duration, "body": boundary.body},
                  "iterations": [], "sessions": []}  # fmt: skip
    record["settings"] = settings
    tic = time.perf_counter()
    env_kwargs = dict(env_factory(env_id, boundary).args[1])
    setup_args = (env_id, env_kwargs, boundary.lean_joint, boundary.duration,
                  push_path(env_id, push))  # fmt: skip
    done = {it["iteration"]: it for it in record["iterations"]}
    for k in range(iterations):
        student = str(out / f"iter{k - 1}") if k > 0 else None
        todo = [e for e in episodes(boundary, k, episodes_per_iteration, seed, fractions, noise)
                if not episode_path(out, e).exists()]  # fmt: skip
        map_tasks(
            _collect, [(e, student, seed) for e in todo], workers, Collector, setup_args,
            progress=f"dagger iteration {k}" if progress else None, backend=backend,
            on_result=lambda r: write_episode(out, r, env_id, model, digest),
        )  # fmt: skip
        if k in done and (out / f"iter{k}" / "model.zip").exists():
            continue
        obs, actions, meta = read_episodes(out, digest)
        mine = [m for m in meta if m["iteration"] == k]
        fit = fit_student(env_id, obs, actions, seed, out / f"iter{k}")
        done[k] = {"iteration": k, "episodes": len(mine),
                   "recovered": sum(m["recovered"] for m in mine),
                   "expert_plan_s": sum(m["plan_s"] for m in mine), **fit}  # fmt: skip
        record["iterations"] = [done[i] for i in sorted(done)]
        for name in ("model.zip", "vecnormalize.pkl"):
            shutil.copy2(out / f"iter{k}" / name, out / name)
        record_path.write_text(json.dumps(record, indent=1))
        (out / f"iter{k}" / "run.json").write_text(json.dumps(record, indent=1))
    record["sessions"].append({"command": command, "wall_s": time.perf_counter() - tic})
    record["run_dir"] = str(out)
    record_path.write_text(json.dumps(record, indent=1))
    return record
