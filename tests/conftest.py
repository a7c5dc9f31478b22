"""Test set-up: headless rendering before anything imports MuJoCo; envs registered."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import bobgym  # noqa: E402,F401  (registers the envs)
