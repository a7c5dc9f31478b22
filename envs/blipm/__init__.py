"""The bipedal linear inverted pendulum (bLIPM) in one place: the model and its force laws
(:mod:`.model`), the walking and standing envs (:mod:`.env`) and the paper's reactive balance
controller, the envs' baseline (:mod:`.controller`)."""

from bobgym.envs.blipm.controller import ReactiveBalanceController
from bobgym.envs.blipm.env import BLIPMStandEnv, BLIPMWalkEnv
from bobgym.envs.blipm.model import BLIPMParams, load_blipm_model

__all__ = [
    "BLIPMParams",
    "BLIPMStandEnv",
    "BLIPMWalkEnv",
    "ReactiveBalanceController",
    "load_blipm_model",
]
