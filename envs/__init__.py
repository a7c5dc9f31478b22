"""Gymnasium environments of bobgym (registered on ``import bobgym``; see ``_registration``)."""

from bobgym.envs.baseline import StandingController
from bobgym.envs.standing import FlatFootStandEnv, LIPStandEnv, SegmentedFootStandEnv, StandingEnv

__all__ = [
    "FlatFootStandEnv",
    "LIPStandEnv",
    "SegmentedFootStandEnv",
    "StandingController",
    "StandingEnv",
]
