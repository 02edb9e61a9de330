"""The solver's one-call rollout (:func:`gtp_env.kernels.trajectory.roll_rows`, through
:meth:`agents.gtp.game.Game.rollout`) is the model's rollout
(:func:`gtp_env.model.scene.rollout_agent`) to the last bit, field by field."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from agents.gtp.game import Game
from gtp_env.model.rollout import Trajectory
from gtp_env.model.scene import rollout_agent
from gtp_env.model.strategy import TAU, action_to_strategy, agent_bounds
from tests.kernels.test_respond import CFG, SCENES

FIELDS = [f.name for f in dataclasses.fields(Trajectory) if f.name != "cache"]


@pytest.mark.parametrize("agent", ["ego", "opponent"])
@pytest.mark.parametrize("k", range(len(SCENES)))
def test_the_game_rollout_is_the_model_rollout(agent, k):
    scene = SCENES[k]  # free and committed waypoints, waiting at the line, past the box
    rng = np.random.default_rng(100 + k)
    low, high = agent_bounds(CFG, agent)
    strategies = action_to_strategy(rng.uniform(-1, 1, (12, 6)), low, high)
    strategies[:3, TAU] = 0.0  # no wait
    strategies[3] = scene.nominal(agent)
    game = Game(scene, None)
    batch = game.rollout(agent, strategies)
    for i in range(len(strategies)):  # one row at a time too (the memoized path)
        one = game.rollout(agent, strategies[i])
        want = rollout_agent(scene, agent, strategies[i][None])
        for name in FIELDS:
            a, b, c = getattr(one, name), getattr(want, name), getattr(batch, name)
            if isinstance(b, np.ndarray):
                assert a.dtype == b.dtype and a.shape == b.shape, name
                np.testing.assert_array_equal(a, b, err_msg=name)
                if name != "t":  # a batch row is the same row rolled out alone
                    np.testing.assert_array_equal(c[i], b[0], err_msg=name)
            else:
                assert a == b, name
    with pytest.raises(ValueError, match="lies outside its strategy box"):
        game.rollout(agent, high + 1.0)
