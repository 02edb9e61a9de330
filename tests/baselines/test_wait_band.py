"""The no-wait band on the wait action (issue 18 item 7): the map, its errors, the training
config, and a trained SAC model played as it was trained."""

from __future__ import annotations

import re

import gymnasium
import numpy as np
import pytest
from test_train_smoke import _config, _run, _train

import gtp_env  # noqa: F401  (registers the ids)
from agents.sb3_agent import SB3Agent
from agents.wait_band import apply_band, check_band
from baselines.train_args import TrainArgs
from baselines.wrappers import NoWaitBandVecEnv
from gtp_env.model.strategy import TAU, action_to_strategy, agent_bounds

ONESHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"


def test_the_band_is_the_no_wait_face_and_the_rest_covers_every_wait():
    band = 0.25  # the wait actions -1 .. -0.5 do not stop
    waits = np.array([-1.0, -0.9, -0.5, -0.25, 0.25, 1.0, 3.0])
    actions = np.zeros((len(waits), 6), dtype=np.float32)
    actions[:, TAU] = waits
    actions[:, 0] = 0.3  # the other dimensions are played as they are
    played = apply_band(actions, band)
    np.testing.assert_allclose(played[:, TAU], [-1.0, -1.0, -1.0, -2 / 3, 0.0, 1.0, 1.0])
    np.testing.assert_array_equal(played[:, 0], np.float32(0.3))
    # played as strategies: no wait in the band, the longest wait at the top
    env = gymnasium.make(ONESHOT)
    env.reset(seed=0)
    low, high = agent_bounds(env.unwrapped.scene.config, "ego")
    tau = action_to_strategy(played, low, high)[:, TAU]
    assert np.all(tau[:3] == 0.0) and np.all(tau[3:] > 0.0) and tau[-1] == high[TAU]


def test_a_wait_the_squashed_policy_can_give_still_stops_without_the_band():
    """SAC's actions lie inside (-1, 1): without a band the closest to -1 still waits."""
    env = gymnasium.make(ONESHOT)
    env.reset(seed=0)
    low, high = agent_bounds(env.unwrapped.scene.config, "ego")
    nearest = np.full(6, np.nextafter(np.float32(-1.0), np.float32(0.0)), dtype=np.float32)
    assert action_to_strategy(nearest, low, high)[TAU] > 0.0
    assert action_to_strategy(apply_band(nearest, 0.05), low, high)[TAU] == 0.0


@pytest.mark.parametrize("band", [0, 1, 1.5, -0.2, float("nan"), True, "0.3", None])
def test_bad_bands_name_the_value(band):
    with pytest.raises(ValueError, match=re.escape(f"must be a share in (0, 1), got {band!r}")):
        check_band(band)


def test_actions_of_another_shape_are_refused():
    with pytest.raises(ValueError, match="6 numbers on the last axis"):
        apply_band(np.zeros(5), 0.25)


def test_the_vec_env_wrapper_refuses_the_pipelined_env():
    class Pipelined:
        def next_observations(self):  # the mark of baselines.pipeline.PipelinedVecEnv
            return None

    with pytest.raises(ValueError, match="use 'flat'"):
        NoWaitBandVecEnv(Pipelined(), 0.25)


@pytest.mark.parametrize(
    "algo,env,opponent,extra,message",
    [
        ("dqn", "oneshot_discrete", "nominal", {}, "no_wait_band is for a continuous ego"),
        ("sac", "oneshot", "self", {}, "no_wait_band is for a continuous ego"),
        ("ppo", "oneshot", "nominal", {"vec_env": "pipelined"}, "use 'flat'"),
        (
            "ppo",
            "oneshot",
            "nominal",
            {"vec_env": "flat", "action_residual": {"scale": [0.1] * 6}},
            "no_wait_band and action_residual do not combine",
        ),
        ("sac", "oneshot", "nominal", {"no_wait_band": 1.0}, "must be a share in (0, 1)"),
    ],
)
def test_training_refuses_a_band_where_it_cannot_apply(
    tmp_path, monkeypatch, algo, env, opponent, extra, message
):
    monkeypatch.setattr("os.cpu_count", lambda: 2)  # pipelined stays pipelined
    cfg = _config(tmp_path, algo, **{"no_wait_band": 0.25, **extra})
    with pytest.raises(ValueError, match=re.escape(message)):
        TrainArgs.resolve(algo, env, opponent, out_dir=tmp_path / "runs", config=cfg)


def test_a_sac_model_trained_through_the_band_is_played_through_it(tmp_path):
    """The model remembers its band: SB3Agent plays the band of the policy's output, and a
    resume must ask for the same band."""
    cfg = _config(tmp_path, "sac", no_wait_band=0.25)
    run = _train(tmp_path, "--algo sac --env oneshot --timesteps 64", cfg)
    agent = SB3Agent(run / "model.zip")
    assert agent.no_wait_band == 0.25
    env = gymnasium.make(ONESHOT)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        raw, _ = agent.model.predict(obs, deterministic=True)
        np.testing.assert_array_equal(agent.act(obs, info), apply_band(raw, 0.25))
    checkpoint = run / "model.zip"
    (tmp_path / "plain").mkdir()
    plain_cfg = _config(tmp_path / "plain", "sac")
    res = _run(tmp_path, "--algo sac --env oneshot --timesteps 128", plain_cfg, "--resume",
               str(checkpoint))  # fmt: skip
    assert res.returncode != 0 and "trained with no_wait_band 0.25" in res.stderr
    # a plain model is played as it is
    plain = _train(tmp_path / "plain", "--algo sac --env oneshot --timesteps 64", plain_cfg)
    assert SB3Agent(plain / "model.zip").no_wait_band is None
