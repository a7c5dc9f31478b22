"""Training episodes as push-protocol trials: seeded draws within the fractions, the pulse and
lean of the drawn point, the horizon, exact resets passed through, a tiny PPO run on them."""

import json

import numpy as np
import pytest

from bobgym.labelers.push_boundary import PushBoundary, PushPoint
from bobgym.training.protocol import ProtocolEpisodes, make_protocol_env
from bobgym.training.train import make_env, train

ENV = "FlatFootStand-v0"
# a made-up boundary (J* in N s): the wrapper reads only its points, pulse and lean joint
BOUNDARY = PushBoundary(
    model="flat", duration=0.1, body="trunk", lean_joint="ankle", profile="env",
    points=(PushPoint(-0.02, 0.02, 1, 30.0, "ok"), PushPoint(0.0, 0.0, -1, 18.0, "ok"),
            PushPoint(0.02, -0.02, 1, None, "max_iter"), PushPoint(0.03, -0.03, -1, 0.0, "ok")),
)  # fmt: skip


def trials(seed: int, n: int = 12, **kwargs) -> list[tuple]:
    env = ProtocolEpisodes(make_env(ENV, {}), BOUNDARY, **kwargs)
    out = []
    for i in range(n):
        env.reset(seed=seed if i == 0 else None)
        (pulse,) = env.unwrapped._pulses
        lean = env.unwrapped.data.joint("ankle").qpos[0]
        out.append((env.trial, pulse.magnitude * pulse.duration, pulse.direction, lean))
    return out


def test_trials_are_seeded_draws_of_the_pushed_points_within_the_fractions():
    first = trials(3, fractions=(0.5, 1.2))
    assert first == trials(3, fractions=(0.5, 1.2)) != trials(4, fractions=(0.5, 1.2))
    j_star = {(p.x, p.direction): p.impulse for p in BOUNDARY.points}
    seen = set()
    for trial, impulse, direction, lean in first:
        assert 0.5 <= trial["fraction"] <= 1.2
        assert direction == trial["direction"]
        assert impulse == pytest.approx(trial["fraction"] * j_star[trial["x"], direction])
        assert lean == pytest.approx(trial["lean"], abs=0.02)  # the env's reset noise on top
        seen.add(trial["x"])
    assert seen == {-0.02, 0.0}  # never the points without a push (unsolved, or J* = 0)


def test_the_horizon_truncates_and_exact_resets_pass_through():
    env = ProtocolEpisodes(make_env(ENV, {}), BOUNDARY, fractions=(0.0, 0.0), horizon_s=0.05)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape)
    flags = [env.step(zero)[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]  # 5 control steps of 10 ms
    env.reset(seed=0, options={"push": []})  # an evaluation's exact trial: no horizon
    assert env.trial is None and env.unwrapped._pulses == []
    assert not any(env.step(zero)[3] for _ in range(6))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"fractions": (1.0, 0.5)}, "low <= high"), ({"fractions": 2.0}, "two numbers"),
     ({"horizon_s": 0.0}, "horizon_s must be > 0"),
     ({"horizon_s": float("inf")}, "horizon_s must be > 0 and finite")],
)  # fmt: skip
def test_impossible_options_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ProtocolEpisodes(make_env(ENV, {}), BOUNDARY, **kwargs)


def test_a_boundary_without_a_push_is_refused():
    with pytest.raises(ValueError, match="no point with J"):
        ProtocolEpisodes(make_env(ENV, {}), PushBoundary("flat", 0.1, "trunk", "ankle", "env", ()))


def test_ppo_on_protocol_trials(tmp_path, monkeypatch, capsys):
    """A tiny PPO run whose YAML has a protocol entry trains on the boundary's trials (its
    pulse on the boundary's body) and records the boundary; a protocol entry names its errors,
    and --push without one is refused."""
    import bobgym.evaluation.scoring as scoring
    from bobgym.cli import main

    monkeypatch.setattr(scoring, "load_push", lambda env_id, path=None: BOUNDARY)
    yml = tmp_path / "ppo.yml"
    yml.write_text(f"""{ENV}:
  n_envs: 1
  protocol: {{fractions: [0.2, 0.4], horizon_s: 0.3}}
  normalize: {{norm_obs: true, norm_reward: false}}
  n_steps: 64
  batch_size: 32
  n_epochs: 1
  policy_kwargs: {{net_arch: [16]}}
""")
    record = train(ENV, "ppo", timesteps=128, hyperparams=yml, out=tmp_path / "run",
                   eval_freq=64, save_freq=64, eval_episodes=1, progress=False)  # fmt: skip
    assert record["timesteps"] == 128
    assert json.loads((tmp_path / "run" / "run.json").read_text())["push_boundary"] == {
        "duration_s": 0.1, "body": "trunk"}  # fmt: skip
    lengths = np.load(tmp_path / "run" / "eval" / "evaluations.npz")["ep_lengths"]
    assert lengths.max() <= 30  # the evaluation env's episodes are trials too: 0.3 s at most
    env = make_protocol_env(ENV, {"push_body": "pelvis"}, BOUNDARY, {})
    u = env.unwrapped
    assert u._push_body == u.model.body("trunk").id  # the boundary's body, whatever the YAML says
    capsys.readouterr()  # what the run printed
    for text, message in ((f"{ENV}: {{protocol: {{fractions: [0.5, 0.1]}}}}", "low <= high"),
                          (f"{ENV}: {{protocol: {{horizon: 3}}}}", "takes fractions and"),
                          (f"{ENV}: {{protocol: {{horizon_s: soon}}}}", "must be a number"),
                          (f"{ENV}: {{protocol: {{horizon_s: -1}}}}", "horizon_s must be > 0"),
                          (f"{ENV}: {{n_envs: 1}}", "--push needs hyperparameters")):  # fmt: skip
        yml.write_text(text)
        argv = ["train", "--env", ENV, "--algo", "ppo", "--hyperparams", str(yml), "--out",
                str(tmp_path / "bad"), "--push", str(tmp_path / "p.parquet")]  # fmt: skip
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err
