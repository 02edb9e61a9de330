"""baselines.table_qnet: a DQN's Q-network fitted on every row of payoff tables, written as
a DQN that every player of SB3 models plays."""

from __future__ import annotations

import json

import gymnasium
import numpy as np
import pytest

from baselines.lattice_oracle import payoff_table, save_table

LATTICE = {"ego": {"waypoints": [[0.4, 3.9, -4.5, 5.8]], "v_c": [4.0, 9.0, 13.0], "tau": [0.0]}}
ENV = "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0"


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    """A table of four scenes against ``nominal``, and a DQN of its lattice."""
    from stable_baselines3 import DQN

    tmp = tmp_path_factory.mktemp("qnet")
    t = payoff_table([3, 11, 42, 5], LATTICE, opponent="nominal", reference="nominal", processes=1)
    save_table(t, tmp / "t.npz")
    model = DQN("MlpPolicy", gymnasium.make(ENV, opponent="nominal", lattice=LATTICE), seed=0)
    model.lattice = LATTICE  # as baselines.train stores it
    model.save(tmp / "like.zip")
    return tmp / "t.npz", tmp / "like.zip"


def test_the_targets_are_the_dqns_log_capped_reward_and_only_safe_rows_count():
    from baselines.table_qnet import row_targets
    from gtp_env.envs.rewards import log_capped_payoff

    q = np.array([[0.2, 1.5, 0.3, 900.0]])
    reward, safe = row_targets(q, np.array([[False, False, True, True]]))
    np.testing.assert_allclose(reward[0], [log_capped_payoff(-x) for x in q[0]], rtol=1e-6)
    np.testing.assert_array_equal(safe, [[True, False, False, False]])


def test_a_fit_learns_the_safe_rows_order_the_same_way_twice():
    from baselines.table_qnet import fit_qnet, fold_standardization

    rng = np.random.default_rng(0)
    obs = (rng.uniform(-1, 1, size=(3000, 2)) * [1.0, 50.0] + [0.0, 20.0]).astype(np.float32)
    # row 0 is better where x0 > 0, row 1 elsewhere; row 2 is unsafe everywhere
    q = np.stack([0.3 - 0.1 * np.sign(obs[:, 0]), np.full(3000, 0.3), np.full(3000, 500.0)], 1)
    collision = np.zeros_like(q, bool)
    net, mean, spread = fit_qnet(obs, q, collision, hidden=(32, 32), epochs=80, seed=1)
    again, _, _ = fit_qnet(obs, q, collision, hidden=(32, 32), epochs=80, seed=1)
    import torch

    for a, b in zip(net.parameters(), again.parameters(), strict=True):
        assert torch.equal(a, b)
    test = (rng.uniform(-1, 1, size=(500, 2)) * [1.0, 50.0] + [0.0, 20.0]).astype(np.float32)
    folded = fold_standardization(net, mean, spread)
    with torch.no_grad():
        raw = folded(torch.as_tensor(test)).numpy()
        standardized = net(torch.as_tensor((test - mean) / spread)).numpy()
    np.testing.assert_allclose(raw, standardized, rtol=1e-4, atol=1e-4)
    best = np.where(test[:, 0] > 0, 0, 1)
    clear = np.abs(test[:, 0]) > 0.2  # away from the switch
    assert np.mean((raw[:, :2].argmax(axis=1) == best)[clear]) > 0.95
    assert (raw[:, 2] < raw[:, :2].min(axis=1)).all()  # the unsafe row, fitted at weight 0.1
    with pytest.raises(ValueError, match="epochs must be >= 1, got 0"):
        fit_qnet(obs, q, collision, epochs=0)
    with pytest.raises(ValueError, match=r"hidden must be layer widths >= 1, got \[0\]"):
        fit_qnet(obs, q, collision, hidden=(0,))
    with pytest.raises(ValueError, match="unsafe_weight must be a number >= 0, got -0.5"):
        fit_qnet(obs, q, collision, unsafe_weight=-0.5)
    with pytest.raises(ValueError, match="no safe row to fit"):
        fit_qnet(obs, q, np.ones_like(collision))


def test_the_cli_writes_a_dqn_that_plays_the_fitted_net_with_its_lattice(table, tmp_path, capsys):
    import torch

    from agents.sb3_agent import SB3Agent
    from baselines.table_qnet import main

    path, like = table
    out = tmp_path / "seed2.zip"
    args = ["--tables", str(path), "--like", str(like), "--epochs", "3", "--no-progress"]
    assert main([*args, "--hidden", "16,8", "--seed", "2", "--out", str(out)]) == 0
    record = json.loads(out.with_suffix(".json").read_text())
    assert record["scenes"] == 4 and record["hidden"] == [16, 8] and record["seed"] == 2
    agent = SB3Agent(out)
    assert agent.lattice_spec == LATTICE["ego"] and agent.safety is None
    assert agent.model.num_timesteps == 0  # no DQN step of its own
    assert [m.out_features for m in agent.model.q_net.q_net if hasattr(m, "out_features")] == [
        16,
        8,
        3,
    ]
    env = gymnasium.make(ENV, opponent="nominal", lattice=LATTICE)
    obs, info = env.reset(seed=7)
    with torch.no_grad():
        q = agent.model.q_net(torch.as_tensor(obs[None])).numpy()[0]
    assert agent.act(obs, info) == int(np.argmax(q))
    # bad widths, a shielded model as the template, a path that is not a .zip: named errors
    with pytest.raises(SystemExit):
        main([*args, "--hidden", "16,x", "--out", str(out)])
    assert "--hidden '16,x': expected comma-separated layer widths" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "seed2.json")]) == 2
    assert "must end in .zip" in capsys.readouterr().err
    from agents.safety import SafetyCritic
    from baselines.safety_critic import attach

    critic = SafetyCritic((np.zeros((16, 3), np.float32),), (np.zeros(3, np.float32),), 0.5, {})
    shielded = attach(out, critic, tmp_path / "shielded.zip")
    assert main([*args, "--like", str(shielded), "--out", str(tmp_path / "x.zip")]) == 2
    assert "carries a safety critic" in capsys.readouterr().err
