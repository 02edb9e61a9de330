"""The lattice oracle's payoff table and the table-driven bandit built on it."""

from __future__ import annotations

import json

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from baselines.lattice_oracle import main, oracle_summary, payoff_table, save_table
from baselines.table_bandit import TableBandit, probe, regret
from gtp_env.envs.rewards import transform_reward

LATTICE = {"ego": {"waypoints": [[0.4, 3.9, -4.5, 5.8]], "v_c": [4.0, 9.0, 13.0], "tau": [0.0]}}


@pytest.fixture(scope="module")
def table():
    return payoff_table([3, 11, 42], LATTICE, opponent="nominal", reference="nominal", processes=1)


def test_each_row_is_the_payoff_the_env_gives_for_it(table):
    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal", lattice=LATTICE
    )
    assert table["Q"].shape == (3, 3) and table["obs"].shape == (3, 16)
    for i, seed in enumerate([3, 11, 42]):
        for k in range(3):
            obs, _ = env.reset(seed=seed)
            np.testing.assert_array_equal(obs, table["obs"][i])
            _, _, _, _, info = env.step(k)
            assert info["payoff_terms"]["Q"] == table["Q"][i, k]


def test_the_summary_compares_the_best_rows_with_the_reference(table):
    s = oracle_summary(table)
    best = table["Q"].min(axis=1)
    assert s["rows"] == 3 and s["scenes"] == 3
    assert s["oracle_Q"] == pytest.approx(best.mean())
    assert s["gap"] == pytest.approx(np.mean(best - table["reference_Q"]))


def test_two_processes_give_the_same_table(table):
    two = payoff_table([3, 11, 42], LATTICE, opponent="nominal", reference="nominal", processes=2)
    for key in table:
        np.testing.assert_array_equal(two[key], table[key])


def test_the_cli_saves_the_table_and_names_bad_input(tmp_path, capsys):
    out = tmp_path / "t.npz"
    args = [
        "--episodes",
        "2",
        "--opponent",
        "nominal",
        "--reference",
        "nominal",
        "--processes",
        "1",
    ]
    assert main([*args, "--lattice", json.dumps(LATTICE), "--save", str(out)]) == 0
    with np.load(out) as f:
        assert f["Q"].shape == (2, 3)
    assert json.loads(capsys.readouterr().out.split("wrote")[0])["rows"] == 3
    with pytest.raises(SystemExit):
        main([*args, "--lattice", "{ego"])
    assert "--lattice '{ego' is not JSON" in capsys.readouterr().err
    assert main([*args, "--lattice", json.dumps({"ego": {"v_c": [99.0]}})]) == 2
    assert "lattice.ego.v_c" in capsys.readouterr().err


def test_the_bandit_replays_the_table_under_the_envs_transform(table, tmp_path):
    env = TableBandit(table["obs"], table["Q"], "log_capped")
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    i = info["scene"]
    np.testing.assert_array_equal(obs, table["obs"][i])
    _, r, terminated, _, info = env.step(2)
    assert terminated and info["raw_reward"] == -table["Q"][i, 2]
    assert r == transform_reward("log_capped", -table["Q"][i, 2])
    with pytest.raises(ValueError, match=r"obs \(N, d\) and q \(N, K\)"):
        TableBandit(table["obs"], table["Q"][:2])
    save_table(table, tmp_path / "t.npz")  # the probe's input format


def test_regret_is_measured_against_each_scenes_best_row():
    q = np.array([[0.3, 0.2, 400.0], [0.1, 0.5, 0.6]])
    r = regret(np.array([2, 0]), q, reference_q=np.array([0.2, 0.1]))
    assert r["collision_sized"] == 1
    assert r["regret_mean"] == pytest.approx((399.8 + 0.0) / 2)
    assert r["gap"] == pytest.approx((400.0 + 0.1) / 2 - 0.15)


def test_a_short_probe_reports_its_regret(table):
    rows = probe(table, table, steps=600, reports=2, settings={"learning_starts": 50})
    assert len(rows) == 2 and 300 <= rows[0]["steps"] < rows[1]["steps"]  # SB3 rounds up
    assert all(r["regret_mean"] >= 0.0 for r in rows)


def test_table_play_scores_a_model_by_the_rows_it_picks(table, tmp_path, capsys):
    from stable_baselines3 import DQN

    from baselines.table_play import main as play_main
    from baselines.table_play import row_scores, table_rows

    assert str(table["lattice"]) == json.dumps(LATTICE)
    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal", lattice=LATTICE
    )
    model = DQN("MlpPolicy", env, seed=0)
    model.lattice = LATTICE  # as baselines.train stores it
    model.save(tmp_path / "m.zip")
    from agents.sb3_agent import SB3Agent

    agent = SB3Agent(tmp_path / "m.zip")
    rows = table_rows(agent, table)
    s = row_scores(rows, table)
    picked = table["Q"][np.arange(3), rows]
    assert s["Q_mean"] == pytest.approx(picked.mean()) and s["scenes"] == 3
    assert s["regret_mean"] == pytest.approx(np.mean(picked - table["Q"].min(axis=1)))
    assert s["collisions"] == int(table["collision"][np.arange(3), rows].sum())
    path = tmp_path / "t.npz"
    save_table(table, path)
    out = ["--out", str(tmp_path / "s.json"), "--plot", str(tmp_path / "tails.png")]
    assert play_main([str(path), f"m={tmp_path / 'm.zip'}", *out]) == 0
    assert (tmp_path / "tails.png").stat().st_size > 0
    assert json.loads((tmp_path / "s.json").read_text())["m"]["Q_mean"] == pytest.approx(
        s["Q_mean"]
    )
    # the lattice of a model, read from it
    again = tmp_path / "again.npz"
    cli = ["--episodes", "2", "--opponent", "nominal", "--reference", "nominal", "--processes", "1"]
    assert main([*cli, "--lattice-of", str(tmp_path / "m.zip"), "--save", str(again)]) == 0
    with np.load(again) as f:
        assert json.loads(str(f["lattice"])) == {"ego": LATTICE["ego"]}
    # a model of another lattice is refused: its rows mean other strategies
    DQN("MlpPolicy", env, seed=0).save(tmp_path / "default.zip")
    assert play_main([str(path), f"d={tmp_path / 'default.zip'}"]) == 2
    assert "d was trained on the lattice None, the table has" in capsys.readouterr().err


def test_a_shipped_model_can_be_the_tables_opponent():
    """``--opponent ppo`` plays the shipped one-shot self-play model in the opponent's role
    (as the tournament resolves it): each row's Q is the env's against that model."""
    from baselines.lattice_oracle import opponent_agent

    t = payoff_table([3, 11], LATTICE, opponent="ppo", reference=None, processes=1)
    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0",
        opponent=opponent_agent("ppo"),
        lattice=LATTICE,
    )
    for i, seed in enumerate([3, 11]):
        for k in range(3):
            env.reset(seed=seed)
            _, _, _, _, info = env.step(k)
            assert info["payoff_terms"]["Q"] == t["Q"][i, k]
    with pytest.raises(ValueError, match="unknown agent"):
        opponent_agent("nobody")
