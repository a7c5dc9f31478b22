"""Evaluation against the push-protocol boundary: exact scores of a scripted agent on a
hand-made boundary (and a synthetic BoB), the command line, bad input."""

import json
import math
import zipfile

import numpy as np
import pytest

from bobgym.cli import main
from bobgym.evaluation.scoring import (
    BOB_KEYS,
    SCORE_KEYS,
    Protocol,
    Region,
    closed_range,
    env_factory,
    evaluate,
    load_push,
    load_region,
    trial_rows,
)
from bobgym.labelers.push_boundary import PUSH_SCHEMA, PushBoundary, PushPoint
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


# both extremes known on [-0.105, 0.105]: v in [-0.5, 1.0]
REGION = Region(
    grid=np.array([-0.2, -0.1, 0.0, 0.1, 0.2]),
    x=np.array([-0.105, 0.105]),
    v_min=np.array([-0.5, -0.5]),
    v_max=np.array([1.0, 1.0]),
)
# a hand-made push-protocol boundary of the point mass (1 kg: J N s gives J m/s); the lean is x~
BOUNDARY = PushBoundary(
    "point", 0.1, "mass", "lean", "flat",
    (PushPoint(-0.1, -0.1, 1, 0.8, "ok"), PushPoint(0.0, 0.0, 1, 1.0, "ok"),
     PushPoint(0.1, 0.1, 1, None, "max_iter"), PushPoint(-0.1, -0.1, -1, 0.34, "ok"),
     PushPoint(0.0, 0.0, -1, 0.56, "ok"), PushPoint(0.1, 0.1, -1, 0.0, "ok")),
)  # fmt: skip


def scripted(capacity):
    return lambda env: lambda obs: np.array([capacity])


def asymmetric(env):
    """Brakes up to 0.7 m/s forward and 0.45 m/s backward: J_agent = 0.7 / 0.45 N s anywhere."""
    return lambda obs: np.array([0.7 if obs[1] >= 0 else 0.45])


FINE = Protocol(impulse_tol=0.01)


def run_point(protocol=FINE, **kwargs):
    return evaluate("Point", "scripted", BOUNDARY, PointEnv, asymmetric, protocol, **kwargs)


def test_scripted_agent_scores_exactly():
    result = run_point(region=Region(REGION.grid, REGION.x, np.array([-0.3, -0.3]),
                                     np.array([0.65, 0.65])))  # fmt: skip
    s = result.scores
    assert list(s) == list(SCORE_KEYS)
    # J <= J* (fractions 0.25 .. 1): forward 0.2 0.4 0.6 | 0.72 0.8 and 0.25 0.5 | 0.75 0.9 1.0,
    # backward 0.085 .. 0.34 all and 0.14 0.28 0.42 | 0.504 0.56; no trials at J* = 0 or unsolved
    assert (s["n_trials"], s["n_within"], s["n_beyond"]) == (32, 20, 12)
    assert s["coverage"] == 13 / 20
    # J > 1.05 J*: only backward from x~ = -0.1 at 1.1 and 1.25 J* (0.374, 0.425 <= 0.45)
    assert s["excess"] == 2 / 12 and s["n_excess_trials"] == 2
    assert [(e["x"], e["direction"], e["J_star_Ns"]) for e in s["excess_trials"]] == [
        (-0.1, -1, 0.34), (-0.1, -1, 0.34)]  # fmt: skip
    assert [e["J_Ns"] for e in s["excess_trials"]] == pytest.approx([0.374, 0.425])
    assert (s["n_points"], s["n_points_unsolved"]) == (6, 1)
    points = {(p["x"], p["direction"]): p for p in s["points"]}
    assert set(points) == {(-0.1, 1), (0.0, 1), (-0.1, -1), (0.0, -1), (0.1, -1)}
    for (x, d), p in points.items():
        expected = 0.7 if d > 0 else 0.45
        assert expected - 0.01 <= p["J_agent_Ns"] <= expected, (x, d)
        assert p["capped"] is False
        ratio = p["J_agent_Ns"] / p["J_star_Ns"] if p["J_star_Ns"] else None
        assert p["efficiency"] == ratio
    assert points[(0.1, -1)]["efficiency"] is None  # J* = 0: searched on 0.56 x fractions
    assert s["median_efficiency_forward"] == pytest.approx((0.7 / 0.8 + 0.7 / 1.0) / 2, abs=0.015)
    assert s["median_efficiency_backward"] == pytest.approx((0.45 / 0.34 + 0.45 / 0.56) / 2,
                                                            abs=0.025)  # fmt: skip
    assert s["max_impulse_forward_Ns"] == points[(0.0, 1)]["J_agent_Ns"]  # home: lean 0
    assert s["max_impulse_backward_Ns"] == points[(0.0, -1)]["J_agent_Ns"]
    # BoB v in [-0.3, 0.65]: inside 0.2 0.4 0.6, 0.25 0.5, 0.085 0.17 0.255, 0.14 0.28 (recovered);
    # outside 22, recovered backward 0.306 0.34 0.374 0.425 from -0.1 and 0.42 from 0
    assert (s["n_bob_inside"], s["n_bob_outside"], s["n_bob_unlabeled"]) == (10, 22, 0)
    assert (s["bob_coverage"], s["bob_excess"]) == (1.0, 5 / 22)
    assert len(result.outcomes) == 32 and result.runs > 32
    rows = trial_rows(result.outcomes)
    assert [r["ratio"] for r in rows[:8]] == pytest.approx(Protocol().fractions)
    assert rows[0]["bob_inside"] is None


