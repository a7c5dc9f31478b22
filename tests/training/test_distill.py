"""Distillation of the expert: a tiny cloning and DAgger run imitates it, resumes, and names
bad data."""

import json

import gymnasium as gym
import numpy as np
import pytest

import bobgym  # noqa: F401
from bobgym.training import distill as D
from bobgym.training.agents import load_agent

ENV = "FlatFootStand-v0"


@pytest.fixture(scope="module")
def run(tmp_path_factory, flat_home_push):
    """Two noise-free expert episodes (cloning), then one DAgger episode with the expert's
    actions noisy, at small pushes."""
    push = flat_home_push
    out = tmp_path_factory.mktemp("distill") / "run"
    kwargs = dict(episodes_per_iteration=2, push=push, progress=False, fractions=(0.2, 0.4))
    D.distill(ENV, out, iterations=1, noise=0.0, **kwargs)
    record = D.distill(ENV, out, iterations=2, episodes_per_iteration=1, push=push,
                       progress=False, fractions=(0.2, 0.4), noise=0.03)  # fmt: skip
    return out, record


def test_student_imitates_the_expert_on_its_states(run):
    out, record = run
    obs, actions, meta = D.read_episodes(out, record["model_hash"])
    assert [m["iteration"] for m in meta] == [0, 0, 1]
    assert all(m["recovered"] for m in meta if m["iteration"] == 0)  # the expert's episodes
    assert len(obs) == len(actions) > 100
    env = gym.make(ENV)
    student = load_agent(str(out), ENV, env)  # the run directory, as bobgym evaluate takes it
    predicted = np.array([student(o) for o in obs])
    error = np.mean((predicted - np.clip(actions, -1, 1)) ** 2)
    assert error < 0.1 * np.mean(np.var(actions, axis=0))  # R^2 above 0.9 on the expert's states
    assert record["iterations"][-1]["r2"] > 0.9
    assert (out / "iter1" / "run.json").exists()  # an iteration's student is a run directory


def test_noise_is_on_the_expert_steps_only(run):
    """The DAgger episode's expert steps execute its label plus noise, its student steps the
    student's own action; the labels stay clean."""
    import pyarrow.parquet as pq

    out, _ = run
    table = pq.read_table(out / "data" / "iter1" / "ep0.parquet")
    assert json.loads(table.schema.metadata[b"bobgym.expert_episode"])["noise"] == 0.03
    label, executed = (np.array(table.column(c).to_pylist()) for c in ("action", "executed"))
    by_expert = np.array(table.column("expert_acted").to_pylist())
    assert by_expert.any() and not by_expert.all()
    diff = np.abs(executed - np.clip(label, -1, 1))[by_expert]
    assert 0.01 < np.sqrt(np.mean(diff**2)) < 0.05  # the noise's std, 0.03
    env = gym.make(ENV)
    student = load_agent(str(out / "iter0"), ENV, env)
    obs = np.array(table.column("obs").to_pylist())[~by_expert]
    np.testing.assert_allclose([student(o) for o in obs], executed[~by_expert], atol=1e-5)


def test_a_resumed_run_adds_nothing_it_has(run, flat_home_push):
    out, record = run
    files = sorted(p.stat().st_mtime_ns for p in (out / "data").glob("iter*/ep*.parquet"))
    again = D.distill(ENV, out, iterations=2, episodes_per_iteration=1,
                      push=flat_home_push, progress=False,
                      fractions=(0.2, 0.4))  # fmt: skip
    assert sorted(p.stat().st_mtime_ns for p in (out / "data").glob("iter*/ep*.parquet")) == files
    assert again["iterations"] == record["iterations"]
    assert json.loads((out / "run.json").read_text())["algo"] == "ppo"


def test_episodes_are_reproducible_and_within_the_fractions(flat_home_push):
    from bobgym.labelers.push_boundary import load_push_boundary

    b = load_push_boundary(flat_home_push, "flat")
    first, second = D.episodes(b, 1, 5, 3, (0.2, 1.3)), D.episodes(b, 1, 5, 3, (0.2, 1.3))
    assert first == second != D.episodes(b, 1, 5, 4, (0.2, 1.3))
    assert all(0.2 <= e.impulse / e.j_star <= 1.3 for e in first)


def test_corrupt_episode_is_named(run, tmp_path):
    out, record = run
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(out, copy)
    bad = next((copy / "data").glob("iter0/ep0.parquet"))
    bad.write_bytes(b"not parquet")
    with pytest.raises(ValueError, match="ep0.parquet: not a readable expert episode"):
        D.read_episodes(copy, record["model_hash"])
    with pytest.raises(ValueError, match="model hash"):
        D.read_episodes(out, "0000")
