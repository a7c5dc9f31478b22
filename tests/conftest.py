"""Test set-up: headless rendering before anything imports MuJoCo; envs registered."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

import bobgym  # noqa: E402,F401  (registers the envs)


@pytest.fixture(scope="session")
def flat_home_push(tmp_path_factory):
    """The flat foot's push-protocol boundary at the home posture alone, both directions (two
    J* solves, shared by the tests that need a boundary)."""
    from bobgym.labelers.push_boundary import PushConfig, run_push

    out = tmp_path_factory.mktemp("push") / "flat.push.parquet"
    run_push(PushConfig("flat", max_points=1, stop_after=1), out=out)
    return out
