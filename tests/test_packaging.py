"""The install ships every package of the source tree."""

from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")
ROOT = Path(__file__).resolve().parents[1]  # the checkout these tests belong to


def test_every_package_directory_is_installed():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    skip = {"tests", "benchmarks", "build", "docs", "site-packages"}

    def ours(parts: tuple[str, ...]) -> bool:  # not a hidden directory (.git, a .venv) or a venv
        return not skip & set(parts) and not any(p.startswith(".") for p in parts)

    found = {
        ".".join(("bobgym", *init.parent.relative_to(ROOT).parts)).rstrip(".")
        for init in ROOT.rglob("__init__.py")
        if ours(init.relative_to(ROOT).parts)
    }
    assert found == listed
