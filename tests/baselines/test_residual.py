"""Residual actions around the nominal strategy (issue 18 item 7): the map, its errors, the
training config, and a trained model played as it was trained."""

from __future__ import annotations

import re

import gymnasium
import numpy as np
import pytest
from test_train_smoke import _config, _train

import gtp_env  # noqa: F401  (registers the ids)
from agents.residual import ResidualAction
from agents.sb3_agent import SB3Agent
from baselines.hyperparams import CONFIG_DIR, load_hyperparams
from baselines.train_args import TrainArgs
from baselines.wrappers import ResidualActionVecEnv
from gtp_env.envs.single import ScenarioNominalPolicy

ONESHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"
SCALE = [0.1, 0.1, 0.2, 0.2, 1.0, 0.5]


def _info(seed: int) -> dict:
    env = gymnasium.make(ONESHOT)
    _, info = env.reset(seed=seed)
    return info


def test_zero_residual_plays_the_nominal_strategy():
    res = ResidualAction(scale=tuple(SCALE))
    for seed in range(5):
        info = _info(seed)
        nominal = ScenarioNominalPolicy().act(None, info)
        np.testing.assert_array_equal(res.apply(np.zeros(6), info), nominal)


def test_a_full_residual_reaches_scale_and_stays_in_the_box():
    res = ResidualAction(scale=tuple(SCALE))
    info = _info(1)
    anchor = res.anchor_action(info)
    up, down = res.apply(np.ones(6), info), res.apply(-np.ones(6) * 3.0, info)
    np.testing.assert_allclose(up, np.clip(anchor + SCALE, -1, 1), atol=1e-6)
    np.testing.assert_allclose(down, np.clip(anchor - SCALE, -1, 1), atol=1e-6)
    assert down[5] == -1.0  # the nominal strategy does not wait: less wait is no wait


@pytest.mark.parametrize(
    "spec,message",
    [
        ({"scale": [0.1] * 5}, "6 numbers in (0, 2]"),
        ({"scale": [0.1] * 5 + [0.0]}, "6 numbers in (0, 2]"),
        ({"scale": [0.1] * 6, "anchor": "gtp"}, "anchor must be one of ['nominal']"),
        ({"scale": [0.1] * 6, "anchr": "nominal"}, "must be a mapping with 'scale'"),
        ([0.1] * 6, "must be a mapping with 'scale'"),
    ],
)
def test_bad_residual_specs_name_the_value(spec, message):
    with pytest.raises(ValueError) as err:
        ResidualAction.from_spec(spec)
    assert message in str(err.value)


def test_the_vec_env_wrapper_refuses_the_pipelined_env():
    class Pipelined:
        def next_observations(self):  # the mark of baselines.pipeline.PipelinedVecEnv
            return None

    with pytest.raises(ValueError, match="not the pipelined one"):
        ResidualActionVecEnv(Pipelined(), ResidualAction(scale=tuple(SCALE)))


def test_the_shipped_residual_config():
    hp = load_hyperparams("ppo", ONESHOT, "gtp", CONFIG_DIR / "ppo_residual.yml")
    assert hp["vec_env"] == "flat" and hp["scene_pool"] == 1000
    assert ResidualAction.from_spec(hp["action_residual"]).scale == tuple(SCALE)


@pytest.mark.parametrize(
    "algo,env,opponent,extra,message",
    [
        ("dqn", "oneshot_discrete", "nominal", {}, "action_residual is for a continuous ego"),
        ("ppo", "oneshot", "self", {}, "action_residual is for a continuous ego"),
        ("ppo", "oneshot", "nominal", {"vec_env": "pipelined"}, "vec_env 'pipelined' prepares"),
    ],
)
def test_training_refuses_residuals_where_they_cannot_apply(
    tmp_path, monkeypatch, algo, env, opponent, extra, message
):
    monkeypatch.setattr("os.cpu_count", lambda: 2)  # pipelined stays pipelined
    cfg = _config(tmp_path, algo, action_residual={"scale": SCALE}, **extra)
    with pytest.raises(ValueError, match=re.escape(message)):
        TrainArgs.resolve(algo, env, opponent, out_dir=tmp_path / "runs", config=cfg)


def test_a_trained_residual_model_is_played_as_trained(tmp_path):
    """The model remembers its wrapper: SB3Agent plays nominal + scale * policy output."""
    cfg = _config(tmp_path, "ppo", action_residual={"scale": SCALE})
    run = _train(tmp_path, "--algo ppo --env oneshot --timesteps 128", cfg)
    agent = SB3Agent(run / "model.zip")
    assert agent.residual == ResidualAction(scale=tuple(SCALE))
    env = gymnasium.make(ONESHOT)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        raw, _ = agent.model.predict(obs, deterministic=True)
        expected = agent.residual.apply(raw, info)
        np.testing.assert_array_equal(agent.act(obs, info), expected)
    # a plain model is played as it is
    (tmp_path / "plain").mkdir()
    plain_cfg = _config(tmp_path / "plain", "ppo")
    plain = _train(tmp_path / "plain", "--algo ppo --env oneshot --timesteps 64", plain_cfg)
    assert SB3Agent(plain / "model.zip").residual is None
