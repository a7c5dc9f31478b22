"""Ships ``bobgym_gymnasium.pth`` at the top of site-packages (see bobgym/_registration.py), in
both install modes: ``pip install .`` (into the wheel's build directory) and ``pip install -e .``
(PEP 660: setuptools points the ``install`` command's ``install_lib`` at the editable wheel)."""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

PTH = "bobgym_gymnasium.pth"


class BuildPyWithPth(build_py):
    def run(self):
        super().run()
        if self.editable_mode:
            target = self.get_finalized_command("install").install_lib
        else:
            target = self.build_lib
        self.copy_file(PTH, str(Path(target) / PTH))


setup(cmdclass={"build_py": BuildPyWithPth})
