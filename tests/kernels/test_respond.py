"""The solver's inner loop (:mod:`gtp_env.kernels.respond`) against the model's own road.

:func:`gtp_env.model.payoff.strategy_payoffs_against` goes from paths and speed-plan
inputs to Q in two compiled calls; the model goes through the rollout
(:func:`gtp_env.model.scene.rollout_agent`), :func:`gtp_env.model.payoff.payoff_against`
and :func:`gtp_env.model.payoff.payoff_lower_bound`. The two must agree to the last bit
where Q is computed, and a pruned row must carry a value between its threshold and Q.
"""

from __future__ import annotations

import numpy as np
import pytest

from gtp_env.config import load_scenario
from gtp_env.model.paths import build_paths
from gtp_env.model.payoff import payoff_against, payoff_lower_bound, strategy_payoffs_against
from gtp_env.model.scene import (
    Scene,
    VehicleState,
    committed,
    initial_scene,
    plan_agent,
    rollout_agent,
)
from gtp_env.model.strategy import TAU, V_C, WAYPOINTS, action_to_strategy, agent_bounds

CFG = load_scenario("default")
OTHER = {"ego": "opponent", "opponent": "ego"}


def _case(scene: Scene, agent: str, seed: int, n: int = 48):
    rng = np.random.default_rng(seed)
    low, high = agent_bounds(CFG, agent)
    strategies = action_to_strategy(rng.uniform(-1, 1, (n, 6)), low, high)
    strategies[: n // 6, TAU] = 0.0  # no wait
    strategies[n // 6 : n // 3] = scene.nominal(agent)  # near the lane centre, varied speeds
    strategies[n // 6 : n // 3, V_C] = rng.uniform(low[V_C], high[V_C], n // 6)
    o_low, o_high = agent_bounds(CFG, OTHER[agent])
    other_s = action_to_strategy(rng.uniform(-1, 1, (1, 6)), o_low, o_high)
    if seed % 2:
        other_s = scene.nominal(OTHER[agent])[None]  # the other on its lane, at its speed
    other = rollout_agent(scene, OTHER[agent], other_s)
    s = committed(scene, agent, strategies)
    paths = build_paths(CFG.player(agent).route, s[:, WAYPOINTS], CFG.road.lane_width, CFG.road.R)
    return s, other, paths


SCENES = [initial_scene(CFG, seed) for seed in range(4)] + [
    # committed waypoints, a vehicle waiting at its line, one past the box
    Scene(CFG, VehicleState(3.0, 4.0, (0.4, 83.8, -5.0, 85.25)), VehicleState(-30.0, 13.0), 2.0),
    Scene(CFG, VehicleState(-2.45, 0.0), VehicleState(1.0, 8.0, (1.75, 83.5, 1.75, 87.0)), 4.0),
    Scene(CFG, VehicleState(40.0, 10.0, (0.4, 83.8, -5.0, 85.25)), VehicleState(-5.0, 0.0), 6.0),
]


@pytest.mark.parametrize("agent", ["ego", "opponent"])
@pytest.mark.parametrize("k", range(len(SCENES)))
def test_equals_the_model_to_the_last_bit(agent, k):
    """Without thresholds, every row's Q is the model's; with them, the rows computed are
    exactly those whose lower bound is under the threshold, with the model's Q, and every
    other row carries a value in [threshold, lower bound]."""
    scene = SCENES[k]
    s, other, paths = _case(scene, agent, seed=k)
    st = scene.vehicle(agent)
    exact_q = payoff_against(agent, rollout_agent(scene, agent, s), other, CFG)
    plan = plan_agent(scene, agent, s)
    bound = payoff_lower_bound(
        plan.v, plan.paths.max_abs_kappa, plan.paths.feasible, CFG.player(agent).vehicle, CFG
    )
    assert np.all(bound <= exact_q)
    q, exact = strategy_payoffs_against(agent, paths, s[:, V_C], s[:, TAU], st.s, st.v, other, CFG)
    assert exact.all()
    np.testing.assert_array_equal(q, exact_q)
    rng = np.random.default_rng(k)
    for quantile in (0.1, 0.5, 0.9):
        above = np.quantile(exact_q, quantile) + rng.uniform(-0.02, 0.02, len(s))
        q, exact = strategy_payoffs_against(
            agent, paths, s[:, V_C], s[:, TAU], st.s, st.v, other, CFG, above
        )
        np.testing.assert_array_equal(exact, bound < above)
        np.testing.assert_array_equal(q[exact], exact_q[exact])
        assert np.all((q[~exact] >= above[~exact]) & (q[~exact] <= bound[~exact]))


def test_a_threshold_no_row_reaches_evaluates_none():
    """Thresholds under every lower bound: no row is evaluated further, each carries a bound."""
    scene = SCENES[0]
    s, other, paths = _case(scene, "ego", seed=3)
    st = scene.ego
    q, exact = strategy_payoffs_against(
        "ego", paths, s[:, V_C], s[:, TAU], st.s, st.v, other, CFG, np.full(len(s), -1.0)
    )
    assert not exact.any() and np.all(q >= -1.0)
