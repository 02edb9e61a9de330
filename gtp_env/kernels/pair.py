"""Compiled kernel of the pair terms: min GTC (eqs. 7-8) and both safety zones (eqs. 10-12).

The numpy reference is :mod:`gtp_env.model.pair_reference`; this kernel loops over
(ego, opponent, instant) with two cheap exits per instant (``benchmarks/bench_payoff.py``
times both):

- GTC, branch and bound: one of each box's two face normals lies within 45
  degrees of the centre line, so ``GTC >= d / sqrt(2) - lb_r``; an instant
  whose bound is not below the best gap so far cannot hold the minimum. The
  minimum runs over the interaction window (instants when both vehicles
  occupy the conflict zone); the collision flag over every instant, where
  boxes can only touch when the centres are closer than both circumradii;
- ellipses: a vertex can only be inside the ellipse when the centres are closer
  than the ellipse's longest semi-axis plus the other box's circumradius. The longest
  semi-axis is ``max(D, rear, d)``: below ``d_safe / TTC`` (0.1 m/s) the rear semi-axis
  ``L/2 + d_safe`` is longer than ``D = L/2 + TTC v``, so a reach of ``D`` alone skipped
  the corners just behind a (nearly) stopped car (the bug the direct-oracle test of
  ``tests/kernels/test_pair_oracle.py`` pins).

Before its instants, a block of ``BLOCK`` instants is skipped whole when none of them
can pass one of these tests: the gap between the bounding boxes of the two vehicles'
centres over the block bounds their distance from below, the block's longest semi-axis
(``max(D, rear, d)`` over its instants) each ellipse's reach from above. Rounding is
monotone, so both bounds hold in floating point: a skipped instant is one the tests would
have passed over, and the terms are the same.

The gap to collision is the one closed form of :mod:`gtp_env.kernels.gap`; the ellipse
test computes what :func:`gtp_env.geometry.ellipse_value` computes; a test holds this
kernel and the numpy reference equal.
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env.kernels import njit
from gtp_env.kernels.gap import gap_to_collision_pose

BLOCK = 16
"""Instants per block of the block test (module docstring)."""


def _block_bounds(x, y, D, far, zone, r_other, block, out):
    """Per row and block of ``block`` instants, into ``out`` (N, blocks, 6): the bounding
    box of the centres (x low, x high, y low, y high) [m], the squared reach of the row's
    ellipse ``(max(max D, far) + r_other)^2`` [m^2] (``far``: the longer of the rear and
    lateral semi-axes [m]), and 1.0 if the vehicle occupies the conflict zone at some
    instant of the block, else 0.0."""
    n, T = x.shape
    for i in range(n):
        for b in range(out.shape[1]):
            x_lo, x_hi, y_lo, y_hi = math.inf, -math.inf, math.inf, -math.inf
            d_max = far
            in_zone = False
            for k in range(b * block, min(T, (b + 1) * block)):
                x_lo, x_hi = min(x_lo, x[i, k]), max(x_hi, x[i, k])
                y_lo, y_hi = min(y_lo, y[i, k]), max(y_hi, y[i, k])
                d_max = max(d_max, D[i, k])
                in_zone = in_zone or zone[i, k]
            reach = d_max + r_other
            out[i, b, 0], out[i, b, 1], out[i, b, 2], out[i, b, 3] = x_lo, x_hi, y_lo, y_hi
            out[i, b, 4] = reach * reach
            out[i, b, 5] = 1.0 if in_zone else 0.0


def _ellipse_zone(a, b, C, S, hl, hw, D, rear, d, zone):
    """``zone``, raised to the largest ellipse term ``1 - (u / D or u / rear)^2 - (w / d)^2``
    (eqs. 11-12) of the four vertices of the other box, whose centre is at ``(a, b)`` in
    this ellipse's frame and whose heading is at ``(cos, sin) = (C, S)`` relative to it."""
    iD2 = 1.0 / (D * D)
    iR2 = 1.0 / (rear * rear)
    id2 = 1.0 / (d * d)
    for sl in (-1.0, 1.0):
        for sw in (-1.0, 1.0):
            u = a + sl * hl * C - sw * hw * S
            w = b + sl * hl * S + sw * hw * C
            val = 1.0 - u * u * (iD2 if u >= 0.0 else iR2) - w * w * id2
            if val > zone:
                zone = val
    return zone


