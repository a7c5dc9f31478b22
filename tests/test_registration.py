"""Env registration: ``import bobgym`` registers; an installed bobgym needs not even that."""

import subprocess
import sys
import sysconfig
from pathlib import Path

import gymnasium as gym
import pytest

from bobgym.catalogue import env_ids


def test_import_registers_every_env():
    for env_id in env_ids():
        assert env_id in gym.registry
    assert gym.spec("SegmentedFootStand-v0").entry_point.startswith("bobgym.envs")


def test_module_prefixed_id_works_without_import():
    code = "import gymnasium as gym; print(gym.make('bobgym:FlatFootStand-v0').spec.id)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "FlatFootStand-v0", out.stderr


def test_plain_gym_make_after_install():
    pth = Path(sysconfig.get_paths()["purelib"]) / "bobgym_gymnasium.pth"
    if not pth.exists():
        pytest.skip("editable install: the registration .pth ships only with `pip install .`")
    code = "import gymnasium as gym; print(gym.make('SegmentedFootStand-v0').spec.id)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "SegmentedFootStand-v0", out.stderr
