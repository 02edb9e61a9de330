"""CachedAgent answers a scene it saw with the wrapped agent's action; precompute_actions
fills its table with the actions the agent takes from each seed's scene."""

from __future__ import annotations

import numpy as np

import gtp_env
from agents.cached import CachedAgent, precompute_actions, scene_key
from gtp_env.registry import make_agent

ONE_SHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"


class Counting:
    """An agent that counts its calls and answers the zero action."""

    def __init__(self) -> None:
        self.calls = 0

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, observation, info):
        self.calls += 1
        return np.zeros(6, dtype=np.float32)


def _first_decision(seed: int):
    par = gtp_env.parallel_env(mode="one_shot")
    obs, infos = par.reset(seed=seed)
    return obs["opponent"], infos["opponent"]


def test_a_scene_is_asked_once_and_the_table_round_trips(tmp_path):
    inner = Counting()
    agent = CachedAgent(inner)
    obs, info = _first_decision(3)
    for _ in range(3):
        np.testing.assert_array_equal(agent.act(obs, info), np.zeros(6, np.float32))
    assert (inner.calls, agent.misses, agent.hits) == (1, 1, 2)
    agent.save(tmp_path / "table.json")
    assert CachedAgent.load_table(tmp_path / "table.json") == {scene_key(info): [0.0] * 6}


def test_precomputed_actions_are_the_agents_own():
    table = precompute_actions("gap_acceptance", ONE_SHOT, [1, 2], processes=1, progress=False)
    assert len(table) == 2
    agent = make_agent("gap_acceptance")
    for seed in (1, 2):
        obs, info = _first_decision(seed)
        agent.reset(seed=seed)
        expected = np.asarray(agent.act(obs, info), dtype=np.float32)
        cached = CachedAgent(None, table).act(obs, info)
        np.testing.assert_array_equal(cached, expected)
    # a table already known is skipped
    assert (
        precompute_actions(
            "gap_acceptance", ONE_SHOT, [1, 2], processes=1, progress=False, known=table
        )
        == {}
    )
