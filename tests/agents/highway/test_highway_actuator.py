"""Acting in highway-env (agents/highway/actuator.py): meta actions and continuous actions."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("highway_env")

from agents.highway import (  # noqa: E402
    Actuator,
    ConstantSpeedPolicy,
    HighwayAdapter,
    make_highway_env,
)


def test_meta_action_tracks_the_plan(env_v0, stage):
    stage(env_v0, 40.0, 9.0)
    u = env_v0.unwrapped
    act, idx = Actuator(), u.action_type.actions_indexes
    t = np.arange(21) * 0.05
    assert act.meta_action(u, t, np.full_like(t, 9.0)) == idx["IDLE"]
    assert act.meta_action(u, t, np.maximum(9.0 - 6.0 * t, 0.0)) == idx["SLOWER"]
    stage(env_v0, 40.0, 4.5)
    assert act.meta_action(u, t, 4.5 + 4.0 * t) == idx["FASTER"]


def test_continuous_env_gets_acceleration_and_steering():
    env = make_highway_env("intersection-v1", config={"duration": 2})
    try:
        env.reset(seed=0)
        policy = ConstantSpeedPolicy()
        policy.reset(seed=0)
        action = policy.act(env)
        assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)
        assert action[0] == pytest.approx(0.0)  # zero acceleration
        adapter = HighwayAdapter(n_threats=1)
        adapter.reset(seed=0)
        action = adapter.act(env)
        assert action in env.action_space
    finally:
        env.close()
