"""The shield's fallback where the critic refuses every row: the lowest p, or the pool game's
equilibrium read from the scene."""

from __future__ import annotations

import dataclasses

import gymnasium
import numpy as np
import pytest

import gtp_env  # noqa: F401  (registers the envs)
from agents.fallback import (
    FALLBACKS,
    check_fallback,
    fallback_row,
    pool_equilibrium_row,
    predicted_opponent,
)
from agents.safety import SafetyCritic
from gtp_env import initial_scene, load_scenario
from gtp_env.envs.lattice import build_lattice
from gtp_env.model.scene import VehicleState, evaluate

# the shipped one-shot models' waypoint sets, four speeds, no wait: rows 0-3 and 4-7
LATTICE = {
    "waypoints": [[0.4, 3.9, -4.5, 5.8], [0.4, 3.9, -6.0, 5.8]],
    "v_c": [4.0, 7.0, 10.0, 13.0],
    "tau": [0.0],
}


def _scene(ego: tuple[float, float], opponent: tuple[float, float]):
    """The default scenario with the ego and the other car at (s [m], v [m/s])."""
    base = initial_scene(load_scenario("default"), 0)
    return dataclasses.replace(base, ego=VehicleState(*ego), opponent=VehicleState(*opponent))


def test_the_pool_equilibrium_yields_to_a_car_predicted_to_go_first_and_goes_before_a_late_one():
    rows = build_lattice(load_scenario("default"), "ego", LATTICE)
    # a fallback scene of base seed 33 (ego 12.8 m/s at 41 m, the other car 9.1 m/s at 81 m):
    # the pool game has the other car go first at full speed; the fastest row collides
    scene = _scene((-41.0, 12.8), (-80.7, 9.1))
    other = predicted_opponent(scene)
    assert other[4] == pytest.approx(13.0) and other[5] == 0.0  # v_c [m/s], tau [s]
    pick = pool_equilibrium_row(scene, rows)
    assert pick == 4  # the second waypoint set at 4 m/s
    pay, _, _ = evaluate(scene, rows[[pick, 7]], other[None])
    assert not pay.collision[0, 0] and pay.ego.Q[0, 0] < 1.0
    assert pay.collision[1, 0]
    # the ego 20 m from its line at 12 m/s, the other car 90 m away at 6 m/s: it goes first
    assert pool_equilibrium_row(_scene((-20.0, 12.0), (-90.0, 6.0)), rows) == 7


def test_min_p_is_the_old_rule_and_scene_rules_need_the_scene():
    p = np.array([0.3, 0.02, 0.5])
    assert fallback_row("min_p", p) == 1
    with pytest.raises(ValueError, match=r"the 'pool_equilibrium' fallback needs the scene"):
        fallback_row("pool_equilibrium", p)
    rows = build_lattice(load_scenario("default"), "ego", LATTICE)
    with pytest.raises(ValueError, match="8 lattice rows for a critic of 3 rows"):
        fallback_row("pool_equilibrium", p, _scene((-41.0, 12.8), (-80.7, 9.1)), rows)
    with pytest.raises(
        ValueError, match=r"fallback must be one of \['min_p', 'pool_equilibrium'\]"
    ):
        check_fallback("lowest_p")
    assert check_fallback("pool_equilibrium") == "pool_equilibrium" and FALLBACKS[0] == "min_p"


def _refusing_critic(n: int, fallback: str = "min_p") -> SafetyCritic:
    """A critic that refuses every row (constant p from its biases), the last least."""
    w = (np.zeros((16, 4), np.float32), np.zeros((4, n), np.float32))
    bias = np.full(n, 10.0, np.float32)
    bias[-1] = 9.0
    return SafetyCritic(w, (np.zeros(4, np.float32), bias), 0.005, {}, fallback=fallback)


