"""Compiled per-trajectory constraint terms: lane boundaries, off-road distance, conflict zone.

The same quantities as :func:`gtp_env.geometry.lane_boundary_value`,
:func:`gtp_env.geometry.off_road_distance` and
:func:`gtp_env.geometry.corners_in_box` (a test holds them equal), in one pass
over each trajectory's poses, which the solver pays for at every best-response step.

Canonical frame (the vehicle approaches from the south on ``x in [0, l]``):
on the approach arm (``y < R``) and on its route's exit arm the closest point
of each lane edge is the foot of the perpendicular from the centre (the edges
are straight and the centre lies beside them), tested against the safety
ellipse of eq. 11; elsewhere no lane edge applies.
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env.kernels import njit

ROUTE_CODE = {"left": 0, "straight": 1, "right": 2}


def _own_terms(
    xc,
    yc,
    thc,
    D,
    d,
    length,
    width,
    lw,
    R,
    route,
    cphi,
    sphi,
    lane_max,
    off_max,
    in_zone,
    cos_w,
    sin_w,
):
    n, T = xc.shape
    hl, hw = 0.5 * length, 0.5 * width
    id2 = 1.0 / (d * d)
    for i in range(n):
        lane = -math.inf
        off = 0.0
        th_prev, c, s = math.nan, 0.0, 0.0
        for k in range(T):
            x, y, th = xc[i, k], yc[i, k], thc[i, k]
            if th != th_prev:  # headings repeat on straight segments and at rest: reuse
                th_prev, c, s = th, math.cos(th), math.sin(th)
            # the world heading's cosine and sine (world = canonical turned by phi)
            cos_w[i, k] = c * cphi - s * sphi
            sin_w[i, k] = s * cphi + c * sphi
            # -- corners: off-road distance and conflict-zone occupancy
            inside = False
            for sl in (1.0, -1.0):
                for sw in (-1.0, 1.0):
                    px = x + sl * hl * c - sw * hw * s
                    py = y + sl * hl * s + sw * hw * c
                    dist = min(abs(px) - lw, abs(py - (R + lw)) - lw)
                    if dist > off:
                        off = dist
                    if -lw <= px <= lw and R <= py <= R + 2.0 * lw:
                        inside = True
            in_zone[i, k] = inside
            # -- lane edges of the arm the centre is on (eq. 11 with edge points)
            if y < R:
                e1x, e1y, e2x, e2y = 0.0, y, lw, y
            elif route == 0 and x < -lw:
                e1x, e1y, e2x, e2y = x, R + lw, x, R + 2.0 * lw
            elif route == 1 and y > R + 2.0 * lw:
                e1x, e1y, e2x, e2y = 0.0, y, lw, y
            elif route == 2 and x > lw:
                e1x, e1y, e2x, e2y = x, R, x, R + lw
            else:
                continue
            iD2 = 1.0 / (D[i, k] * D[i, k])
            for ex, ey in ((e1x, e1y), (e2x, e2y)):
                u = c * (ex - x) + s * (ey - y)
                w = s * (ex - x) - c * (ey - y)
                val = 1.0 - u * u * iD2 - w * w * id2
                if val > lane:
                    lane = val
        lane_max[i] = lane
        off_max[i] = off


_compiled = njit(_own_terms)


def own_terms(
    xc: np.ndarray,
    yc: np.ndarray,
    thc: np.ndarray,
    D: np.ndarray,
    d: float,
    length: float,
    width: float,
    lane_width: float,
    R: float,
    route: str,
    phi: float = 0.0,
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-trajectory terms from canonical poses (N, T) and ellipse semi-axes.

    Args:
        phi: angle the world frame turns the canonical one by [rad]
            (:data:`gtp_env.geometry.frames.APPROACH_ANGLE` of the vehicle's approach).

    Returns:
        ``(lane_max, off_max, in_zone, cos_w, sin_w)``: the largest lane-boundary value
        over the horizon (N,) (``-inf`` if no lane edge ever applies), the largest
        off-road distance of a corner [m] (N,), (N, T) bool, a corner in the conflict
        zone, and the cosine and sine of the world heading ``thetac + phi`` (N, T), by
        the rotation of the canonical heading's (no second pair of trig calls).
    """
    n = xc.shape[0]
    lane_max, off_max = np.empty(n), np.empty(n)
    in_zone = np.empty(xc.shape, dtype=np.bool_)
    cos_w, sin_w = np.empty(xc.shape), np.empty(xc.shape)
    f = np.ascontiguousarray
    fn = _compiled if compiled else _own_terms
    D = np.asarray(D, dtype=np.float64)
    if D.shape != xc.shape:
        D = np.broadcast_to(D, xc.shape)
    fn(
        f(xc),
        f(yc),
        f(thc),
        f(D),
        float(d),
        float(length),
        float(width),
        float(lane_width),
        float(R),
        ROUTE_CODE[route],
        math.cos(phi),
        math.sin(phi),
        lane_max,
        off_max,
        in_zone,
        cos_w,
        sin_w,
    )
    return lane_max, off_max, in_zone, cos_w, sin_w
