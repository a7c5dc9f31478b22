"""Register bobgym's environments with Gymnasium.

Gymnasium >= 1.0 dropped its plugin entry points, so ``gym.make("SegmentedFootStand-v0")`` without
``import bobgym`` needs help: the installed ``bobgym_gymnasium.pth`` imports this (light) module at
interpreter start, and it registers the environments right after ``gymnasium.envs`` loads. Nothing
heavy (MuJoCo, the env classes) is imported until an env is made. ``gym.make("bobgym:<id>")`` and
``import bobgym`` work as well.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys

from bobgym.catalogue import ENVS


def register_envs() -> None:
    """Register every env of :mod:`bobgym.catalogue` that Gymnasium does not know yet."""
    from gymnasium.envs.registration import register, registry

    for spec in ENVS:
        if spec.id not in registry:
            register(
                id=spec.id, entry_point=spec.entry_point, max_episode_steps=spec.max_episode_steps
            )


class _RegisterAfterGymnasiumEnvs(importlib.abc.MetaPathFinder):
    """Meta-path finder that wraps the loading of ``gymnasium.envs`` to register ours after it."""

    def find_spec(self, fullname, path, target=None):  # noqa: D102 - importlib protocol
        if fullname != "gymnasium.envs":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_then_register(module):
            exec_module(module)
            register_envs()

        spec.loader.exec_module = exec_then_register
        return spec


def install_gymnasium_hook() -> None:
    """Register now if Gymnasium is loaded, else as soon as it is."""
    if "gymnasium.envs.registration" in sys.modules:
        register_envs()
    elif not any(isinstance(f, _RegisterAfterGymnasiumEnvs) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterAfterGymnasiumEnvs())
