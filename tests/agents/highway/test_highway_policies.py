"""The reference policies of the bridge (agents/highway/policies.py)."""

from __future__ import annotations

import pytest

pytest.importorskip("highway_env")

from agents.highway import ConstantSpeedPolicy, IDMPolicy, RandomPolicy  # noqa: E402


def test_random_policy_is_seeded(env_v0, play):
    policy = RandomPolicy()
    assert play(env_v0, policy, 4) == play(env_v0, policy, 4)

    def draws(seed):
        env_v0.reset(seed=0)
        policy.reset(seed=seed)
        return [policy.act(env_v0) for _ in range(30)]

    assert draws(1) == draws(1) and draws(1) != draws(2)
    assert set(draws(1)) == set(range(env_v0.action_space.n))


@pytest.mark.parametrize("policy_cls", [IDMPolicy, ConstantSpeedPolicy, RandomPolicy])
def test_reference_policies_run(env_v0, policy_cls):
    policy = policy_cls()
    env_v0.reset(seed=3)
    policy.reset(seed=3)
    done = False
    while not done:
        action = policy.act(env_v0)
        assert action in env_v0.action_space
        *_, terminated, truncated, _ = env_v0.step(action)
        done = terminated or truncated
