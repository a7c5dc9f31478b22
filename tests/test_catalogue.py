"""The catalogue is the one list of models and envs; everything else agrees with it."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from bobgym import catalogue
from bobgym.models import model_path

ROOT = Path(__file__).resolve().parents[1]  # the checkout these tests belong to


def test_every_mjcf_file_is_catalogued_and_every_env_simulates_its_model():
    on_disk = {p.name for p in (ROOT / "models" / "mjcf").glob("*.xml")}
    assert on_disk == {m.mjcf for m in catalogue.MODELS}
    for spec in catalogue.ENVS:
        env = gym.make(spec.id)
        assert Path(env.unwrapped.fullpath) == model_path(spec.model)
        assert env.spec.max_episode_steps == spec.max_episode_steps
        env.close()


@pytest.mark.parametrize("env_id", catalogue.env_ids())
def test_every_env_has_a_baseline_that_acts(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    action = catalogue.load_baseline(env_id, env)(obs)
    assert env.action_space.contains(np.asarray(action, dtype=env.action_space.dtype))
    env.close()


def test_lookups_name_the_known_entries():
    with pytest.raises(ValueError, match="unknown model 'walker'; known: segmented, flat"):
        catalogue.model("walker")
    with pytest.raises(ValueError, match="unknown env id 'Nope-v0'; known: SegmentedFootStand-v0"):
        catalogue.env("Nope-v0")
    assert catalogue.env("bobgym:LIPStand-v0").model == "lip"
    assert catalogue.model_names(bob=True) == ["segmented", "flat", "lip"]
    assert catalogue.env_ids(scored=True) == [
        "SegmentedFootStand-v0", "FlatFootStand-v0", "LIPStand-v0"
    ]  # fmt: skip
    assert catalogue.env_ids(family=catalogue.BLIPM) == ["BLIPMWalk-v0", "BLIPMStand-v0"]
    assert catalogue.env_ids(baseline=catalogue.REACTIVE) == ["BLIPMWalk-v0", "BLIPMStand-v0"]
    assert catalogue.benchmark_env("flat") == "FlatFootStand-v0"
    with pytest.raises(ValueError, match="no env scored"):
        catalogue.benchmark_env("blipm")


def test_readme_env_table_is_the_catalogue_s():
    assert catalogue.env_table() in (ROOT / "README.md").read_text()