def _pair_kernel(
    xe,
    ye,
    ce,
    se,
    De,
    ze_in,
    xo,
    yo,
    co,
    so,
    Do,
    zo_in,
    le,
    we,
    lo,
    wo,
    de,
    do,
    re_e,
    re_o,
    r_e,
    r_o,
    lb_r,
    no_interaction,
    min_gtc,
    arg_gtc,
    zone_e,
    zone_o,
    collision,
):
    n, T = xe.shape
    m = xo.shape[0]
    hle, hwe, hlo, hwo = 0.5 * le, 0.5 * we, 0.5 * lo, 0.5 * wo
    n_blocks = (T + BLOCK - 1) // BLOCK
    box_e = np.empty((n, n_blocks, 6))
    box_o = np.empty((m, n_blocks, 6))
    # an ellipse reaches max(D, rear, d) from its centre (module docstring)
    far_e, far_o = max(re_e, de), max(re_o, do)
    _block_bounds(xe, ye, De, far_e, ze_in, r_o, BLOCK, box_e)
    _block_bounds(xo, yo, Do, far_o, zo_in, r_e, BLOCK, box_o)
    for i in range(n):
        for j in range(m):
            best = no_interaction
            best_k = 0
            t = best + lb_r
            thr2 = 2.0 * t * t
            hit = False
            touch2 = (r_e + r_o) * (r_e + r_o)
            ze = 0.0
            zo = 0.0
            for kb in range(n_blocks):
                # squared gap of the bounding boxes: at most d2 at each instant of the block
                # (indexed in place: a view of the block rows here costs more than it saves)
                gx = max(box_o[j, kb, 0] - box_e[i, kb, 1], box_e[i, kb, 0] - box_o[j, kb, 1])
                gy = max(box_o[j, kb, 2] - box_e[i, kb, 3], box_e[i, kb, 2] - box_o[j, kb, 3])
                gx, gy = max(gx, 0.0), max(gy, 0.0)
                gap2 = gx * gx + gy * gy
                if not (
                    gap2 < box_e[i, kb, 4]
                    or gap2 < box_o[j, kb, 4]
                    or (not hit and gap2 < touch2)
                    or (box_e[i, kb, 5] > 0.0 and box_o[j, kb, 5] > 0.0 and gap2 < thr2)
                ):
                    continue  # no instant of the block can pass a test below
                for k in range(kb * BLOCK, min(T, (kb + 1) * BLOCK)):
                    dx = xo[j, k] - xe[i, k]
                    dy = yo[j, k] - ye[i, k]
                    d2 = dx * dx + dy * dy
                    cei, sei, coj, soj = ce[i, k], se[i, k], co[j, k], so[j, k]
                    C = cei * coj + sei * soj  # cos(theta_o - theta_e)
                    S = soj * cei - coj * sei  # sin(theta_o - theta_e)
                    # centre offset in the ego frame (a along, b across) and the opponent frame
                    a = cei * dx + sei * dy
                    b = -sei * dx + cei * dy
                    interacting = ze_in[i, k] and zo_in[j, k]
                    if (interacting and d2 < thr2) or (not hit and d2 < touch2):
                        g = gap_to_collision_pose(
                            xe[i, k],
                            ye[i, k],
                            cei,
                            sei,
                            hle,
                            hwe,
                            xo[j, k],
                            yo[j, k],
                            coj,
                            soj,
                            hlo,
                            hwo,
                        )
                        if g <= 0.0:
                            hit = True
                        if interacting and g < best:
                            best = g
                            best_k = k
                            t = best + lb_r
                            thr2 = 2.0 * t * t
                    # ego's ellipse against the opponent's vertices (eqs. 11-12)
                    D = De[i, k]
                    reach = max(D, far_e) + r_o
                    if d2 < reach * reach:
                        ze = _ellipse_zone(a, b, C, S, hlo, hwo, D, re_e, de, ze)
                    # opponent's ellipse against the ego's vertices: the ego centre seen from
                    # the opponent is -(dx, dy) in the opponent frame, at angle theta_e - theta_o
                    D = Do[j, k]
                    reach = max(D, far_o) + r_e
                    if d2 < reach * reach:
                        a2 = -(coj * dx + soj * dy)
                        b2 = -(-soj * dx + coj * dy)
                        zo = _ellipse_zone(a2, b2, C, -S, hle, hwe, D, re_o, do, zo)
            min_gtc[i, j] = best
            arg_gtc[i, j] = best_k
            zone_e[i, j] = ze
            zone_o[i, j] = zo
            collision[i, j] = hit


