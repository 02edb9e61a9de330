"""Fast mode: the pool game, then alternating best responses from its ranked equilibria.

1. *Pool game* (:mod:`agents.gtp.pool`): every pure equilibrium of the pool
   (nominal waypoints x cruise speeds x waits) exactly, ranked by a rule that
   depends on the scene alone.
2. *Refinement* (:func:`refine`): alternating best responses (eqs. 3.a, 3.b), each
   a batched pattern search over the full 6-D strategy
   (:func:`agents.gtp.search.local_best_response`), until neither player improves
   by more than ``tol``: a generalized Nash equilibrium (eq. 4), its gap J (eq. 5)
   the sum of the last improvements.

Warm-started (receding horizon), the refinement starts from the last equilibrium and
the pool game is skipped unless that does not converge. Deterministic: fixed search
directions, no seed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.gtp.config import SolverConfig
from agents.gtp.game import OTHER, Game
from agents.gtp.pool import pool_equilibria, pool_strategies
from agents.gtp.search import local_best_response
from gtp_env.config import AGENTS
from gtp_env.model.rollout import Trajectory


def refine(
    game: Game,
    cfg: SolverConfig,
    se: np.ndarray,
    so: np.ndarray,
    step: float,
    pools: dict[str, tuple[np.ndarray, Trajectory | None]] | None,
    iters: int | None = None,
    n_starts: int | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[str, float], int]:
    """Alternating best responses (opponent, then ego) until a round in which neither moves.

    Each search tries the player's whole pool first (a better basin is taken), then
    refines locally. A player moves only when it gains more than ``tol``, so in the last
    round each gain was measured against the other's final strategy: the returned gaps
    are those of the returned pair (eq. 5). When ``max_rounds`` ends first, one more
    round measures the gaps without moving. ``n_starts`` (default ``search_starts``) and
    ``step`` are each player's starts and initial step in its first search; its later
    searches, from its own last best response, run ``later_starts`` from ``later_step``.
    """
    n_starts = n_starts or cfg.search_starts
    strat = {"ego": se, "opponent": so}
    gaps = {"ego": np.inf, "opponent": np.inf}
    searched = {"ego": False, "opponent": False}

    def best_response(agent: str) -> tuple[np.ndarray, float]:
        other = game.rollout(OTHER[agent], strat[OTHER[agent]])
        later, searched[agent] = searched[agent], True
        best, q, q0 = local_best_response(
            game,
            agent,
            strat[agent],
            other,
            iters=iters or cfg.search_iters,
            step=min(step, max(cfg.later_step, cfg.search_min_step)) if later else step,
            min_step=cfg.search_min_step,
            race_step=cfg.race_step,
            pool=None if pools is None else pools[agent],
            n_starts=min(n_starts, cfg.later_starts) if later else n_starts,
        )
        return best, max(q0 - q, 0.0)

    rounds = 0
    converged = False
    for rounds in range(1, cfg.max_rounds + 1):  # noqa: B007 (read after the loop)
        moved = False
        for agent in ("opponent", "ego"):
            best, gaps[agent] = best_response(agent)
            if gaps[agent] > cfg.tol:
                strat[agent], moved = best, True
            if game.out_of_time():
                break
        if game.out_of_time():
            break
        if not moved:
            converged = True
            break
    if not converged and not game.out_of_time():
        for agent in ("opponent", "ego"):
            _, gaps[agent] = best_response(agent)
    return strat["ego"], strat["opponent"], gaps, rounds


def solve_fast(
    game: Game, cfg: SolverConfig, warm: tuple[np.ndarray, np.ndarray] | None
) -> dict[str, Any]:
    """Pool game, then refinement of the ranked candidates until one converges.

    Warm-started, it first refines the previous equilibrium alone (one search start,
    ``warm_step``, the pools tried first so that a better basin is still seen); only if
    that does not converge does it solve cold.

    Args:
        game: the scene's evaluations; cfg: the solver settings.
        warm: the previous equilibrium's (ego, opponent) strategies, each (6,), or None
            (a cold solve).

    Returns:
        ``{"ego", "opponent", "gaps", "J", "iterations", "info"}``.
    """
    info: dict[str, Any] = {}
    strategies = {agent: pool_strategies(game, agent, cfg) for agent in AGENTS}
    if warm is not None:  # the pools are tried in each search, rolled out as needed
        se, so, gaps, rounds = refine(
            game,
            cfg,
            warm[0],
            warm[1],
            cfg.warm_step,
            {a: (strategies[a], None) for a in AGENTS},
            iters=cfg.warm_iters,
            n_starts=1,
        )
        J = float(sum(gaps.values()))
        if J <= cfg.tol or game.out_of_time():
            return {
                "ego": se,
                "opponent": so,
                "gaps": gaps,
                "J": J,
                "iterations": rounds,
                "info": {"warm": True},
            }
        info["warm_fallback"] = True
    pools = {a: (strategies[a], game.rollout(a, strategies[a])) for a in AGENTS}
    starts = pool_equilibria(game, cfg, pools)
    info["pool_J"] = [round(j, 6) for _, _, j in starts[:3]]
    best = None
    for order, (se, so, _) in enumerate(starts[: cfg.max_candidates]):
        se, so, gaps, rounds = refine(game, cfg, se, so, cfg.search_step, pools)
        J = float(sum(gaps.values()))
        key = (J > cfg.tol, J, order)  # the first converged candidate in rank order wins
        if best is None or key < best[0]:
            best = (
                key,
                {
                    "ego": se,
                    "opponent": so,
                    "gaps": gaps,
                    "J": J,
                    "iterations": rounds,
                    "candidate": order,
                },
            )
        if J <= cfg.tol or game.out_of_time():
            break
    out = best[1]
    info["candidate"] = out.pop("candidate")
    out["info"] = info
    return out
