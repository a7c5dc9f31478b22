"""Ships ``bobgym_gymnasium.pth`` at the top of site-packages (see bobgym/_registration.py)."""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildPyWithPth(build_py):
    def run(self):
        super().run()
        self.copy_file("bobgym_gymnasium.pth", str(Path(self.build_lib) / "bobgym_gymnasium.pth"))


setup(cmdclass={"build_py": BuildPyWithPth})