def pair_radii(le: float, we: float, lo: float, wo: float) -> tuple[float, float, float]:
    """Circumradii of both boxes [m] and the GTC bound's offset ``lb_r`` [m] (module
    docstring), the kernel's last three size arguments."""
    r_e, r_o = 0.5 * math.hypot(le, we), 0.5 * math.hypot(lo, wo)
    return r_e, r_o, min(0.5 * max(le, we) + r_o, 0.5 * max(lo, wo) + r_e)


_block_bounds = njit(_block_bounds, inline=True)
_ellipse_zone = njit(_ellipse_zone, inline=True)
_compiled = njit(_pair_kernel)
pair_radii_compiled = njit(pair_radii, inline=True)


def pair_terms_compiled(
    xe: np.ndarray,
    ye: np.ndarray,
    ce: np.ndarray,
    se: np.ndarray,
    De: np.ndarray,
    in_e: np.ndarray,
    xo: np.ndarray,
    yo: np.ndarray,
    co: np.ndarray,
    so: np.ndarray,
    Do: np.ndarray,
    in_o: np.ndarray,
    le: float,
    we: float,
    lo: float,
    wo: float,
    de: float,
    do: float,
    rear_e: float,
    rear_o: float,
    no_interaction: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pair terms, each (N, M): min GTC over the interaction window [m], its first instant
    index, ego and opponent safety-zone violations, and the collision flag (GTC = 0 at any
    instant).

    Inputs: world positions (N, T) / (M, T) [m] and cos / sin of the headings,
    semi-major axes ``De``, ``Do``
    per instant [m], ``in_e``, ``in_o`` (N, T) / (M, T) bool: the vehicle occupies the
    conflict zone, body sizes [m], semi-minor axes ``de``, ``do`` [m], the semi-axes
    behind each centre ``rear_e``, ``rear_o`` [m], and the gap reported when the window
    is empty [m].
    """
    n, m = xe.shape[0], xo.shape[0]
    r_e, r_o, lb_r = pair_radii(le, we, lo, wo)
    out = (
        np.empty((n, m)),
        np.empty((n, m), dtype=np.int64),
        np.empty((n, m)),
        np.empty((n, m)),
        np.empty((n, m), dtype=np.bool_),
    )
    f = np.ascontiguousarray
    _compiled(
        f(xe),
        f(ye),
        f(ce),
        f(se),
        f(De),
        f(in_e, dtype=np.bool_),
        f(xo),
        f(yo),
        f(co),
        f(so),
        f(Do),
        f(in_o, dtype=np.bool_),
        float(le),
        float(we),
        float(lo),
        float(wo),
        float(de),
        float(do),
        float(rear_e),
        float(rear_o),
        float(r_e),
        float(r_o),
        float(lb_r),
        float(no_interaction),
        *out,
    )
    return out