def test_capped_search_and_no_bob():
    """A stronger agent survives the whole grid (1.5 J*) at every point: J_agent is the top."""
    result = evaluate("Point", "strong", BOUNDARY, PointEnv, scripted(2.0), FINE)
    s = result.scores
    assert s["coverage"] == 1.0 and s["excess"] == 1.0 and s["n_excess_trials"] == 12
    assert all(p["capped"] for p in s["points"])
    assert [p["J_agent_Ns"] for p in s["points"]] == pytest.approx([1.2, 1.5, 0.51, 0.84, 0.84])
    assert s["median_efficiency_forward"] == pytest.approx(1.5)
    assert all(s[k] is None for k in BOB_KEYS)
    assert result.runs == 32 + 8  # the searches reuse the trials; J* = 0 scans its own grid


class CrouchEnv(PointEnv):
    """The point mass, but after the pulse it pauses still in a crouch (COM at 0.9 of its
    height) for 0.6 s, twice the rest rule's 0.3 s; then it stands up if ``rises``."""

    rises = True

    def _info(self, termination):
        info = super()._info(termination)
        pulse = round(self.push["duration"] / self.dt) if self.push else 0
        crouched = pulse < self.k <= pulse + 60 or (self.k > pulse and not self.rises)
        info["com"] = np.array([self.x, 0.9 if crouched else 1.0])
        return info


class StaysCrouched(CrouchEnv):
    rises = False


@pytest.mark.parametrize(
    ("env", "recovered", "seconds"), [(CrouchEnv, True, 0.1 + 0.61), (StaysCrouched, False, 5.1)]
)
def test_a_pause_in_a_crouch_does_not_end_the_trial(env, recovered, seconds):
    """Only upright rest, a termination or the horizon ends a trial: one that settles in a
    crouch and then stands up is recovered; one that never stands up runs to the horizon."""
    result = evaluate("Point", "strong", BOUNDARY, env, scripted(2.0), FINE)
    assert len(result.outcomes) == 32
    for o in result.outcomes:
        assert (o.recovered, o.termination) == (recovered, None)
        assert o.seconds == pytest.approx(seconds)


def test_protocol_duration_must_be_the_boundary_s():
    assert run_point(Protocol(duration=0.1)).scores["n_trials"] == 32
    with pytest.raises(ValueError, match="duration 0.2 s is not the boundary's 0.1 s"):
        run_point(Protocol(duration=0.2))
    with pytest.raises(ValueError, match="one above over"):
        Protocol(fractions=(0.5, 1.0))
    with pytest.raises(ValueError, match="ascending"):
        Protocol(fractions=(1.0, 0.5, 1.5))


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


