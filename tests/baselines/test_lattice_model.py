"""A DQN model trained on another lattice than the default is played on that lattice:
the model keeps its spec, SB3Agent reports it, and the tournament and the simulator
build their environment with it (issue 18: the one-shot DQN against gtp)."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
from test_train_smoke import _config, _train

import gtp_env
from agents.nominal import NominalAgent
from agents.sb3_agent import SB3Agent
from baselines import tournament_play
from baselines.tournament import run_tournament
from gtp_env.envs.lattice import agent_spec, players_lattice

MODELS = Path(__file__).resolve().parents[2] / "models"
FINE = {"ego": {"v_c": [4.0, 6.0, 8.0, 10.0, 12.0], "tau": [0.0]}}


def test_the_spec_of_an_agent_and_of_players():
    assert agent_spec(None, "ego") is None
    assert agent_spec({"v_c": [4.0]}, "opponent") == {"v_c": [4.0]}
    assert agent_spec(FINE, "ego") == FINE["ego"] and agent_spec(FINE, "opponent") is None

    class Player:
        lattice_spec = {"tau": [0.0]}

    assert players_lattice({"ego": Player(), "opponent": object()}) == {"ego": {"tau": [0.0]}}
    assert players_lattice({"ego": object(), "opponent": object()}) is None


def test_a_dqn_on_a_fine_lattice_is_played_on_it(tmp_path):
    cfg = _config(tmp_path, "dqn", env_kwargs={"lattice": FINE})
    run = _train(tmp_path, "--algo dqn --env oneshot_discrete --timesteps 200", cfg)
    agent = SB3Agent(run / "model.zip")
    assert agent.action_type == "discrete" and agent.lattice_spec == FINE["ego"]
    assert agent.action_space.n == 15  # 3 waypoint sets x 5 speeds x 1 wait
    # the tournament plays its index on that lattice: the ego's applied strategy is a row
    res = run_tournament([f"fine={run / 'model.zip'}"], ["nominal"], episodes=3, seeds=1,
                         out_dir=tmp_path / "t", mode="one_shot", br_budget=0,
                         progress=False)  # fmt: skip
    assert res["rows"][0]["ego"] == "fine" and res["rows"][0]["episodes"] == 3
    # the environment a tournament worker makes for the pair
    tournament_play._W.clear()
    tournament_play._W.update(setup={"scenario": "default", "mode": "one_shot"}, envs={})
    env = tournament_play._env(agent, NominalAgent())
    tournament_play._W.clear()
    fine = gtp_env.parallel_env(mode="one_shot", action_type="discrete", lattice=FINE)
    np.testing.assert_array_equal(env.lattice("ego"), fine.lattice("ego"))
    assert env.lattice("ego").shape == (15, 6)
    # a model of the default lattice (the shipped DQN) says so
    plain = SB3Agent(MODELS / "dqn_oneshot_vs_nominal.zip")
    assert plain.lattice_spec is None and plain.action_space == gymnasium.spaces.Discrete(36)
