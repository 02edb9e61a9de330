"""The pool game: a finite game on strategy pools, solved exactly by its payoff bimatrix.

Both players' pools are rolled out once; the payoff bimatrix of the pool (eq. 15
for every pair) gives the Nikaido-Isoda gap (eq. 5) of every joint pure strategy,
hence every pure equilibrium of the pool exactly (J = 0). Fast mode starts its
refinement from the pool's best pairs (:func:`pool_equilibria`), and a lattice
solve (``solve(scene, lattice=...)``) is the pool game alone (:func:`solve_lattice`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from agents.gtp.config import SolverConfig
from agents.gtp.game import Game
from gtp_env.config import AGENTS
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.rollout import Trajectory
from gtp_env.model.strategy import SPEED_PLAN, STRATEGY_DIM, TAU, V_C, WAYPOINTS

_POOLS: dict[tuple, np.ndarray] = {}


def pool_strategies(game: Game, agent: str, cfg: SolverConfig) -> np.ndarray:
    """Pool strategies: nominal waypoints x cruise speeds x waits, shape (P, 6), read-only
    (kept per nominal waypoints, box and pool settings: every solve asks for them)."""
    low, high = game.bounds[agent]
    base = game.scene.nominal(agent)
    key = (
        base[WAYPOINTS].tobytes(),
        low.tobytes(),
        high.tobytes(),
        cfg.pool_speeds,
        tuple(cfg.pool_waits),
    )
    pool = _POOLS.get(key)
    if pool is not None:
        return pool
    speeds = np.linspace(low[V_C], high[V_C], cfg.pool_speeds)
    waits = np.array([w for w in cfg.pool_waits if low[TAU] <= w <= high[TAU]])
    grid = np.array([(v, w) for w in waits for v in speeds])
    pool = np.tile(base, (len(grid), 1))
    pool[:, SPEED_PLAN] = grid
    pool.flags.writeable = False
    if len(_POOLS) >= 256:  # a bounded cache: start over
        _POOLS.clear()
    _POOLS[key] = pool
    return pool


def rank_key(J: float, q_sum: float, order: int, tol: float) -> tuple:
    """Selection rule (scene-only): lowest J (to tol), then lowest Q^v + Q^o, then fixed order."""
    return (round(J / tol) if np.isfinite(J) else np.inf, q_sum, order)


def pool_equilibria(
    game: Game, cfg: SolverConfig, pools: dict[str, tuple[np.ndarray, Trajectory]]
) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Pure equilibria of the pool bimatrix (or its lowest-J pairs), ranked by the rule."""
    trajs = {a: pools[a][1] for a in AGENTS}
    pools = {a: pools[a][0] for a in AGENTS}
    pay = payoff_matrix(trajs["ego"], trajs["opponent"], game.cfg)
    game.evaluations += pay.min_gtc.size
    qe, qo = pay.ego.Q, pay.opponent.Q
    J = (qe - qe.min(axis=0, keepdims=True)) + (qo - qo.min(axis=1, keepdims=True))  # eq. 5
    flat = np.argsort(J, axis=None, kind="stable")[:8]
    ranked = sorted(
        (rank_key(J.flat[f], qe.flat[f] + qo.flat[f], int(f), cfg.tol), int(f)) for f in flat
    )
    out = []
    for _, f in ranked:
        i, j = np.unravel_index(f, J.shape)
        out.append((pools["ego"][i].copy(), pools["opponent"][j].copy(), float(J[i, j])))
    return out


def check_lattice(lattice: Any) -> dict[str, np.ndarray]:
    """``{"ego": (K, 6), "opponent": (L, 6)}`` finite strategies (K, L >= 1), as float arrays.

    Raises:
        ValueError: not such a mapping.
    """
    if not isinstance(lattice, Mapping) or set(lattice) != set(AGENTS):
        raise ValueError(f"lattice must map {list(AGENTS)} to (K, 6) strategies, got {lattice!r}")
    out = {}
    for agent in AGENTS:
        try:
            s = np.atleast_2d(np.asarray(lattice[agent], dtype=np.float64))
        except (TypeError, ValueError) as err:
            raise ValueError(f"lattice[{agent!r}] must be numeric (K, 6) strategies") from err
        if s.ndim != 2 or s.shape[1] != STRATEGY_DIM or s.shape[0] < 1 or not np.isfinite(s).all():
            raise ValueError(
                f"lattice[{agent!r}] must be finite strategies of shape (K, 6) with K >= 1, "
                f"got shape {s.shape}"
            )
        out[agent] = s
    return out


def solve_lattice(game: Game, cfg: SolverConfig, lattice: dict[str, np.ndarray]) -> dict[str, Any]:
    """The pool game on given strategy lattices, without refinement (exact on the lattice)."""
    pools = {}
    for agent in AGENTS:
        low, high = game.bounds[agent]
        strategies = np.clip(np.atleast_2d(np.asarray(lattice[agent], dtype=np.float64)), low, high)
        pools[agent] = (strategies, game.rollout(agent, strategies))
    se, so, J = pool_equilibria(game, cfg, pools)[0]
    return {
        "ego": se,
        "opponent": so,
        "J": J,
        "gaps": {"lattice": J},
        "iterations": 0,
        "info": {"lattice": True},
    }
