"""The MuJoCo models: the one source of truth for every physical parameter.

``MODELS`` maps a short model name to its MJCF file in ``models/mjcf``. The XML files are generated
by :mod:`bobgym.models.generate_mjcf` from one description and checked in.
"""

from __future__ import annotations

import hashlib
from functools import cache
from importlib import resources
from pathlib import Path

import mujoco

MODELS: dict[str, str] = {
    "segmented": "segmented_foot_biped.xml",
    "flat": "flat_foot_biped.xml",
    "lip": "footed_lip.xml",
    "blipm": "blipm.xml",
}


def model_path(name: str) -> Path:
    """Path of the MJCF file of model ``name``."""
    if name not in MODELS:
        raise ValueError(f"unknown model {name!r}; known models: {', '.join(sorted(MODELS))}")
    return Path(str(resources.files(__package__).joinpath("mjcf", MODELS[name])))


def load_model(name: str) -> mujoco.MjModel:
    """Compile model ``name`` from its MJCF file."""
    return mujoco.MjModel.from_xml_path(str(model_path(name)))


@cache
def model_hash(name: str) -> str:
    """Short sha256 of the model's MJCF text: tags datasets and agents with the model they used."""
    return hashlib.sha256(model_path(name).read_bytes()).hexdigest()[:16]


def custom_numeric(model: mujoco.MjModel, name: str) -> float:
    """Scalar ``<custom><numeric name=...>`` parameter of a compiled model."""
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if index < 0:
        raise ValueError(f"model has no custom numeric {name!r}")
    return float(model.numeric_data[model.numeric_adr[index]])
