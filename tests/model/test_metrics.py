"""Episode summaries (gtp_env.model.metrics)."""

from __future__ import annotations

import numpy as np
import pytest

from agents import SolverConfig, solve
from gtp_env.config import load_scenario
from gtp_env.model.metrics import GAP_TIE, episode_summary
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import initial_scene, rollout_agent


def test_first_instant_of_the_smallest_gap_ignores_rounding_on_a_plateau() -> None:
    """Regression: in case 2 the cars pass side by side at a constant 1.6 m for 0.75 s;
    the reported instant of the smallest gap was whichever instant the last bits of the
    gaps made smallest (5.45 s with one GTC kernel, 5.30 s with another). It is now the
    first instant of the plateau, whatever the rounding."""
    cfg = load_scenario("case2")
    scene = initial_scene(cfg)
    eq = solve(scene, SolverConfig())
    ego, opp = rollout_agent(scene, "ego", eq.ego), rollout_agent(scene, "opponent", eq.opponent)
    summary = episode_summary(ego, opp, payoff_matrix(ego, opp, cfg), cfg)
    assert summary["min_gtc"] == pytest.approx(1.6, abs=1e-9)
    # nudge the ego by far less than GAP_TIE: the first plateau instant stays
    nudged = rollout_agent(scene, "ego", eq.ego)
    nudged.x[0] += np.linspace(0.0, 1e-13, nudged.x.shape[1])[::-1]
    again = episode_summary(nudged, opp, payoff_matrix(nudged, opp, cfg), cfg)
    assert again["t_min_gtc"] == summary["t_min_gtc"]
    t = ego.t
    plateau = t[np.abs(np.array(_gaps(ego, opp)) - summary["min_gtc"]) <= GAP_TIE]
    assert summary["t_min_gtc"] == float(plateau[0]) and plateau.size > 5


def _gaps(ego, opp):
    from gtp_env.geometry import gap_to_collision_poses

    ve, vo = ego.vehicle, opp.vehicle
    return gap_to_collision_poses(
        ego.x[0],
        ego.y[0],
        np.cos(ego.theta[0]),
        np.sin(ego.theta[0]),
        ve.length,
        ve.width,
        opp.x[0],
        opp.y[0],
        np.cos(opp.theta[0]),
        np.sin(opp.theta[0]),
        vo.length,
        vo.width,
    )
