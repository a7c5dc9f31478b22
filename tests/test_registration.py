"""Env registration: ``import bobgym`` registers; an installed bobgym needs not even that."""

import shutil
import subprocess
import sys
import sysconfig
import zipfile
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
    assert pth.read_text().strip() == "import bobgym", "the install did not ship the .pth"
    code = "import gymnasium as gym; print(gym.make('SegmentedFootStand-v0').spec.id)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "SegmentedFootStand-v0", out.stderr


def _not_built_from(directory: str, names: list[str]) -> list[str]:
    """What a build does not read: version control, outputs, and virtual environments (one in
    the checkout, as a CI venv made there, is gigabytes: two copies of one filled /tmp)."""
    skip = {".git", "runs", "build", "out"}
    return [n for n in names if n in skip or (Path(directory, n) / "pyvenv.cfg").exists()]


@pytest.mark.parametrize("hook", ["build_wheel", "build_editable"])
def test_both_install_modes_ship_the_pth(hook, tmp_path):
    """``pip install .`` and ``pip install -e .`` (how contributors work) both register the ids:
    the wheel that setuptools' PEP 517/660 hook builds has ``bobgym_gymnasium.pth`` at its
    top level, where pip puts it into site-packages."""
    root = Path(__file__).resolve().parents[1]  # the checkout these tests belong to
    source = tmp_path / "src"  # a copy, so the build leaves nothing in the checkout
    shutil.copytree(root, source, ignore=_not_built_from)
    code = f"import sys; from setuptools import build_meta; print(build_meta.{hook}(sys.argv[1]))"
    out = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path)],
        cwd=source, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    wheel = tmp_path / out.stdout.strip().splitlines()[-1]
    with zipfile.ZipFile(wheel) as zf:
        assert zf.read("bobgym_gymnasium.pth").decode().strip() == "import bobgym"
