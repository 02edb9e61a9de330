"""The pair terms of the payoff in numpy: the reference of the compiled pair kernel.

:func:`pair_terms_numpy` computes what :func:`gtp_env.kernels.pair.pair_terms_compiled`
computes (min GTC over the interaction window, eqs. 7-9; both safety zones, eqs. 10-12;
the collision flag), with numpy arrays and a cheap centre-distance pass that bounds each
term (inscribed circles and the 45-degree face-normal bound for the GTC, the longest
semi-axis ``max(D, rear, d)`` plus the circumradius for the ellipses: the rear semi-axis
of a nearly stopped car is longer than its ``D``), so that the exact SAT and ellipse
tests run only on the instants that can matter. :func:`gtp_env.model.payoff.payoff_matrix`
runs it with ``kernel="numpy"``.
"""

from __future__ import annotations

import numpy as np

from gtp_env.geometry import box_corners, ellipse_value, gap_to_collision_poses
from gtp_env.model.rollout import Trajectory

NO_INTERACTION_GTC = 100.0
"""Gap reported when the vehicles never occupy the conflict zone together in the horizon [m]
(**[choice: no-interaction-gtc]**: I_safe = exp(-100 / G_crit), 0 in practice; at every
shipped equilibrium the window is empty, so I_safe never shapes a decision there)."""
PAIR_CHUNK_ELEMENTS = 1 << 21
"""Pose pairs processed per chunk of ego rows (bounds the memory of the pair pass)."""


def _zone_violation(
    near: np.ndarray,
    lo: int,
    corners: np.ndarray,
    owner: Trajectory,
    D: np.ndarray,
    d: float,
    rear: float,
    *,
    ego_rows: bool,
) -> np.ndarray:
    """Positive part of the largest ellipse value (eq. 11) per pair of a chunk, (n_c, M).

    ``near`` (n_c, M, T) marks the instants where a vertex can be inside; ``owner`` is the
    player whose ellipse it is (``ego_rows``: the ego, indexed by the chunk's rows from
    ``lo``), ``corners`` the other player's box vertices (., T, 4, 2).
    """
    i, j, k = np.nonzero(near)
    if not i.size:
        return np.zeros(near.shape[:2])
    gi = i + lo
    own, other = (gi, j) if ego_rows else (j, gi)
    val = ellipse_value(
        corners[other, k],
        owner.x[own, k],
        owner.y[own, k],
        owner.theta[own, k],
        D[own, k],
        d,
        semi_major_rear=rear,
    ).max(axis=-1)
    buf = np.zeros(near.shape)
    buf[i, j, k] = val
    return np.maximum(buf.max(axis=2), 0.0)


def pair_terms_numpy(
    ego: Trajectory,
    opp: Trajectory,
    De: np.ndarray,
    de: float,
    rear_e: float,
    in_e: np.ndarray,
    Do: np.ndarray,
    do: float,
    rear_o: float,
    in_o: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """min GTC over the interaction window, its first instant index, both safety-zone
    violations and the collision flag, each (N, M), as
    :func:`gtp_env.kernels.pair.pair_terms_compiled` computes them (arguments: the
    trajectories, each player's semi-major axes (., T), semi-minor axis, rear semi-axis
    [m] and conflict-zone flags (., T))."""
    n, m, T = len(ego), len(opp), ego.t.shape[0]
    ve, vo = ego.vehicle, opp.vehicle
    r_e = 0.5 * np.hypot(ve.length, ve.width)  # circumradius [m]
    r_o = 0.5 * np.hypot(vo.length, vo.width)
    w_half = 0.5 * (ve.width + vo.width)  # inscribed radii sum [m]
    lb_r = min(0.5 * max(ve.length, ve.width) + r_o, 0.5 * max(vo.length, vo.width) + r_e)
    ce, se = np.cos(ego.theta), np.sin(ego.theta)
    co, so = np.cos(opp.theta), np.sin(opp.theta)
    corners_e = box_corners(ego.x, ego.y, ego.theta, ve.length, ve.width)  # (N, T, 4, 2)
    corners_o = box_corners(opp.x, opp.y, opp.theta, vo.length, vo.width)  # (M, T, 4, 2)
    # ellipse reach (longest semi-axis + circumradius)^2, (N, T) / (M, T): behind a car
    # slower than d_safe / TTC the rear semi-axis is longer than D
    reach_e2 = (np.maximum(De, max(rear_e, de)) + r_o) ** 2
    reach_o2 = (np.maximum(Do, max(rear_o, do)) + r_e) ** 2

    min_gtc = np.empty((n, m))
    arg_gtc = np.empty((n, m), dtype=np.int64)
    zone_e = np.zeros((n, m))
    zone_o = np.zeros((n, m))
    collision = np.zeros((n, m), dtype=bool)

    def gtc_at(i, j, k):
        return gap_to_collision_poses(
            ego.x[i, k],
            ego.y[i, k],
            ce[i, k],
            se[i, k],
            ve.length,
            ve.width,
            opp.x[j, k],
            opp.y[j, k],
            co[j, k],
            so[j, k],
            vo.length,
            vo.width,
        )

    rows = max(1, PAIR_CHUNK_ELEMENTS // max(1, m * T))
    for lo in range(0, n, rows):
        hi = min(n, lo + rows)
        sl = slice(lo, hi)
        dx = ego.x[sl, None, :] - opp.x[None, :, :]  # (n_c, M, T)
        dy = ego.y[sl, None, :] - opp.y[None, :, :]
        d2 = dx * dx
        d2 += dy * dy
        window = in_e[sl, None, :] & in_o[None, :, :]

        # -- GTC (eqs. 7-8) over the interaction window (both in the zone), exact only where it can
        # hold the minimum: GTC <= box distance <= d - w_half (inscribed circles), and, as one
        # of each box's two face normals is within 45 degrees of the centre line,
        # GTC >= d / sqrt(2) - lb_r
        d_win = np.where(window, d2, np.inf).min(axis=2)  # (n_c, M)
        cut = np.sqrt(2.0) * (np.maximum(np.sqrt(d_win) - w_half, 0.0) + lb_r)
        i, j, k = np.nonzero(window & (d2 <= (cut * cut)[:, :, None]))
        gtc = np.full(d2.shape, np.inf)
        gtc[i, j, k] = gtc_at(i + lo, j, k)
        arg = gtc.argmin(axis=2)
        best = np.take_along_axis(gtc, arg[:, :, None], axis=2)[:, :, 0]
        empty = ~np.isfinite(best)
        best[empty], arg[empty] = NO_INTERACTION_GTC, 0
        min_gtc[sl], arg_gtc[sl] = best, arg
        # -- collision at any instant: boxes can only touch within both circumradii
        i, j, k = np.nonzero(d2 < (r_e + r_o) ** 2)
        hit = np.zeros(d2.shape, dtype=bool)
        hit[i, j, k] = gtc_at(i + lo, j, k) <= 0.0
        collision[sl] = hit.any(axis=2)

        # -- each player's safety zone against the other's vertices (eqs. 10-12)
        near_e, near_o = d2 <= reach_e2[sl, None, :], d2 <= reach_o2[None, :, :]
        zone_e[sl] = _zone_violation(near_e, lo, corners_o, ego, De, de, rear_e, ego_rows=True)
        zone_o[sl] = _zone_violation(near_o, lo, corners_e, opp, Do, do, rear_o, ego_rows=False)
    return min_gtc, arg_gtc, zone_e, zone_o, collision
