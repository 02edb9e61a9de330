"""Every official API checker on every face of the environment, failing on unexpected warnings.

PettingZoo: ``parallel_api_test``, ``api_test(parallel_to_aec(env))`` (the only
one that checks observations against their space), ``parallel_seed_test``,
``max_cycles_test`` and ``render_test``; Gymnasium's ``check_env`` and
stable-baselines3's ``check_env`` on every registered id. The one expected
warning is PettingZoo's advice to name agents ``<descriptor>_<number>``: our
agents are ``"ego"`` and ``"opponent"`` as in the paper.
"""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # headless pygame for the human render mode

import functools
import types
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    state_test,
)
from pettingzoo.utils.conversions import parallel_to_aec
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import gtp_env

AGENT_NAMES_WARNING = "We recommend agents to be named in the format"

VARIANTS = {
    "receding": {"mode": "receding"},
    "one_shot": {"mode": "one_shot"},
    "receding_discrete": {"mode": "receding", "action_type": "discrete"},
    "one_shot_discrete": {"mode": "one_shot", "action_type": "discrete"},
    "receding_dense": {"mode": "receding", "reward": "dense"},
    # what tensor libraries are given (tests/envs/test_marl.py)
    "receding_numeric": {"mode": "receding", "infos": "numeric", "reward_transform": "log1p"},
    "one_shot_numeric": {"mode": "one_shot", "infos": "numeric", "reward_transform": "log1p"},
}


def _has_renderer() -> bool:
    try:
        import gtp_env.render.frame  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture
def strict_warnings():
    """Turn every warning into an error, except PettingZoo's agent-naming advice."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=AGENT_NAMES_WARNING)
        yield


@pytest.mark.parametrize("name", list(VARIANTS))
def test_parallel_api(name, strict_warnings):
    parallel_api_test(gtp_env.parallel_env(**VARIANTS[name]), num_cycles=1000)


@pytest.mark.parametrize("name", list(VARIANTS))
def test_aec_api(name, strict_warnings):
    api_test(parallel_to_aec(gtp_env.parallel_env(**VARIANTS[name])), num_cycles=1000)


@pytest.mark.parametrize("name", list(VARIANTS))
def test_aec_factories_api(name, strict_warnings):
    api_test(gtp_env.env(**VARIANTS[name]), num_cycles=200)
    api_test(gtp_env.raw_env(**VARIANTS[name]), num_cycles=200)


@pytest.mark.parametrize("name", list(VARIANTS))
def test_parallel_seed(name, strict_warnings):
    parallel_seed_test(functools.partial(gtp_env.parallel_env, **VARIANTS[name]))


@pytest.mark.parametrize("name", list(VARIANTS))
def test_state(name, strict_warnings):
    """PettingZoo's state checker: ``state_space`` a bounded Box, ``state()`` a float32 array
    inside it after every AEC step (no warning: not all zeros, no NaN, fixed shape)."""
    kwargs = VARIANTS[name]
    state_test(gtp_env.env(**kwargs), gtp_env.parallel_env(**kwargs), num_cycles=200)
    assert isinstance(gtp_env.parallel_env(**kwargs).state_space, gymnasium.spaces.Box)


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_max_cycles(action_type, strict_warnings):
    # max_cycles_test(mod) calls mod.parallel_env(max_cycles=4) and mod.env(max_cycles=4)
    mod = types.SimpleNamespace(
        parallel_env=functools.partial(gtp_env.parallel_env, action_type=action_type),
        env=functools.partial(gtp_env.env, action_type=action_type),
    )
    max_cycles_test(mod)


def test_max_cycles_module(strict_warnings):
    max_cycles_test(gtp_env)


@pytest.mark.skipif(not _has_renderer(), reason="gtp_env.render.frame is not there yet")
@pytest.mark.parametrize("name", ["receding", "one_shot", "receding_discrete"])
def test_render(name, strict_warnings):
    kwargs = VARIANTS[name]

    def env_fn(render_mode=None):
        return gtp_env.env(render_mode=render_mode, **kwargs)

    render_test(env_fn)


# --------------------------------------------------------------------------- Gymnasium


@pytest.mark.parametrize("env_id", list(gtp_env.ENV_IDS))
def test_gymnasium_check_env(env_id, strict_warnings):
    # on the unwrapped env, which keeps the spec, so the render modes are checked too
    env = gymnasium.make(env_id, render_mode="rgb_array" if _has_renderer() else None)
    gym_check_env(env.unwrapped, skip_render_check=not _has_renderer())
    env.close()


@pytest.mark.parametrize("env_id", list(gtp_env.ENV_IDS))
def test_gymnasium_check_env_numeric_infos(env_id, strict_warnings):
    env = gymnasium.make(env_id, infos="numeric", reward_transform="log1p")
    gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", list(gtp_env.ENV_IDS))
def test_sb3_check_env(env_id, strict_warnings):
    env = gymnasium.make(env_id)
    sb3_check_env(env.unwrapped, warn=True, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", list(gtp_env.ENV_IDS))
def test_gymnasium_make_passive_checker_episodes(env_id, strict_warnings):
    """Whole episodes through gymnasium.make's wrappers (PassiveEnvChecker, OrderEnforcing)."""
    env = gymnasium.make(env_id)
    env.action_space.seed(0)
    for episode in range(3):
        obs, info = env.reset(seed=episode)
        assert env.observation_space.contains(obs)
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
            assert env.observation_space.contains(obs)
            done = terminated or truncated
        assert info["outcome"] in ("collision", "cleared", "timeout")
    env.close()


def test_gymnasium_ids_registered_idempotently():
    before = {k: v for k, v in gymnasium.registry.items() if k.startswith("gtp_env/")}
    gtp_env._register_gtp_envs()
    after = {k: v for k, v in gymnasium.registry.items() if k.startswith("gtp_env/")}
    assert set(before) == set(after) == set(gtp_env.ENV_IDS)
    assert all(before[k] is after[k] for k in before)


def test_spaces_are_cached_objects():
    env = gtp_env.parallel_env(action_type="discrete")
    for agent in env.possible_agents:
        assert env.observation_space(agent) is env.observation_space(agent)
        assert env.action_space(agent) is env.action_space(agent)


def test_aec_refuses_a_bad_action_on_its_own_turn():
    """parallel_to_aec alone stored it and failed on the opponent's turn, and at every step
    after; here the ego's turn refuses it and the ego can act again."""
    aec = gtp_env.env(mode="one_shot")
    aec.reset(seed=0)
    with pytest.raises(ValueError, match="action of 'ego' must be finite"):
        aec.step(np.full(6, np.nan))
    assert aec.agent_selection == "ego"
    aec.step(np.zeros(6, np.float32))
    aec.step(np.zeros(6, np.float32))
    assert all(aec.terminations.values())
