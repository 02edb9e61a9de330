"""The single-agent env's ``opponent`` is the policy; the opponent's scenario entry is
overridden with a dotted key (a mapping passed as ``opponent`` gets a hint)."""

from __future__ import annotations

import gymnasium
import pytest

import gtp_env  # noqa: F401 (registers the ids)


def test_a_mapping_as_opponent_points_to_the_dotted_override():
    with pytest.raises(ValueError, match=r"opponent names the opponent's policy.*opponent\.speed"):
        gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", opponent={"approach": "south"})
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", **{"opponent.speed": [5.0, 8.0]})
    speed = env.unwrapped.cfg.opponent.speed
    assert (speed.low, speed.high) == (5.0, 8.0)
