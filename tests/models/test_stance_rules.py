"""One stance rule for the env and the labeler: the same verdict on hand-made states of every
contact mode (bobgym.models.stance)."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from bobgym.labelers.state import StateLabeler
from bobgym.models.stance import ENV, PAPER, PROFILES, profile

PRELOAD = 1e-5  # m: the rigid pose sits exactly on the ground; MuJoCo needs a touch


@pytest.fixture(scope="module")
def pair():
    env = gym.make("bobgym:SegmentedFootStand-v0", random_pushes=False, reset_noise_scale=0.0)
    return env.unwrapped, StateLabeler("segmented", "env")


def _pose(lab: StateLabeler, theta1: float, toe: float, lift_to_tip: bool = False) -> np.ndarray:
    """qpos of the rigid stance pose (theta1, toe joint; other joints 0), lowered by PRELOAD; with
    ``lift_to_tip`` raised until the toe tip alone touches (a pose off the stance law)."""
    st = lab.base.stance
    r = np.zeros(st.nr)
    r[lab.base.index("theta1")], r[lab.base.index("toe")] = theta1, toe
    qpos = st.full(r, np.zeros(st.nr))[0]
    m, d = lab.mjmodel, mujoco.MjData(lab.mjmodel)
    z = int(m.joint("footz").qposadr[0])
    if lift_to_tip:
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        qpos[z] -= d.site("toe_tip").xpos[2]
    qpos[z] -= PRELOAD
    return qpos


CASES = [  # (theta1, toe joint, lift to the toe tip, mode)
    (0.0, 0.0, False, 1),
    (-0.3, 0.3, False, 2),  # heel off, toe flat
    (0.2, 0.2, False, 4),  # on the heel, toe in line
    (0.0, 0.4, False, 5),  # foot flat, toe up
    (-0.3, 0.5, False, 7),  # on the ball, toe up
    (-0.3, 0.2, True, 3),  # on the toe tip alone
    (0.2, -0.06, False, 8),  # toe bent below a nose-up foot (beyond the toe's range)
]


@pytest.mark.parametrize(("theta1", "toe", "lift", "mode"), CASES)
def test_env_and_labeler_give_the_same_verdict(pair, theta1, toe, lift, mode):
    env, lab = pair
    qpos = _pose(lab, theta1, toe, lift)
    env.reset(seed=0)
    env.data.qpos[:], env.data.qvel[:] = qpos, 0.0
    mujoco.mj_forward(env.model, env.data)
    state = env.measure()
    assert state["mode"] == mode
    verdict = lab.verdict(qpos)
    assert env.termination(state) == verdict
    if mode in ENV.modes:
        assert verdict is None
    else:
        assert verdict.startswith(f"stance change: contact mode {mode} not in")


def test_a_lifted_foot_ends_the_stance_in_both(pair):
    env, lab = pair
    qpos = _pose(lab, 0.0, 0.0)
    qpos[env.model.joint("footz").qposadr[0]] += 0.01
    env.reset(seed=0)
    env.data.qpos[:] = qpos
    mujoco.mj_forward(env.model, env.data)
    assert env.termination(env.measure()) == "stance change: the foot lost ground contact"
    with pytest.raises(ValueError, match="outside the stance: the foot is 10.0 mm"):
        lab.stance_state(qpos, np.zeros(env.model.nv))


def test_profiles():
    assert set(PROFILES) == {"env", "paper"} and profile("paper") is PAPER
    assert ENV.foot_flat[1] < PAPER.foot_flat[1]  # no heel-pad roll in the env
    assert ENV.mode(0.03, 0.03) == 4 and PAPER.mode(0.03, 0.03) == 5  # rocked vs heel pad
    assert ENV.mode(-0.3, -0.05, touching=(False, True, True)) == 2  # two points: toe flat
    assert ENV.verdict(1, 0.0, 0.0, 0.8).endswith("lost ground contact")
    assert ENV.verdict(1, 1.0, 0.9, 0.8).endswith("the foot slides)")
    assert ENV.verdict(1, 1.0, 0.0, 0.8, slip=0.03).startswith("stance change: the foot slid")
    with pytest.raises(ValueError, match="unknown contact profile 'soft'"):
        profile("soft")
