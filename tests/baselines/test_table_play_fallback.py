"""table_play with a fallback that reads the scene: scenes rebuilt from the table's seeds."""

from __future__ import annotations

import json

import gymnasium
import numpy as np
import pytest

from agents.fallback import pool_equilibrium_row
from agents.safety import SafetyCritic
from baselines.lattice_oracle import payoff_table, save_table

LATTICE = {
    "ego": {
        "waypoints": [[0.4, 3.9, -4.5, 5.8], [0.4, 3.9, -6.0, 5.8]],
        "v_c": [4.0, 7.0, 10.0, 13.0],
        "tau": [0.0],
    }
}
SEEDS = [3, 11, 42]


@pytest.fixture(scope="module")
def table():
    return payoff_table(SEEDS, LATTICE, opponent="nominal", reference="nominal", processes=1)


def test_the_scenes_are_rebuilt_from_the_seeds_and_checked(table):
    from baselines.table_play import table_scenes

    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal", lattice=LATTICE
    ).unwrapped
    for seed, scene in zip(SEEDS, table_scenes(table), strict=True):
        assert scene == env.reset(seed=seed)[1]["scene"]
    bad = {**table, "obs": table["obs"] + 1.0}
    with pytest.raises(ValueError, match="first observation of seed 3 is not the table's"):
        next(table_scenes(bad))


def test_table_play_plays_the_pool_equilibrium_fallback(table, tmp_path, capsys):
    from stable_baselines3 import DQN

    from agents.sb3_agent import SB3Agent
    from baselines.safety_critic import attach
    from baselines.table_play import main, table_rows, table_scenes

    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal", lattice=LATTICE
    )
    n = env.action_space.n
    model = DQN("MlpPolicy", env, seed=0)
    model.lattice = LATTICE
    model.save(tmp_path / "dqn.zip")
    # a critic that refuses every row, the last one least
    bias = np.full(n, 10.0, np.float32)
    bias[-1] = 9.0
    w = (np.zeros((16, 4), np.float32), np.zeros((4, n), np.float32))
    critic = SafetyCritic(w, (np.zeros(4, np.float32), bias), 0.005, {})
    path = attach(tmp_path / "dqn.zip", critic, tmp_path / "shielded.zip")
    np.testing.assert_array_equal(table_rows(SB3Agent(path), table), [n - 1] * len(SEEDS))
    rows = env.unwrapped.lattice("ego")
    expected = [pool_equilibrium_row(s, rows) for s in table_scenes(table)]
    got = table_rows(SB3Agent(path, fallback="pool_equilibrium"), table)
    np.testing.assert_array_equal(got, expected)
    save_table(table, tmp_path / "t.npz")
    out = tmp_path / "s.json"
    cli = [str(tmp_path / "t.npz"), f"m={path}", "--out", str(out)]
    assert main([*cli, "--fallback", "pool_equilibrium"]) == 0
    q = table["Q"][np.arange(len(SEEDS)), expected]
    assert json.loads(out.read_text())["m"]["Q_mean"] == pytest.approx(q.mean())
    assert main([*cli, "--fallback", "nearest"]) == 2
    assert "fallback must be one of ['min_p', 'pool_equilibrium'], got 'nearest'" in (
        capsys.readouterr().err
    )
