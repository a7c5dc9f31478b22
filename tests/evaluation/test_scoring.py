"""Evaluation against the BoB: exact scores of a scripted agent on a synthetic BoB, bad input."""

import json
import math
import zipfile
from functools import partial

import numpy as np
import pytest

from bobgym.cli import main
from bobgym.evaluation.scoring import (
    Protocol,
    Region,
    closed_range,
    evaluate,
    load_region,
    solve_lean,
)
from bobgym.training.agents import load_agent
from bobgym.training.train import make_env


class PointEnv:
    """A point mass that holds still after the pulse if the agent's action[0] (its braking
    capacity, m/s) is at least the speed the pulse gave it, and falls otherwise."""

    dt = 0.01
    mass = 1.0

    @property
    def unwrapped(self):
        return self

    def reset(self, seed=None, options=None):
        self.x = options.get("joints", {}).get("lean", 0.0)
        self.v, self.k, self.push = 0.0, 0, options.get("push")
        return self._obs(), self._info(None)

    def step(self, action):
        self.k += 1
        pulse = round(self.push["duration"] / self.dt) if self.push else 0
        termination = None
        if self.k <= pulse:
            self.v += self.push["direction"] * self.push["magnitude"] / self.mass * self.dt
        elif abs(self.v) <= action[0]:
            self.v = 0.0
        else:
            termination = "fall"
        return self._obs(), 0.0, termination is not None, False, self._info(termination)

    def _obs(self):
        return np.array([self.x, self.v])

    def _info(self, termination):
        return {"com": np.array([self.x, 1.0]), "com_vel": np.array([self.v, 0.0]),
                "termination": termination}  # fmt: skip

    def close(self):
        pass


# both extremes known on [-0.105, 0.105]: v in [-0.5, 1.0]; postures at five x~
REGION = Region(
    grid=np.array([-0.2, -0.1, 0.0, 0.1, 0.2]),
    x=np.array([-0.105, 0.105]),
    v_min=np.array([-0.5, -0.5]),
    v_max=np.array([1.0, 1.0]),
)


def scripted(capacity):
    return lambda env: lambda obs: np.array([capacity])


def test_scripted_agent_scores_exactly():
    protocol = Protocol(n_magnitudes=4, impulse_tol=0.01)
    result = evaluate("Point", "scripted", REGION, PointEnv, scripted(0.7),
                      ("lean", (-0.5, 0.5)), protocol)  # fmt: skip
    s = result.scores
    # velocities: forward 0.325, 0.65, 0.975, 1.3; backward -0.1625, -0.325, -0.4875, -0.65
    # inside: 3 postures x (3 forward + 3 backward) = 18; outside: 3 x 2 + 2 postures x 8 = 22
    assert (s["n_inside"], s["n_outside"]) == (18, 22)
    assert s["coverage"] == 15 / 18  # |v| <= 0.7: 2 forward + 3 backward per inside posture
    assert s["excess"] == 15 / 22  # -0.65 at 3 postures, 6 of 8 at the 2 outer postures
    assert 0.69 <= s["max_impulse_forward_Ns"] <= 0.7  # the capacity: 0.7 m/s x 1 kg
    assert s["max_impulse_backward_Ns"] == pytest.approx(0.65)  # every grid push survived
    assert list(s) == ["env", "agent", "coverage", "excess", "n_inside", "n_outside", "n_unlabeled",
                       "max_impulse_forward_Ns", "max_impulse_backward_Ns"]  # fmt: skip
    assert s["n_unlabeled"] == 0
    assert result.skipped == []


def test_region_labels_and_margin():
    assert REGION.label(0.0, 0.4) == (True, pytest.approx(0.6))
    assert REGION.label(0.0, -0.6) == (False, pytest.approx(-0.1))
    assert REGION.label(0.15, 0.0) == (False, None)


def test_where_the_labeler_failed_states_are_unlabelled_not_outside():
    """v_min failed beyond x = 0.1 (its sweep stopped on failures), v_max is known up to 0.2 and
    x = 0.3 was proved infeasible: a solver failure is never a label."""
    region = Region(
        grid=np.array([-0.1, 0.0, 0.1, 0.2, 0.3]),
        x=np.array([-0.1, 0.0, 0.1]),
        v_min=np.array([-0.5, -0.5, -0.5]),
        v_max=np.array([1.0, 1.0, 1.0]),
        closed=(-0.1, 0.3),
        lower=(np.array([-0.1, 0.0, 0.1]), np.array([-0.5, -0.5, -0.5])),
        upper=(np.array([-0.1, 0.0, 0.1, 0.2]), np.array([1.0, 1.0, 1.0, 0.6])),
    )
    assert region.label(0.15, 0.0) == (None, None)  # below v_max, v_min unknown
    assert region.label(0.2, 0.7) == (False, pytest.approx(-0.1))  # above the known v_max
    assert region.label(0.25, 0.0) == (None, None)  # neither extreme known, not yet closed
    assert region.label(0.35, 0.0) == (False, None)  # beyond the proved x-extent


