"""The paper's literal 4-D game (``strategy_space: waypoints``): the scenario, the env, the
solver and the certificate all play it."""

from __future__ import annotations

import numpy as np
import pytest

import gtp_env
from agents import equilibrium_gap, solve
from gtp_env.config import ConfigError, load_scenario, scenario_from_dict
from gtp_env.model.scene import initial_scene
from gtp_env.model.strategy import SPEED_PLAN, TAU, V_C, agent_bounds


@pytest.fixture(scope="module")
def cfg4():
    return load_scenario("case1", strategy_space="waypoints")


def test_the_4d_game_pins_the_speed_plan_to_the_nominal_cruise(cfg4):
    six = load_scenario("case1")
    assert six.strategy_space == "waypoints+speed"
    for agent in ("ego", "opponent"):
        low, high = agent_bounds(cfg4, agent)
        speed = cfg4.player(agent).speed.low
        assert low[V_C] == high[V_C] == speed
        assert low[TAU] == high[TAU] == 0.0
        low6, high6 = agent_bounds(six, agent)
        np.testing.assert_array_equal(low[:V_C], low6[:V_C])  # the waypoint box is unchanged
        np.testing.assert_array_equal(high[:V_C], high6[:V_C])
        np.testing.assert_array_equal(initial_scene(cfg4, 0).nominal(agent),
                                      initial_scene(six, 0).nominal(agent))  # fmt: skip
    assert scenario_from_dict(cfg4.to_dict()) == cfg4


def test_bad_strategy_spaces_are_refused():
    with pytest.raises(ConfigError, match=r"scenario.strategy_space must be one of"):
        load_scenario("case1", strategy_space="4d")
    # the default scenario samples its initial speeds: there is no one nominal cruise
    with pytest.raises(ConfigError, match=r"scenario.ego.speed must be one number"):
        load_scenario("default", strategy_space="waypoints")


def test_the_env_ignores_the_speed_entries_of_an_action(cfg4):
    """Two actions that differ only in their v_c and tau entries play the same strategy
    (cruise at 13 m/s, no wait) and get the same rewards."""
    rewards, strategies = [], []
    base = np.array([0.2, -0.3, 0.1, 0.4, 0.0, 0.0], dtype=np.float32)
    for speed_plan in ((-1.0, 1.0), (1.0, -1.0)):
        env = gtp_env.parallel_env(cfg4, mode="one_shot")
        env.reset(seed=0)
        acts = {}
        for agent in ("ego", "opponent"):
            a = base.copy()
            a[SPEED_PLAN] = speed_plan
            acts[agent] = a
        _, rew, _, _, infos = env.step(acts)
        rewards.append(rew)
        strategies.append({a: np.asarray(infos[a]["strategy"]) for a in acts})
        env.close()
    assert rewards[0] == rewards[1]
    for agent in ("ego", "opponent"):
        np.testing.assert_array_equal(strategies[0][agent], strategies[1][agent])
        assert strategies[0][agent][V_C] == 13.0 and strategies[0][agent][TAU] == 0.0


def test_the_solver_and_the_certificate_play_the_4d_game(cfg4):
    """Regression: the certificate's grid of waits began at 0.1 s, outside a box whose
    waits are [0, 0], and raised; now both searches stay in the 4-D game."""
    scene = initial_scene(cfg4, 0)
    eq = solve(scene, mode="reference", swarm=4, iters=2, inner_swarm=6, inner_iters=3)
    for agent in ("ego", "opponent"):
        s = eq.strategy(agent)
        assert s[V_C] == 13.0 and s[TAU] == 0.0
    cert = equilibrium_gap(scene, eq.ego, eq.opponent, budget=64)
    for agent in ("ego", "opponent"):
        assert cert.best_response[agent][V_C] == 13.0
        assert cert.best_response[agent][TAU] == 0.0
