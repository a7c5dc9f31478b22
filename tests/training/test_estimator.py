"""The estimator's pipeline on the LIP, whose ground truth is closed-form (the XCoM on the foot):
the ray samples' labels, a tiny run of ``bobgym train-estimator`` end to end, resume, the
artifact's checks, the env wrapper and the command line's errors."""

from __future__ import annotations

import json
import os
import shutil

import gymnasium as gym
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bobgym.cli import main
from bobgym.envs.wrappers import BalanceEstimate
from bobgym.estimator import Estimator
from bobgym.estimator.features import FeatureLayout, com_state, xcom_ends
from bobgym.labelers.margins import label_states
from bobgym.models import load_model
from bobgym.training.estimator_active import acquisition, select
from bobgym.training.estimator_run import _keep_chains, evaluate_artifact, read_heldout
from bobgym.training.estimator_set import read_rays, samples

TINY = ["--episodes", "1,1,1", "--members", "2", "--hidden", "8", "--epochs", "20", "--active",
        "8", "--active-episodes", "1"]  # fmt: skip


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A tiny LIP estimator trained from scratch (its BoB in the run's own ``runs/``)."""
    root = tmp_path_factory.mktemp("lip_estimator")
    cwd = os.getcwd()
    os.chdir(root)
    try:
        assert main(["train-estimator", "--model", "lip", *TINY, "--json"]) == 0
    finally:
        os.chdir(cwd)
    return root / "runs" / "estimator" / "lip"


def test_ray_samples_carry_the_closed_form_labels(tmp_path):
    """Every state (x, s v) on a labeled LIP ray, either sign of s, has the ends that the XCoM
    on the foot gives it: the ray's one label covers its whole line."""
    states = tmp_path / "states.parquet"
    rows = [{"id": i, "chain": 0, "qpos": [x], "qvel": [v], "mode": 1}
            for i, (x, v) in enumerate([(0.02, 0.2), (-0.03, -0.1), (0.05, 0.4)])]  # fmt: skip
    pq.write_table(pa.Table.from_pylist(rows), states)
    labels = tmp_path / "labels.parquet"
    label_states("lip", states, labels)
    rays, counts = read_rays(states, labels)
    assert counts == {"rays": 3, "unknown": 0}
    model = load_model("lip")
    lay = FeatureLayout.from_model(model)
    s = samples(model, lay, rays, seed=0)
    has = ~np.isnan(s.ends[:, 0])
    assert has.all() and (s.com_vx < 0).any() and (s.com_vx > 0).any()
    assert s.ends == pytest.approx(xcom_ends(lay, s.x), abs=2e-3)
    assert (s.balanced == (s.margin > 0)).mean() > 0.99  # up to the NLP's 1e-3 at the ends
    assert 0.2 < s.balanced.mean() < 0.8  # samples on both sides of the boundary


def test_the_run_writes_an_artifact_whose_card_is_reproducible(run_dir, capsys):
    art = run_dir / "artifact"
    card = json.loads((art / "card.json").read_text())
    assert {"weights.npz", "card.json", "MODEL_CARD.md", "heldout.parquet"} <= {
        p.name for p in art.iterdir()
    }
    est = Estimator.load(art)
    again = evaluate_artifact(est, read_heldout(art / "heldout.parquet"))
    assert json.loads(json.dumps(again)) == card["metrics"]
    # the LIP's XCoM prior is exact: the learned correction must not spoil it
    m = card["metrics"]["test_visited"]["estimator"]
    assert m["boundary_error_median"] < 0.01 and m["accuracy"] > 0.95
    capsys.readouterr()
    assert main(["estimate", "--model", "lip", "--estimator", str(art), "--evaluate",
                 "--json"]) == 0  # fmt: skip
    assert json.loads(capsys.readouterr().out)["metrics"] == card["metrics"]


def test_the_active_round_labels_the_least_certain_states_and_trains_on_them(run_dir):
    card = json.loads((run_dir / "artifact" / "card.json").read_text())
    act = card["active"]
    assert act["states"]["states"] == 8 and act["states"]["pool"] > 8
    assert act["labels"]["states"] == 8 and act["rays"]["rays"] + act["rays"]["unknown"] <= 8
    assert "metrics_before_active" in card and "--active 8 --active-episodes 1" in card["command"]
    pool = pq.read_table(run_dir / "pool_active.parquet").to_pylist()
    picked = pq.read_table(run_dir / "states_active.parquet").to_pylist()
    worst_kept = max(r["acquisition"] for r in picked)
    ids = {r["id"] for r in picked}
    assert all(r["acquisition"] >= worst_kept for r in pool if r["id"] not in ids)
    assert [r["id"] for r in picked] == sorted(ids)  # pool order, pool ids
    # the LIP's estimator is the XCoM rule: the least certain states are those nearest the
    # rule's boundary, whatever their order in the pool
    est = Estimator.load(run_dir / "artifact")
    lay, model = est.layout, load_model("lip")
    x, z, *_ = com_state(model, [0.0], [0.0])[0]
    edge = np.sqrt(lay.gravity / z) * (lay.toe - x)  # the boundary's velocity at rest's x
    speeds = [0.0, 0.5 * edge, edge + 0.004, 2.0 * edge, edge - 0.003, 0.9 * edge]
    pool = [{"id": i, "chain": 0, "qpos": [0.0], "qvel": [v], "mode": 1}
            for i, v in enumerate(speeds)]  # fmt: skip
    for r, a in zip(pool, acquisition(est, model, pool)):
        r["acquisition"] = a
    chosen = select(pool, 2)
    assert [r["id"] for r in chosen] == [2, 4]  # pool order kept
    assert len(select(pool, 10)) == len(pool)
    with pytest.raises(ValueError, match="k >= 1"):
        select(pool, 0)


def test_a_rerun_resumes_every_stage(run_dir, capsys):
    before = (run_dir / "artifact" / "weights.npz").read_bytes()
    cwd = os.getcwd()
    os.chdir(run_dir.parent.parent.parent)
    try:
        assert main(["train-estimator", "--model", "lip", *TINY, "--json"]) == 0
    finally:
        os.chdir(cwd)
    card = json.loads(capsys.readouterr().out)
    assert all(v.get("resumed") for v in card["states"].values())
    assert card["labels"]["train"]["states"] == card["states"]["train"]["states"]
    assert (run_dir / "artifact" / "weights.npz").read_bytes() == before  # members reused


def test_a_resumed_states_file_keeps_only_the_chains_asked_for(tmp_path):
    path = tmp_path / "states_train.parquet"
    rows = [{"id": i, "chain": i // 2, "qpos": [0.0], "qvel": [0.0]} for i in range(6)]
    pq.write_table(pa.Table.from_pylist(rows), path)
    assert _keep_chains(path, None) == [0, 0, 1, 1, 2, 2]
    assert _keep_chains(path, [0, 2]) == [0, 0, 2, 2]
    assert pq.read_table(path)["id"].to_pylist() == [0, 1, 4, 5]  # ids kept: they key labels
    with pytest.raises(ValueError, match=r"has no chains \[1\]"):
        _keep_chains(path, [1, 2])


def test_single_and_batched_estimates_agree(run_dir):
    est = Estimator.load(run_dir / "artifact")
    rng = np.random.default_rng(1)
    q, v = rng.normal(0, 0.04, (20, 1)), rng.normal(0, 0.4, (20, 1))
    com = np.stack([q[:, 0], np.full(20, 1.12)], 1)
    cv = np.stack([v[:, 0], np.zeros(20)], 1)
    batch = est.estimate(q, v, com, cv, np.ones(20, int))
    for i in range(20):
        one = est.estimate_one(q[i], v[i], com[i], cv[i], 1)
        assert one["balance_class"] == batch["balance_class"][i]
        for k in ("margin", "d_lo", "d_hi", "p_balanced", "confidence", "s_min", "s_max"):
            assert one[k] == pytest.approx(batch[k][i], rel=1e-4, abs=1e-5), k


def test_artifacts_of_another_hash_or_corrupt_are_refused(run_dir, tmp_path):
    art = tmp_path / "art"
    shutil.copytree(run_dir / "artifact", art)
    card = json.loads((art / "card.json").read_text())
    (art / "card.json").write_text(json.dumps({**card, "model_hash": "0" * 16}))
    with pytest.raises(ValueError, match="model hash 0000000000000000, but lip is now"):
        Estimator.load(art)
    (art / "card.json").write_text(json.dumps(card))
    (art / "weights.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable estimator"):
        Estimator.load(art)
    with pytest.raises(ValueError, match="no estimator at .*not_there"):
        Estimator.load(tmp_path / "not_there")
    with pytest.raises(ValueError, match="no estimator at .*blipm .train one"):
        Estimator.load("blipm")
    with pytest.raises(ValueError, match="unknown model 'nose'"):
        Estimator.load("nose")


def test_the_wrapper_reports_and_can_stop_a_fall(run_dir):
    est = Estimator.load(run_dir / "artifact")
    env = BalanceEstimate(gym.make("LIPStand-v0"), est, terminate_on_falling=True)
    _, info = env.reset(seed=0, options={"push": []})
    assert info["balance_class"] == "balanced" and info["balance_margin"] > 0.1
    push = {"magnitude": 150.0, "direction": 1, "duration": 0.2, "onset": 0.0}
    env.reset(seed=0, options={"push": push})
    for _ in range(100):
        _, _, terminated, _, info = env.step(np.zeros(1))
        if terminated:
            break
    assert terminated and info["termination"].startswith("estimated fall")
    with pytest.raises(ValueError, match="an estimator of lip cannot judge a flat env"):
        BalanceEstimate(gym.make("FlatFootStand-v0"), est)


def test_estimate_command_and_its_errors(run_dir, capsys):
    art = str(run_dir / "artifact")
    assert main(["estimate", "--model", "lip", "--estimator", art, "--state", "0.0;0.1",
                 "--json"]) == 0  # fmt: skip
    state = json.loads(capsys.readouterr().out)["states"][0]
    assert state["balance_class"] == "balanced" and state["s_max"] > 1 > state["s_min"]
    for argv, message in [
        (["--state", "0.0,1.0;0.1"], "qpos of 1"),
        (["--state", "a;b"], "not numbers"),
        (["--state", "0.0;0.1;3"], "contact mode must be one of"),
    ]:
        assert main(["estimate", "--model", "lip", "--estimator", art, *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err
    assert main(["estimate", "--model", "flat", "--estimator", art, "--state", "0;0"]) == 2
    assert "an estimator of lip, not flat" in capsys.readouterr().err
    assert main(["train-estimator", "--model", "lip", "--episodes", "1,1"]) == 2
    assert "3 counts" in capsys.readouterr().err
