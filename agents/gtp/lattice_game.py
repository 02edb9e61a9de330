"""The finite game on strategy lattices, enumerated exactly (a cross-check of the solver).

Both players' lattice strategies are rolled out once and the bimatrix of
payoffs (costs Q, eq. 15) is computed in one call. Pure equilibria are found
by enumeration (each strategy a best response to the other, eq. 4); mixed
ones with nashpy's support enumeration (nashpy maximizes, so it gets -Q).
"""

from __future__ import annotations

import numpy as np

from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import Scene, rollout_agent


def bimatrix(
    scene: Scene, ego_lattice: np.ndarray, opponent_lattice: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Cost matrices ``(Q_ego, Q_opponent)``, each (K, L), of the lattice game from ``scene``."""
    ego = rollout_agent(scene, "ego", ego_lattice)
    opp = rollout_agent(scene, "opponent", opponent_lattice)
    pay = payoff_matrix(ego, opp, scene.config)
    return pay.ego.Q.copy(), pay.opponent.Q.copy()


def pure_equilibria(A: np.ndarray, B: np.ndarray, tol: float = 1e-12) -> list[tuple[int, int]]:
    """All pure equilibria ``(i, j)`` of the cost bimatrix: ``A[i, j] = min_k A[k, j]`` and
    ``B[i, j] = min_l B[i, l]``."""
    best_rows = A <= A.min(axis=0, keepdims=True) + tol
    best_cols = B <= B.min(axis=1, keepdims=True) + tol
    return [tuple(int(v) for v in ij) for ij in np.argwhere(best_rows & best_cols)]


def mixed_equilibria(
    A: np.ndarray, B: np.ndarray, limit: int = 20
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Up to ``limit`` equilibria (mixed strategies of both) by nashpy's support enumeration."""
    import itertools

    import nashpy

    game = nashpy.Game(-A, -B)
    return list(itertools.islice(game.support_enumeration(), limit))
