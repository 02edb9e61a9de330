"""Prepared one-shot episodes (gtp_env.envs.prepared) give reset + step, bit for bit."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import gtp_env
from gtp_env.envs.single import UnprotectedLeftTurnEnv

ONE_SHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"
DISCRETE = "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0"


def _env(env_id, opponent="nominal"):
    return UnprotectedLeftTurnEnv(**gtp_env.ENV_IDS[env_id], opponent=opponent)


def _same_step(a, b):
    (oa, ra, ta, ua, ia), (ob, rb, tb, ub, ib) = a, b
    np.testing.assert_array_equal(oa, ob)
    assert oa.dtype == ob.dtype
    assert (ra, ta, ua) == (rb, tb, ub)
    assert ia == ib  # the scene, strategies, outcome, warnings...
    # every payoff term to the bit (== would let 0.0 == -0.0 through)
    assert pickle.dumps(ia["payoff_terms"]) == pickle.dumps(ib["payoff_terms"])


class _OutOfRangeOpponent:
    """Answers outside [-1, 1]: its action is clipped, with a warning."""

    def reset(self, seed=None):
        pass

    def act(self, observation, info):
        return np.array([1.5, -0.2, 0.3, -1.7, 0.5, 0.0], dtype=np.float32)


@pytest.mark.parametrize("env_id", [ONE_SHOT, DISCRETE])
@pytest.mark.parametrize("opponent", ["nominal", "gap_acceptance", "random", _OutOfRangeOpponent])
def test_a_prepared_episode_is_the_reset_and_step_it_replaces(env_id, opponent):
    # reference: reset + step; prepared: a twin prepares, another env plays the ego's half
    if isinstance(opponent, type):
        if env_id == DISCRETE:
            pytest.skip("a continuous opponent")
        opponent = opponent()
    ref, twin, player = _env(env_id, opponent), _env(env_id, opponent), _env(env_id, opponent)
    rng = np.random.default_rng(1)
    for episode in range(150):
        seed = 7 if episode == 0 else None
        obs_ref, info_ref = ref.reset(seed=seed)
        obs, info = player.start_prepared(twin.prepare_episode(seed=seed))
        np.testing.assert_array_equal(obs_ref, obs)
        assert obs.dtype == obs_ref.dtype and info == info_ref
        if env_id == DISCRETE:
            action = int(rng.integers(ref.action_space.n))
        else:  # some outside [-1, 1]: clipped, with the same warning
            action = rng.uniform(-1.1, 1.1, 6).astype(np.float32)
        _same_step(ref.step(action), player.step(action))
        # the opponent's side too (its info holds its strategy and warnings)
        assert player._opp_info == ref._opp_info
        np.testing.assert_array_equal(player._opp_obs, ref._opp_obs)
        if isinstance(opponent, _OutOfRangeOpponent):
            assert player._opp_info["warnings"] == [
                "action of 'opponent' [1.5, -0.20000000298023224, 0.30000001192092896, -1.7000000476837158, "
                "0.5, 0.0] clipped to [-1, 1] (reported once per episode)"
            ]


def test_the_same_env_can_prepare_and_play_and_resets_as_usual_after():
    ref, env = _env(ONE_SHOT), _env(ONE_SHOT)
    action = np.zeros(6, dtype=np.float32)
    ref.reset(seed=3)
    env.start_prepared(env.prepare_episode(seed=3))
    _same_step(ref.step(action), env.step(action))
    # a plain reset afterwards continues the env's own generator
    np.testing.assert_array_equal(ref.reset()[0], env.reset()[0])
    _same_step(ref.step(action), env.step(action))


def test_a_prepared_episode_ends_the_preparing_envs_episode():
    env = _env(ONE_SHOT)
    env.prepare_episode(seed=0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6, dtype=np.float32))


def test_bad_uses_are_refused_with_a_reason():
    receding = _env("gtp_env/UnprotectedLeftTurn-v0")
    with pytest.raises(ValueError, match="one-shot mode, not 'receding'"):
        receding.prepare_episode(seed=0)
    env = _env(ONE_SHOT)
    record = env.prepare_episode(seed=0)
    with pytest.raises(ValueError, match=r"float64 array of shape \(\d+,\)"):
        env.start_prepared(record[:-1])
    with pytest.raises(ValueError, match="prepared episodes are for mode='one_shot'"):
        receding.par.start_prepared(record)
    env.start_prepared(record)
    zero = np.zeros(6, dtype=np.float32)
    with pytest.raises(ValueError, match="the opponent acted already"):
        env.par.step({"ego": zero, "opponent": zero})
    env.step(zero)  # the ego alone, as the single-agent face does
    env.reset(seed=0)
    env.step(np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="right after reset"):
        env.par.pack_prepared(np.zeros(6), np.zeros(16))
