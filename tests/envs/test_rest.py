"""The upright-rest rule shared by evaluation and replay."""

import numpy as np

from bobgym.envs.rest import RestRule, RestTracker


def test_settles_after_the_duration_and_needs_height() -> None:
    rule = RestRule(speed=0.02, duration=0.3, height=0.95)
    tr = RestTracker(rule, dt=0.01, z0=1.0)
    still, moving = np.array([0.0, 0.01]), np.array([0.05, 0.0])
    assert not tr.update([0.0, 1.0], moving)
    flags = [tr.update([0.0, 1.0], still) for _ in range(30)]
    assert flags[:29] == [False] * 29 and flags[29] and tr.at_rest
    assert not tr.update([0.0, 1.0], moving) and not tr.settled  # a move restarts the count
    slumped = RestTracker(rule, dt=0.01, z0=1.0)
    for _ in range(30):
        slumped.update([0.0, 0.9], still)
    assert slumped.settled and not slumped.at_rest  # still, but not upright
