"""The catalogue is the one list of models and envs; everything else agrees with it."""

from pathlib import Path

import gymnasium as gym
import pytest

from bobgym import catalogue
from bobgym.models import MODELS, model_path

ROOT = Path(__file__).resolve().parents[1]  # the checkout these tests belong to


def test_every_model_has_its_mjcf_and_every_env_a_model():
    assert list(MODELS) == catalogue.model_names()
    for name in catalogue.model_names():
        assert model_path(name).is_file()
    for spec in catalogue.ENVS:
        assert catalogue.model(spec.model).name == spec.model
        assert gym.spec(spec.id).entry_point == spec.entry_point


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