def test_closed_range_comes_from_infeasible_rows_only():
    rows = [{"x": x, "status": s} for x, s in
            [(-0.2, "infeasible"), (-0.1, "max_iter"), (0.0, "ok"), (0.1, "ok"),
             (0.2, "failed_check"), (0.3, "failed_check")]]  # fmt: skip
    assert closed_range(rows) == (-0.2, np.inf)


def test_solve_lean_reports_unreachable_positions():
    assert solve_lean(lambda a: 2 * a, 0.3, (-0.5, 0.5)) == pytest.approx(0.15, abs=1e-5)
    assert solve_lean(lambda a: 2 * a, 3.0, (-0.5, 0.5)) is None


def test_baseline_on_the_lip_runs_the_protocol():
    env_factory = partial(make_env, "LIPStand-v0", {"random_pushes": False, "reset_noise_scale": 0})
    region = Region(np.array([0.0]), np.array([-0.1, 0.1]),
                    np.array([-0.4, -0.4]), np.array([0.4, 0.4]))  # fmt: skip
    agent = partial(load_agent, "baseline", "LIPStand-v0")
    result = evaluate("LIPStand-v0", "baseline", region, env_factory, agent,
                      ("lip_x", (-0.5, 0.5)), Protocol(n_magnitudes=2, horizon=2.0))  # fmt: skip
    assert len(result.outcomes) == 4
    assert result.scores["max_impulse_forward_Ns"] > 0
    assert all(math.isfinite(o.xdot) for o in result.outcomes)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--env", "BLIPMWalk-v0", "--agent", "baseline"], "no Boundary of Balance"),
        (["--env", "FlatFootStand-v0", "--agent", "baseline", "--bob", "nowhere.parquet"],
         "no BoB dataset at nowhere.parquet"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_exit_2(args, message, capsys):
    assert main(["evaluate", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_unknown_agent_path_and_corrupt_zip(tmp_path):
    env = make_env("FlatFootStand-v0", {})
    with pytest.raises(ValueError, match="no such file or directory"):
        load_agent(str(tmp_path / "missing.zip"), "FlatFootStand-v0", env)
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a stable-baselines3 model zip"):
        load_agent(str(bad), "FlatFootStand-v0", env)
    with zipfile.ZipFile(bad, "w") as archive:  # a zip, but its data is not SB3's
        archive.writestr("data", json.dumps({"policy_class": {}}))
    with pytest.raises(ValueError, match="cannot load the PPO model"):
        load_agent(str(bad), "FlatFootStand-v0", env)


def test_dataset_of_another_model_is_refused(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from bobgym.labelers import dataset as ds
    from bobgym.models import model_hash

    rows = [
        {"model": "flat", "x": x, "y": 1.12, "direction": d, "value": v, "status": "ok",
         "solve_s": 1.0, "iterations": 10, "violation": 0.1, "worst_constraint": "cop",
         "n_intervals": 40, "horizon": 3.0, "mesh_power": 2.0, "model_hash": model_hash("flat"),
         "version": ds.package_version()}
        for x in (-0.1, -0.05, 0.0, 0.05, 0.1)
        for d, v in (("max", 0.5 - 2.5 * x), ("min", -0.5 - 2.5 * x))
    ]  # fmt: skip
    path = tmp_path / "flat.parquet"
    pq.write_table(pa.Table.from_pylist(rows, schema=ds.ROW_SCHEMA), path)
    assert load_region("FlatFootStand-v0", path).x.size == 5
    with pytest.raises(ValueError, match="do not match model"):
        load_region("SegmentedFootStand-v0", path)


@pytest.mark.parametrize("env_id", ["SegmentedFootStand-v0", "FlatFootStand-v0"])
def test_pretrained_agent_loads_and_stands(env_id):
    """The shipped agent loads (model hash checked) and keeps a quiet stance for 2 s."""
    import gymnasium as gym

    env = gym.make(f"bobgym:{env_id}", random_pushes=False)  # quiet: no training pushes
    agent = load_agent("pretrained", env_id, env.unwrapped)
    obs, _ = env.reset(seed=0)
    for _ in range(200):
        action = agent(obs)
        assert env.action_space.contains(np.asarray(action, dtype=np.float32))
        obs, _, terminated, truncated, info = env.step(action)
        assert not terminated, info["termination"]
    env.close()