def write_push(path, model, body, joint, points):
    """A push-protocol dataset of ``(x, lean, direction, J* or None)`` points."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from bobgym.labelers import dataset as ds
    from bobgym.models import model_hash

    rows = [
        {"model": model, "x": x, "y": 1.12, "direction": "max" if d > 0 else "min", "value": j,
         "lean": lean, "lean_joint": joint, "pulse_duration": 0.1, "pulse_body": body,
         "profile": "flat", "torque_model": "constant",
         "status": "max_iter" if j is None else "ok", "solve_s": 1.0, "iterations": 10,
         "violation": 0.0, "worst_constraint": "", "n_intervals": 40,
         "horizon": 3.0, "mesh_power": 2.0, "model_hash": model_hash(model),
         "version": ds.package_version()}
        for x, lean, d, j in points
    ]  # fmt: skip
    pq.write_table(pa.Table.from_pylist(rows, schema=PUSH_SCHEMA), path)
    return path


def test_push_dataset_loads_for_its_env(tmp_path):
    path = write_push(tmp_path / "flat.push.parquet", "flat", "trunk", "ankle",
                      [(0.0, 0.0, 1, 5.0), (0.0, 0.0, -1, None)])  # fmt: skip
    boundary = load_push("FlatFootStand-v0", path)
    assert (boundary.duration, boundary.body, boundary.lean_joint) == (0.1, "trunk", "ankle")
    assert [(p.direction, p.impulse, p.status) for p in boundary.points] == [
        (1, 5.0, "ok"), (-1, None, "max_iter")]  # fmt: skip
    with pytest.raises(ValueError, match="do not match model"):
        load_push("SegmentedFootStand-v0", path)


def test_thinned_keeps_every_nth_point_from_home(tmp_path):
    from bobgym.labelers.push_boundary import thinned

    points = [(0.02 * i, -0.02 * i, d, 5.0) for d in (1, -1) for i in range(-3, 4)]
    boundary = load_push("FlatFootStand-v0", write_push(tmp_path / "f.parquet", "flat", "trunk",
                                                       "ankle", points))  # fmt: skip
    assert thinned(boundary, 1) == boundary
    kept = thinned(boundary, 3).points
    assert sorted({round(p.lean, 2) for p in kept}) == [-0.06, 0.0, 0.06]
    assert len(kept) == 6 and {p.direction for p in kept} == {1, -1}
    with pytest.raises(ValueError, match="every must be >= 1"):
        thinned(boundary, 0)


def test_baseline_on_the_lip_from_the_command_line(tmp_path, monkeypatch, capsys):
    """The whole command on a one-point LIP boundary; no BoB in the working directory."""
    push = write_push(tmp_path / "lip.push.parquet", "lip", "com", "lip_x",
                      [(0.0, 0.0, 1, 8.0), (0.0, 0.0, -1, 6.0)])  # fmt: skip
    monkeypatch.chdir(tmp_path)
    args = ["evaluate", "--env", "LIPStand-v0", "--agent", "baseline", "--push", str(push),
            "--trials", "trials.jsonl", "--every", "2", "--json"]  # fmt: skip
    assert main(args) == 0
    s = json.loads(capsys.readouterr().out)
    assert list(s) == list(SCORE_KEYS)
    assert (s["n_trials"], s["n_points"], s["n_points_unsolved"]) == (16, 2, 0)
    assert s["max_impulse_forward_Ns"] > 0 and s["bob_coverage"] is None
    rows = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert len(rows) == 16 and all(math.isfinite(r["xdot"]) for r in rows)
    assert [r["ratio"] for r in rows[:8]] == pytest.approx(Protocol().fractions)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--env", "BLIPMWalk-v0", "--agent", "baseline"], "no Boundary of Balance"),
        (["--env", "FlatFootStand-v0", "--agent", "baseline", "--push", "nowhere.push.parquet"],
         "no push-protocol boundary at nowhere.push.parquet: compute it with `bobgym bob "
         "--model flat --protocol push --out nowhere.push.parquet`"),
        (["--env", "FlatFootStand-v0", "--agent", "baseline", "--push", "PUSH", "--bob",
          "nowhere.parquet"], "no BoB dataset at nowhere.parquet"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_exit_2(args, message, capsys, tmp_path):
    push = write_push(tmp_path / "flat.push.parquet", "flat", "trunk", "ankle",
                      [(0.0, 0.0, 1, 5.0)])  # fmt: skip
    args = [str(push) if a == "PUSH" else a for a in args]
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


def test_shipped_names_resolve_to_their_folders():
    """``ppo`` is its own folder where a better agent is ``pretrained``, else the same agent."""
    from bobgym.training.agents import PRETRAINED_DIR, pretrained_dir

    flat, seg = "FlatFootStand-v0", "SegmentedFootStand-v0"
    assert pretrained_dir(flat) == PRETRAINED_DIR / flat
    assert pretrained_dir(flat, "ppo") == PRETRAINED_DIR / flat / "ppo"
    assert pretrained_dir(seg, "ppo") == pretrained_dir(seg) == PRETRAINED_DIR / seg
    with pytest.raises(ValueError, match="no ppo agent is shipped for LIPStand-v0"):
        load_agent("ppo", "LIPStand-v0", None)


@pytest.mark.parametrize("env_id", ["SegmentedFootStand-v0", "FlatFootStand-v0"])
def test_ppo_agent_loads(env_id):
    """The shipped PPO agent loads (it is what the estimator's rollouts use)."""
    import gymnasium as gym

    env = gym.make(f"bobgym:{env_id}")
    assert load_agent("ppo", env_id, env.unwrapped).normalization is not None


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


def test_pretrained_flat_agent_beats_the_baseline_and_ppo_at_home(tmp_path):
    """The shipped flat agent's model card, at the home posture: it loads, and it beats the
    baseline and the PPO agent in coverage and in efficiency both ways (the card: 60 % and
    0.82 / 0.88, against 30 %, 0.41 / 0.60 and 40 %, 0.28 / 0.75)."""
    from bobgym.training.agents import AgentSpec

    # the home points of `bobgym bob --model flat --protocol push` (J* in N s, docs/training.md)
    path = write_push(tmp_path / "flat.push.parquet", "flat", "trunk", "ankle",
                      [(0.001158, 0.0, 1, 33.174922895098334),
                       (0.001158, 0.0, -1, 18.385469130498688)])  # fmt: skip
    boundary = load_push("FlatFootStand-v0", path)
    make_env = env_factory("FlatFootStand-v0", boundary)
    scores = {
        name: evaluate("FlatFootStand-v0", name, boundary, make_env,
                       AgentSpec(name, "FlatFootStand-v0")).scores
        for name in ("pretrained", "baseline", "ppo")
    }  # fmt: skip
    mine = scores.pop("pretrained")
    assert mine["excess"] == 0.0
    for other, theirs in scores.items():
        for key in ("coverage", "median_efficiency_forward", "median_efficiency_backward"):
            assert mine[key] > theirs[key], (other, key)
