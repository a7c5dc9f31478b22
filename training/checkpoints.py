"""Checkpoint files of a run directory: ``checkpoints/rl_model_<N>_steps.zip`` and the pickles
saved beside it (``rl_model_<kind>_<N>_steps.pkl``), as stable-baselines3's CheckpointCallback
names them."""

from __future__ import annotations

import re
from pathlib import Path

CHECKPOINT = re.compile(r"rl_model_(\d+)_steps\.zip")


def checkpoints(directory: Path) -> list[tuple[int, Path]]:
    """``(steps, model zip)`` of every checkpoint in ``directory``, oldest first."""
    found = [
        (int(m.group(1)), p)
        for p in Path(directory).glob("rl_model_*_steps.zip")
        if (m := CHECKPOINT.fullmatch(p.name))
    ]
    return sorted(found)


def latest_checkpoint(run_dir: Path) -> tuple[int, Path] | None:
    """``(steps, model zip)`` of the newest checkpoint in ``run_dir/checkpoints``, if any."""
    found = checkpoints(run_dir / "checkpoints")
    return found[-1] if found else None


def checkpoint_file(zip_path: Path, kind: str) -> Path:
    """The ``kind`` pickle (``vecnormalize``, ``replay_buffer``) beside a checkpoint's zip."""
    steps = CHECKPOINT.fullmatch(zip_path.name).group(1)
    return zip_path.with_name(f"rl_model_{kind}_{steps}_steps.pkl")
