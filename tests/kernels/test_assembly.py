"""One road from a strategy to a payoff: the assembly of eqs. 9, 13, 15, 16 exists once.

The model's batched payoff and the environment's rewards both go through
``gtp_env.model.payoff.safety_indicator`` (eq. 9) and
``gtp_env.kernels.assembly.assemble`` (eqs. 13, 15, 16), so a change of either reaches
both; these tests pin that, and the assembly against the paper's formulas written out.
"""

from __future__ import annotations

import numpy as np
import pytest

import gtp_env
from gtp_env.config import load_scenario
from gtp_env.kernels import assembly
from gtp_env.model import payoff as payoff_module
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import initial_scene, rollout_agent
from gtp_env.model.strategy import action_to_strategy, agent_bounds

CFG = load_scenario("default")


def _batch(agent: str, n: int, seed: int):
    rng = np.random.default_rng(seed)
    scene = initial_scene(CFG)
    low, high = agent_bounds(CFG, agent)
    strategies = action_to_strategy(rng.uniform(-1, 1, (n, 6)), low, high)
    return rollout_agent(scene, agent, strategies)


def test_assemble_is_the_papers_formula() -> None:
    """C = max of the violations (infeasible: at least the infeasible violation),
    penalty = lambda max(C, 0) (eq. 16), f = w1 I_safe + w2 I_eff (eq. 13), Q = f + penalty
    (eq. 15)."""
    weights = np.array([0.3, 0.7, 1000.0, 10.0])
    rng = np.random.default_rng(0)
    for _ in range(200):
        zone, lane, off, curv = rng.uniform(-0.2, 0.5, 4)
        infeasible = bool(rng.integers(2))
        i_safe, i_eff = rng.uniform(0, 1, 2)
        C, penalty, f, Q = assembly.assemble.py_func(
            zone, lane, off, curv, infeasible, i_safe, i_eff, weights
        )
        want_C = max(zone, lane, off, curv, 10.0 if infeasible else -np.inf)
        assert C == want_C
        assert penalty == pytest.approx(1000.0 * max(want_C, 0.0))
        assert f == pytest.approx(0.3 * i_safe + 0.7 * i_eff)
        assert Q == pytest.approx(f + penalty)
        assert assembly.assemble(zone, lane, off, curv, infeasible, i_safe, i_eff, weights) == (
            C,
            penalty,
            f,
            Q,
        )


def test_payoff_matrix_terms_assemble_to_its_q() -> None:
    ego, opp = _batch("ego", 12, 1), _batch("opponent", 9, 2)
    pay = payoff_matrix(ego, opp, CFG)
    w = CFG.payoff
    for p in (pay.ego, pay.opponent):
        C = np.maximum.reduce([p.safety_zone, p.lane_boundary, p.off_road, p.curvature_excess])
        C = np.where(p.infeasible, np.maximum(C, w.infeasible_violation), C)
        np.testing.assert_array_equal(p.C, C)
        np.testing.assert_allclose(p.Q, w.w_safe * p.I_safe + w.w_eff * p.I_eff + p.penalty)
        np.testing.assert_allclose(p.penalty, w.penalty_lambda * np.maximum(C, 0.0))
    np.testing.assert_allclose(pay.ego.I_safe, np.exp(-pay.min_gtc / CFG.safety.g_crit))


def test_a_changed_safety_indicator_reaches_the_model_and_the_env(monkeypatch) -> None:
    """Eq. 9 is one function: replacing it changes the batched payoff, the solver's
    payoff_against and the environment's rewards alike."""
    monkeypatch.setattr(
        payoff_module, "safety_indicator", lambda min_gtc, g_crit: 0.0 * min_gtc + 0.5
    )
    ego, opp = _batch("ego", 4, 3), _batch("opponent", 3, 4)
    pay = payoff_matrix(ego, opp, CFG)
    assert (pay.ego.I_safe == 0.5).all() and (pay.opponent.I_safe == 0.5).all()
    q = payoff_module.payoff_against("ego", ego, opp.take(np.array([0])), CFG)
    np.testing.assert_array_equal(q, pay.ego.Q[:, 0])
    env = gtp_env.parallel_env(mode="one_shot")
    env.reset(seed=0)
    _, rewards, *_, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
    for agent in ("ego", "opponent"):
        terms = infos[agent]["payoff_terms"]
        assert terms["I_safe"] == 0.5
        assert rewards[agent] == -terms["Q"]
        assert terms["Q"] == pytest.approx(
            CFG.payoff.w_safe * 0.5 + CFG.payoff.w_eff * terms["I_eff"] + terms["penalty"]
        )