def test_the_fallback_is_part_of_the_critics_spec_and_old_specs_keep_the_lowest_p():
    c = _refusing_critic(3, "pool_equilibrium")
    assert SafetyCritic.from_spec(c.spec()).fallback == "pool_equilibrium"
    old = _refusing_critic(3).spec()
    del old["fallback"]  # a critic saved before the field existed
    assert SafetyCritic.from_spec(old).fallback == "min_p"
    with pytest.raises(ValueError, match=r"fallback must be one of .*, got 'lowest'"):
        SafetyCritic.from_spec({**old, "fallback": "lowest"})
    assert c.refuses_all(c.unsafe_probability(np.zeros(16))) is True
    np.testing.assert_array_equal(c.refuses_all(np.array([[0.1, 0.01], [0.1, 0.001]])), [1, 0])


def test_a_shielded_dqn_plays_its_fallback_from_the_scene(tmp_path):
    from stable_baselines3 import DQN

    from agents.sb3_agent import SB3Agent
    from baselines.safety_critic import attach, set_fallback

    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0",
        opponent="nominal",
        lattice={"ego": LATTICE},
    )
    n = env.action_space.n
    model = DQN("MlpPolicy", env, seed=0)
    model.lattice = {"ego": LATTICE}  # as baselines.train stores it
    model.save(tmp_path / "dqn.zip")
    spec = _refusing_critic(n).spec()
    del spec["fallback"]  # as the shipped models were saved
    old = attach(tmp_path / "dqn.zip", SafetyCritic.from_spec(spec), tmp_path / "old.zip")
    new = set_fallback(old, "pool_equilibrium", tmp_path / "new.zip")
    agent, old_agent = SB3Agent(new), SB3Agent(old)
    assert agent.safety.fallback == "pool_equilibrium" and agent.needs_scene
    assert old_agent.safety.fallback == "min_p" and not old_agent.needs_scene
    rows = env.unwrapped.lattice("ego")
    picks = set()
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        assert old_agent.act(obs, info) == n - 1  # the lowest p
        picks.add(agent.act(obs, info))
        assert agent.act(obs, info) == pool_equilibrium_row(info["scene"], rows)
    assert picks != {n - 1}
    with pytest.raises(ValueError, match=r"the 'pool_equilibrium' fallback needs info\['scene'\]"):
        agent.act(obs, {"agent": "ego"})
    # the override at load time, checked
    assert SB3Agent(old, fallback="pool_equilibrium").act(obs, info) == agent.act(obs, info)
    with pytest.raises(ValueError, match="fallback must be one of"):
        SB3Agent(old, fallback="nearest")
    with pytest.raises(ValueError, match="needs a safety critic"):
        SB3Agent(tmp_path / "dqn.zip", fallback="min_p")
    with pytest.raises(ValueError, match="has no safety critic"):
        set_fallback(tmp_path / "dqn.zip", "min_p", tmp_path / "x.zip")


# env seeds of validation scenes (tables of base seeds 25, 33 and 35) where every critic of
# the shipped qnet_gtp refuses every row and the lowest-p row collides with gtp
OLD_FALLBACK_COLLISIONS = (2975167060, 1672986241, 3383511160)


@pytest.mark.parametrize("seed", OLD_FALLBACK_COLLISIONS)
def test_the_shipped_qnet_gtp_falls_back_on_the_model_and_gets_through(seed):
    """In the scenes that decided the one-shot target (docs/rl.md, "sixth stage"), the
    shipped model's critic refuses every row, its old fallback collides with gtp, and the
    shipped pool-equilibrium fallback crosses without a collision."""
    from agents.resolve import models_dir
    from agents.sb3_agent import SB3Agent

    path = models_dir() / "qnet_oneshot_vs_gtp_shielded.zip"
    agent, old = SB3Agent(path), SB3Agent(path, fallback="min_p")
    assert agent.safety.fallback == "pool_equilibrium"
    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0",
        opponent="gtp",
        lattice={"ego": agent.lattice_spec} if agent.lattice_spec else None,
    )
    outcomes = {}
    for label, player in (("new", agent), ("old", old)):
        obs, info = env.reset(seed=seed)
        assert player.safety.refuses_all(player.safety.unsafe_probability(obs))
        _, _, _, _, end = env.step(player.act(obs, info))
        outcomes[label] = end
    assert outcomes["old"]["collision"] and not outcomes["new"]["collision"]
