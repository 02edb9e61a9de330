"""A player's payoff from its terms (eqs. 13, 15, 16): the one copy of the assembly.

:func:`assemble` is the formula; the model's batched payoff
(:func:`gtp_env.model.payoff.payoff_matrix`, through :func:`assemble_player`) and the
payoff of an executed pair (:func:`gtp_env.model.payoff.ExecutedPayoff`, through
:func:`assemble_pair`) both call it, so a change of the payoff is one edit here. The
safety indicator ``I_safe`` of eq. 9 comes in computed
(:func:`gtp_env.model.payoff.safety_indicator`).

Weights (:data:`WEIGHTS` order): ``w_safe``, ``w_eff``, ``penalty_lambda``,
``infeasible_violation``.
"""

from __future__ import annotations

from gtp_env.kernels import njit

WEIGHTS = ("w_safe", "w_eff", "penalty_lambda", "infeasible_violation")
"""Entries of the ``weights`` array of the assembly functions, in order."""
W_SAFE, W_EFF, PENALTY_LAMBDA, INFEASIBLE_VIOLATION = range(len(WEIGHTS))

OWN_ROWS = ("lane_boundary", "off_road", "curvature_excess", "infeasible", "I_eff")
"""Rows of a player's per-trajectory terms (``own`` arrays), in order."""
LANE, OFF_ROAD, CURVATURE, INFEASIBLE, I_EFF = range(len(OWN_ROWS))

OUT_ROWS = ("C", "penalty", "f", "Q")
"""What the assembly returns, in order."""
C_ROW, PENALTY_ROW, F_ROW, Q_ROW = range(len(OUT_ROWS))


@njit(inline=True)
def assemble(zone, lane, off_road, curvature, infeasible, i_safe, i_eff, weights):
    """``(C, penalty, f, Q)`` of one player (eqs. 13, 15, 16).

    Args:
        zone, lane, off_road, curvature: the positive parts of the constraint terms
            (safety zone, lane boundary, off-road, curvature excess; dimensionless).
        infeasible: the path could not be built (then C is at least
            ``infeasible_violation``).
        i_safe: safety indicator (eq. 9); i_eff: efficiency indicator (eq. 6).
        weights: :data:`WEIGHTS`.
    """
    C = max(max(zone, lane), max(off_road, curvature))
    if infeasible:
        C = max(C, weights[INFEASIBLE_VIOLATION])
    penalty = weights[PENALTY_LAMBDA] * max(C, 0.0)  # eq. 16: G(C) = lambda max(C, 0)
    f = weights[W_SAFE] * i_safe + weights[W_EFF] * i_eff  # eq. 13
    return C, penalty, f, f + penalty  # eq. 15: Q = f + G(C)


@njit
def assemble_player(zone, own, i_safe, weights, ego_rows, out):
    """One player's terms for every pair of a (N, M) game into ``out`` (4, N, M).

    Args:
        zone: (N, M) safety-zone violations of this player.
        own: (5, N) per-trajectory terms (:data:`OWN_ROWS`) of the ego when ``ego_rows``,
            else (5, M) of the opponent (the player's trajectory is the column then).
        i_safe: (N, M) safety indicator (eq. 9).
        weights: :data:`WEIGHTS`.
        out: (4, N, M), :data:`OUT_ROWS`.
    """
    n, m = zone.shape
    for i in range(n):
        for j in range(m):
            p = i if ego_rows else j
            C, penalty, f, Q = assemble(
                zone[i, j],
                own[LANE, p],
                own[OFF_ROAD, p],
                own[CURVATURE, p],
                own[INFEASIBLE, p] > 0.5,
                i_safe[i, j],
                own[I_EFF, p],
                weights,
            )
            out[C_ROW, i, j], out[PENALTY_ROW, i, j], out[F_ROW, i, j], out[Q_ROW, i, j] = (
                C,
                penalty,
                f,
                Q,
            )
