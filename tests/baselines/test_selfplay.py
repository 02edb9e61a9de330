"""Self-play VecEnv (baselines.selfplay): both agents' slots, and its reward transform."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.selfplay import make_selfplay_venv
from baselines.wrappers import log_payoff

ONE_SHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"


def test_log_payoff_is_minus_log_one_plus_q():
    assert log_payoff(-1000.0) == -math.log(1001.0)
    assert log_payoff(0.0) == 0.0
    assert log_payoff(-0.25) == pytest.approx(-math.log(1.25), rel=1e-15)


def test_unknown_reward_transform_is_refused():
    with pytest.raises(ValueError, match="reward_transform.*'log1P'"):
        make_selfplay_venv(ONE_SHOT, 1, {}, "log1P")


@pytest.mark.parametrize("transform", [None, "none", "log1p"])
def test_rewards_are_the_transformed_raw_payoffs(transform):
    venv = make_selfplay_venv(ONE_SHOT, 2, {}, transform)
    venv.seed(3)
    venv.reset()
    rng = np.random.default_rng(0)
    _, rewards, dones, infos = venv.step(rng.uniform(-1, 1, (venv.num_envs, 6)).astype(np.float32))
    raw = np.array([info["raw_reward"] for info in infos])
    assert dones.all() and np.all(raw <= 0.0)
    # the documented transform, written out: -Q -> -log(1 + Q)
    expected = -np.log1p(-raw) if transform == "log1p" else raw
    np.testing.assert_allclose(rewards, expected.astype(np.float32), rtol=1e-6)
    assert transform != "log1p" or not np.allclose(rewards, raw)
    venv.close()
