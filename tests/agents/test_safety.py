"""The safety critic's shield: the best allowed row, and the model that carries it."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import gtp_env  # noqa: F401  (registers the envs)
from agents.safety import SafetyCritic, shielded_rows, unsafe_rows


def test_the_shield_plays_the_best_row_the_critic_allows():
    q = np.array([[5.0, 4.0, 1.0], [5.0, 4.0, 1.0]])
    p = np.array([[0.5, 0.01, 0.0], [0.5, 0.5, 0.3]])
    # row 0 refused, row 1 the best allowed; in the second scene none passes: the least unsafe
    np.testing.assert_array_equal(shielded_rows(q, p, 0.02), [1, 2])
    assert shielded_rows(q[0], p[0], 0.6) == 0
    with pytest.raises(ValueError, match=r"q_values \(2, 3\) and p_unsafe \(3,\)"):
        shielded_rows(q, p[0], 0.02)


def test_a_penalty_makes_the_policy_pay_for_the_critics_doubt_among_the_rows_let_through():
    q = np.array([[5.0, 4.8, 1.0], [5.0, 4.0, 1.0]])
    p = np.array([[0.01, 0.0, 0.0], [0.01, 0.0, 0.0]])
    np.testing.assert_array_equal(shielded_rows(q, p, 0.02), [0, 0])  # the policy's order
    # 30 x 0.01 = 0.3: row 0 falls below row 1 in the first scene, not in the second
    np.testing.assert_array_equal(shielded_rows(q, p, 0.02, penalty=30.0), [1, 0])
    # where no row passes, the least unsafe, whatever the penalty
    assert shielded_rows(q[0], p[0], 0.005, penalty=30.0) in (1, 2)
    with pytest.raises(ValueError, match="penalty must be a number >= 0, got -1"):
        shielded_rows(q, p, 0.02, penalty=-1.0)


def test_the_label_is_a_dear_payoff_or_a_collision():
    q = np.array([[0.2, 1.5, 0.7]])
    np.testing.assert_array_equal(unsafe_rows(q), [[False, True, False]])
    np.testing.assert_array_equal(
        unsafe_rows(q, np.array([[False, False, True]])), [[False, True, True]]
    )
    # for both cars: a crossing into the other car's safety zone is unsafe too
    np.testing.assert_array_equal(
        unsafe_rows(q, None, np.array([[3.0, 0.0, 0.0]])), [[True, True, False]]
    )


def _critic(threshold: float = 0.02) -> SafetyCritic:
    rng = np.random.default_rng(0)
    w = (rng.normal(size=(4, 8)).astype(np.float32), rng.normal(size=(8, 3)).astype(np.float32))
    b = (rng.normal(size=8).astype(np.float32), rng.normal(size=3).astype(np.float32))
    return SafetyCritic(w, b, threshold, {"scenes": 1})


def test_the_critic_is_an_mlp_of_sigmoids_and_round_trips_through_its_spec():
    c = _critic()
    x = np.random.default_rng(1).normal(size=(5, 4)).astype(np.float32)
    h = np.maximum(x @ c.weights[0] + c.biases[0], 0)
    expected = 1 / (1 + np.exp(-(h @ c.weights[1] + c.biases[1])))
    np.testing.assert_allclose(c.unsafe_probability(x), expected, rtol=1e-5)
    np.testing.assert_allclose(c.unsafe_probability(x[0]), expected[0], rtol=1e-5)
    again = SafetyCritic.from_spec(c.spec())
    np.testing.assert_array_equal(again.unsafe_probability(x), c.unsafe_probability(x))
    assert again.threshold == 0.02 and again.info == {"scenes": 1} and again.penalty == 0.0
    assert SafetyCritic.from_spec(None) is None
    import dataclasses

    paid = SafetyCritic.from_spec(dataclasses.replace(c, penalty=30.0).spec())
    assert paid.penalty == 30.0
    x4 = np.random.default_rng(2).normal(size=(50, 4)).astype(np.float32)
    q = np.random.default_rng(3).normal(size=(50, 3))
    p = c.unsafe_probability(x4)
    np.testing.assert_array_equal(paid.shield(q, x4), shielded_rows(q, p, 0.02, 30.0))
    spec = c.spec()
    del spec["penalty"]  # a critic saved before the penalty existed plays the policy's order
    assert SafetyCritic.from_spec(spec).penalty == 0.0


def test_bad_critics_are_named():
    c = _critic()
    with pytest.raises(ValueError, match=r"threshold must be in \(0, 1\], got 0.0"):
        SafetyCritic(c.weights, c.biases, 0.0, {})
    with pytest.raises(ValueError, match="layer 1 takes 3 inputs, layer 0 gives 8"):
        SafetyCritic((c.weights[0], c.weights[0][:3, :3]), (c.biases[0], c.biases[1]), 0.1, {})
    with pytest.raises(ValueError, match="penalty must be a number >= 0, got 'much'"):
        SafetyCritic(c.weights, c.biases, 0.1, {}, penalty="much")
    with pytest.raises(ValueError, match=r"needs \['biases'\]"):
        SafetyCritic.from_spec({"weights": [], "threshold": 0.1})
    with pytest.raises(ValueError, match="the critic takes 4 inputs, got 2"):
        c.unsafe_probability(np.zeros(2))


def test_a_fitted_critic_learns_a_separable_label_the_same_way_twice():
    from baselines.safety_critic import fit_critic

    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, size=(2000, 3)).astype(np.float32)
    unsafe = np.stack([x[:, 0] > 0, x[:, 1] > 0.5], axis=1)  # two rows
    c = fit_critic(x, unsafe, hidden=(32, 32), epochs=30, seed=3)
    again = fit_critic(x, unsafe, hidden=(32, 32), epochs=30, seed=3)
    np.testing.assert_array_equal(c.weights[0], again.weights[0])
    test = rng.uniform(-1, 1, size=(500, 3)).astype(np.float32)
    truth = np.stack([test[:, 0] > 0, test[:, 1] > 0.5], axis=1)
    assert np.mean((c.unsafe_probability(test) > 0.5) == truth) > 0.95
    with pytest.raises(ValueError, match=r"obs \(N, d\) and unsafe \(N, K\) expected"):
        fit_critic(x, unsafe[:10])


def test_a_shielded_dqn_plays_only_rows_its_critic_allows(tmp_path):
    from stable_baselines3 import DQN, PPO

    from agents.sb3_agent import SB3Agent
    from baselines.safety_critic import attach

    env = gymnasium.make("gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal")
    n = env.action_space.n
    DQN("MlpPolicy", env, seed=0).save(tmp_path / "dqn.zip")
    # a critic that refuses every row but the last: constant outputs from its biases
    w = (np.zeros((16, 4), np.float32), np.zeros((4, n), np.float32))
    bias = np.full(n, 10.0, np.float32)
    bias[-1] = -10.0
    critic = SafetyCritic(w, (np.zeros(4, np.float32), bias), 0.02, {})
    shielded = attach(tmp_path / "dqn.zip", critic, tmp_path / "shielded.zip")
    agent = SB3Agent(shielded)
    plain = SB3Agent(tmp_path / "dqn.zip")
    assert agent.safety is not None and plain.safety is None
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        assert agent.act(obs, info) == n - 1
    with pytest.raises(ValueError, match="the critic scores 3 rows, the model has"):
        attach(tmp_path / "dqn.zip", _critic(), tmp_path / "bad.zip")
    with pytest.raises(ValueError, match=r"must end in \.zip"):
        attach(tmp_path / "dqn.zip", critic, tmp_path / "bad.pkl")
    # a critic on another algorithm's model is refused when played
    ppo = PPO("MlpPolicy", env, n_steps=64)
    ppo.safety_critic = critic.spec()
    ppo.save(tmp_path / "ppo.zip")
    with pytest.raises(ValueError, match="shields a DQN of as many actions, not a PPO"):
        SB3Agent(tmp_path / "ppo.zip")
