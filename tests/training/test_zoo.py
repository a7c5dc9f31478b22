"""rl-zoo3 reads the shipped hyperparameters: the generated files are current and train."""

import pickle
import subprocess
import sys

import pytest
import yaml

from bobgym.training.config import ALGOS, load_hyperparams
from bobgym.training.zoo import ZOO_DIR, main, zoo_text


@pytest.mark.parametrize("algo", ALGOS)
def test_shipped_zoo_files_are_generated_from_ours(algo):
    assert (ZOO_DIR / f"{algo}.yml").read_text() == zoo_text(algo), (
        "stale: run python -m bobgym.training.zoo"
    )


def test_zoo_entries_keep_every_setting_and_evaluate_policy_kwargs():
    from torch import nn  # rl-zoo3 evaluates policy_kwargs with torch.nn as nn

    table = yaml.safe_load((ZOO_DIR / "ppo.yml").read_text())
    entry = table["BLIPMStand-v0"]
    hp = load_hyperparams("ppo", "BLIPMStand-v0")
    assert eval(entry.pop("policy_kwargs"), {"nn": nn}) == hp.policy_kwargs
    assert entry == {k: v for k, v in hp.raw.items() if k != "policy_kwargs"}


def test_check_flags_a_stale_directory(tmp_path, capsys):
    assert main(["--out", str(tmp_path), "--check"]) == 1
    assert main(["--out", str(tmp_path)]) == 0
    assert main(["--out", str(tmp_path), "--check"]) == 0


def test_rl_zoo3_trains_a_bobgym_env(tmp_path):
    """rl-zoo3's own trainer on the shipped file (shortened by its ``-params``); VecNormalize
    gets the entry's gamma there as in ``bobgym train``."""
    pytest.importorskip("rl_zoo3")
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "BLIPMStand-v0",
               "--gym-packages", "bobgym", "-conf", str(ZOO_DIR / "ppo.yml"), "-n", "256",
               "--seed", "0", "-f", str(tmp_path), "--eval-freq", "-1",
               "-params", "n_envs:1", "n_steps:128", "batch_size:64", "n_epochs:1"]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    (run,) = (tmp_path / "ppo").glob("BLIPMStand-v0_*")
    assert (run / "BLIPMStand-v0.zip").exists()
    with open(run / "BLIPMStand-v0" / "vecnormalize.pkl", "rb") as f:
        assert pickle.load(f).gamma == 0.995
