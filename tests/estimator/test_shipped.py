"""Every shipped estimator: it loads (its model hash is the model's), its card's metrics are what
its held-out samples give, and it beats the simple peers where the issue asks it to."""

from __future__ import annotations

import json

import pytest

from bobgym import catalogue
from bobgym.estimator import Estimator, artifact_dir
from bobgym.training.estimator_run import evaluate_artifact, read_heldout

SHIPPED = [m for m in catalogue.model_names(bob=True) if (artifact_dir(m) / "card.json").exists()]


def test_the_standing_models_ship_an_estimator():
    assert {"lip", "flat"} <= set(SHIPPED)


def _assert_close(got, want, where="metrics"):
    """Equal structure, counts and names; floats to float32 precision (the estimator runs in
    float32, and the BLAS's blocking, which differs between CPUs, changes the last bits)."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and got.keys() == want.keys(), where
        for k in want:
            _assert_close(got[k], want[k], f"{where}.{k}")
    elif isinstance(want, float) and isinstance(got, float):
        assert got == pytest.approx(want, rel=1e-4, abs=1e-6), where
    else:
        assert got == want, where


@pytest.mark.parametrize("model", SHIPPED)
def test_shipped_card_is_reproducible(model):
    est = Estimator.load(model)
    card = json.loads((artifact_dir(model) / "card.json").read_text())
    again = evaluate_artifact(est, read_heldout(artifact_dir(model) / "heldout.parquet"))
    _assert_close(json.loads(json.dumps(again)), card["metrics"])
    assert est.card["command"].startswith(f"bobgym train-estimator --model {model} ")


@pytest.mark.parametrize("model", SHIPPED)
def test_shipped_estimator_is_safer_and_more_accurate_near_the_boundary_than_its_peers(model):
    """On every held-out sample set, the unsafe rate is no worse and the accuracy near the
    boundary no lower than the XCoM rule's and the BoB lookup's (to 1 %: the LIP's peers are
    exact, its estimator within a hair of them)."""
    card = json.loads((artifact_dir(model) / "card.json").read_text())
    for split in ("test_all", "shift_all"):
        m = card["metrics"][split]
        for peer in ("xcom", "bob"):
            assert m["estimator"]["unsafe_rate"] <= m[peer]["unsafe_rate"] + 0.01, (split, peer)
            assert m["estimator"]["accuracy_near"] >= m[peer]["accuracy_near"] - 0.01, (
                split, peer)  # fmt: skip


@pytest.mark.slow
def test_the_shipped_lip_estimator_is_reproduced_from_scratch(tmp_path, monkeypatch):
    """The shipped LIP card's command, from nothing, gives its metrics again (8 min here)."""
    from bobgym.cli import main

    card = json.loads((artifact_dir("lip") / "card.json").read_text())
    argv = card["command"].split()[1:]
    work, out = argv.index("--work") + 1, argv.index("--out") + 1
    argv[work], argv[out] = str(tmp_path / "work"), str(tmp_path / "art")
    monkeypatch.chdir(tmp_path)
    assert main(argv + ["--json"]) == 0
    again = json.loads((tmp_path / "art" / "card.json").read_text())["metrics"]
    for split, by_predictor in card["metrics"].items():
        for name, m in by_predictor.items():
            for k, v in m.items():
                assert again[split][name][k] == pytest.approx(v, abs=2e-3), (split, name, k)
