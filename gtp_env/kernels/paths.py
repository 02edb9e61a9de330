"""Compiled twins of the numpy path code in :mod:`gtp_env.model.paths`.

Two loops, plain Python compiled by numba (without numba they run as is, slowly):

- :func:`assemble` turns the raw three-arc G2 fits of N strategies (pyclothoids'
  arcs: each fit's start pose, each arc's ``dk`` and ``length``) into the segments of
  ``L1 (+) S2 (+) L3``, each arc of a fit starting at the end of the one before,
  with the feasibility checks and the fallback geometry of the :mod:`gtp_env.model.paths`
  module docstring;
- :func:`sample` evaluates paths at arc lengths: heading and curvature in
  closed form, positions by Gauss-Legendre quadrature on clothoid arcs and in
  closed form on straight segments, optionally turned into the world frame.
  A query a short step past the previous one on the same arc (a vehicle's next
  instant) integrates that step alone with ``N_QUAD_STEP`` nodes, from the previous
  position; others integrate from the segment start with ``N_QUAD`` nodes.

They compute the same closed forms as the vectorized numpy code (kept as the
reference, ``compiled=False``); tests hold both paths equal. The point is the
call overhead of numpy's small-array machinery, which the receding environment and the
solver's best-response searches would pay for at every step.
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env.kernels import njit

ROUTE_CODES = {"left": 0, "straight": 1, "right": 2}
"""Integer codes of the routes, as the kernels take them."""

N_QUAD = 10
"""Gauss-Legendre nodes per position integral."""

_t, _w = np.polynomial.legendre.leggauss(N_QUAD)
GL_U = (_t + 1.0) / 2.0
"""Gauss-Legendre nodes on [0, 1]."""
GL_W2 = _w / 2.0
"""Gauss-Legendre weights on [0, 1]."""

CHAIN_PANEL_TURN = 4.0
"""An arc's end, where the next arc of its G2 fit starts, integrates one Gauss-Legendre
panel per this much ``max |kappa| * length`` [rad]: 10 nodes over a panel keep the end
within about 1e-15 m of the library's evaluation (1e-9 m on one panel at 9 rad)."""
MAX_CHAIN_PANELS = 64
"""Most panels of one arc's end integral."""

N_QUAD_STEP = 5
"""Gauss-Legendre nodes of the short integral from the previous sample (:func:`sample`)."""
_t, _w = np.polynomial.legendre.leggauss(N_QUAD_STEP)
GL_STEP_U = (_t + 1.0) / 2.0
GL_STEP_W2 = _w / 2.0
STEP_MAX_LENGTH = 1.0
"""Longest step from the previous sample integrated with ``N_QUAD_STEP`` nodes [m]."""
STEP_MAX_TURN = 0.25
"""Largest ``length * max |kappa|`` of such a step [rad]. The 5-node rule's error is of
order ``4e-13 * length * turn^10`` (about 1e-19 m per step); the positions agree with
the 10-node integral from the segment start to 1e-11 m (``tests/model/test_paths.py``)."""


def _nanmax(a, b):
    """max that propagates NaN (as np.maximum does)."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


def _assemble(route, wp, status, raw, consts, gl_u, gl_w2, seg, feasible, kappa_end):
    """``consts``: n_arcs, theta1, theta2, theta3, x1, y1, approach_length, exit_length,
    junction tolerance, loop length ratio, kappa sentinel (:data:`ASSEMBLE_CONSTS`).
    Writes ``seg`` (7, N, K): seg_start, x0, y0, theta0, kappa0, dk, length; ``feasible``
    (N,); ``kappa_end`` (2, N): max_abs_kappa, curve_end."""
    n_arcs = int(consts[0])
    th1, th2, th3, x1, y1 = consts[1], consts[2], consts[3], consts[4], consts[5]
    approach_length, exit_length = consts[6], consts[7]
    jtol, max_ratio, sentinel = consts[8], consts[9], consts[10]
    seg_start, x0, y0, theta0, kappa0, dk, length = (
        seg[0],
        seg[1],
        seg[2],
        seg[3],
        seg[4],
        seg[5],
        seg[6],
    )
    max_abs_kappa = kappa_end[0]
    curve_end = kappa_end[1]
    n = wp.shape[0]
    n_q = gl_u.shape[0]
    half_pi = 0.5 * math.pi
    starts = np.empty((n_arcs, 4))  # each arc's start pose: x0, y0, theta0, kappa0
    for i in range(n):
        x2, y2, x3, y3 = wp[i, 0], wp[i, 1], wp[i, 2], wp[i, 3]
        finite = True
        for j in range(n_arcs * 6):
            if not math.isfinite(raw[i, j]):
                finite = False
        for a in range(n_arcs):
            if not raw[i, 6 * a + 5] >= 0.0:
                finite = False
        # junction mismatch: each G2 fit's end against the next fit's start, the last
        # against p3 (inside a fit, an arc starts where the one before ends: chained)
        err = 0.0
        turning = 0.0
        s2_len = 0.0
        kmax = 0.0
        ex = ey = eth = ek = 0.0
        for a in range(n_arcs):
            if a % 3 == 0:
                ax0, ay0, ath, ak0 = (
                    raw[i, 6 * a],
                    raw[i, 6 * a + 1],
                    raw[i, 6 * a + 2],
                    raw[i, 6 * a + 3],
                )
            else:
                ax0, ay0, ath, ak0 = ex, ey, eth, ek
            starts[a, 0], starts[a, 1], starts[a, 2], starts[a, 3] = ax0, ay0, ath, ak0
            adk, alen = raw[i, 6 * a + 4], raw[i, 6 * a + 5]
            # end position by composite Gauss-Legendre: one panel per CHAIN_PANEL_TURN
            # of |kappa| * length (one panel on every arc of the strategy boxes)
            k_big = max(abs(ak0), abs(ak0 + adk * alen))
            turn = k_big * alen if math.isfinite(k_big * alen) else 0.0
            panels = 1 + int(min(turn, MAX_CHAIN_PANELS * CHAIN_PANEL_TURN) / CHAIN_PANEL_TURN)
            h = alen / panels
            cx = 0.0
            sx = 0.0
            for p in range(panels):
                for q in range(n_q):
                    u = (p + gl_u[q]) * h
                    th = ath + ak0 * u + 0.5 * adk * u * u
                    cx += gl_w2[q] * math.cos(th)
                    sx += gl_w2[q] * math.sin(th)
            ex = ax0 + h * cx
            ey = ay0 + h * sx
            eth = ath + ak0 * alen + 0.5 * adk * alen * alen
            ek = ak0 + adk * alen
            if a + 1 == n_arcs or (a + 1) % 3 == 0:
                if a + 1 < n_arcs:
                    b = 6 * (a + 1)
                    tx, ty, tth, tk = raw[i, b], raw[i, b + 1], raw[i, b + 2], raw[i, b + 3]
                else:
                    tx, ty, tth, tk = x3, y3, th3, 0.0
                err = _nanmax(err, abs(ex - tx))
                err = _nanmax(err, abs(ey - ty))
                err = _nanmax(err, abs(eth - tth))
                err = _nanmax(err, abs(ek - tk))
            # exact integral of |kappa| (linear in s on each arc)
            a0, a1 = abs(ak0), abs(ek)
            tot = a0 + a1
            if ak0 * ek >= 0.0:
                turning += 0.5 * alen * tot
            elif tot > 0.0:
                turning += 0.5 * alen * (ak0 * ak0 + ek * ek) / tot
            elif tot != tot:
                turning = math.nan
            s2_len += alen
            kmax = _nanmax(kmax, _nanmax(a0, a1))
        start_err = _nanmax(
            _nanmax(abs(raw[i, 0] - x1), abs(raw[i, 1] - y1)),
            _nanmax(abs(raw[i, 2] - th1), abs(raw[i, 3])),
        )
        if route == 2:
            poly = math.hypot(x3 - x1, y3 - y1)
        else:
            # signed Menger curvature of p1, p2, p3: the fixed kappa2 at p2
            dax, day = x2 - x1, y2 - y1
            dbx, dby = x3 - x2, y3 - y2
            den = math.hypot(dax, day) * math.hypot(dbx, dby) * math.hypot(x3 - x1, y3 - y1)
            k2 = 2.0 * (dax * dby - day * dbx) / den if den > 0.0 else 0.0
            b = 18
            start_err = _nanmax(start_err, _nanmax(abs(raw[i, b] - x2), abs(raw[i, b + 1] - y2)))
            start_err = _nanmax(
                start_err, _nanmax(abs(raw[i, b + 2] - th2), abs(raw[i, b + 3] - k2))
            )
            poly = math.hypot(x2 - x1, y2 - y1) + math.hypot(x3 - x2, y3 - y2)
        ok = (
            status[i] >= 0
            and finite
            and err <= jtol
            and start_err <= jtol
            and turning <= abs(th3 - th1) + math.pi
            and s2_len <= max_ratio * poly
            and math.isfinite(kmax)
        )
        feasible[i] = ok
        if ok:
            max_abs_kappa[i] = kmax
        elif math.isfinite(kmax):
            max_abs_kappa[i] = min(kmax, sentinel)
        else:
            max_abs_kappa[i] = sentinel
        # L1, the arcs (or the straight fallback through p1), L3
        fall = (poly if poly > 0.0 else 1.0) / n_arcs
        seg_start[i, 0] = -approach_length
        x0[i, 0] = x1
        y0[i, 0] = y1 - approach_length
        theta0[i, 0] = th1
        kappa0[i, 0] = 0.0
        dk[i, 0] = 0.0
        length[i, 0] = approach_length
        acc = 0.0
        for a in range(n_arcs):
            k = a + 1
            seg_start[i, k] = acc
            if ok:
                x0[i, k] = starts[a, 0]
                y0[i, k] = starts[a, 1]
                theta0[i, k] = starts[a, 2]
                kappa0[i, k] = starts[a, 3]
                dk[i, k] = raw[i, 6 * a + 4]
                length[i, k] = raw[i, 6 * a + 5]
            else:
                x0[i, k] = x1
                y0[i, k] = y1 + fall * a
                theta0[i, k] = half_pi
                kappa0[i, k] = 0.0
                dk[i, k] = 0.0
                length[i, k] = fall
            acc += length[i, k]
        last = n_arcs + 1
        curve_end[i] = acc
        seg_start[i, last] = acc
        x0[i, last] = x3 if ok else x1
        y0[i, last] = y3 if ok else y1 + acc
        theta0[i, last] = th3 if ok else half_pi
        kappa0[i, last] = 0.0
        dk[i, last] = 0.0
        length[i, last] = exit_length


ASSEMBLE_CONSTS = (
    "n_arcs",
    "theta1",
    "theta2",
    "theta3",
    "x1",
    "y1",
    "approach_length",
    "exit_length",
    "junction_tol",
    "max_length_ratio",
    "kappa_sentinel",
)
"""The entries of :func:`assemble`'s ``consts`` array, in order."""


def _sample(
    seg_start,
    x0,
    y0,
    theta0,
    kappa0,
    dk,
    s_end,
    s,
    gl_u,
    gl_w2,
    phi,
    cx,
    cy,
    xc,
    yc,
    thc,
    kappa,
    xw,
    yw,
    thw,
):
    n, n_seg = seg_start.shape
    T = s.shape[1]
    n_q = gl_u.shape[0]
    turn = phi != 0.0
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    n_step = GL_STEP_U.shape[0]
    for i in range(n):
        k_prev = -1  # segment, local arc length and position of the previous sample
        sig_prev = px_prev = py_prev = 0.0
        th_line = math.nan  # heading of the last straight segment sampled, its cos and sin
        c_line = s_line = 0.0
        for t in range(T):
            # [choice: clamp-to-path] s outside the path is clamped onto it (L1 and L3 are long enough)
            si = min(max(s[i, t], seg_start[i, 0]), s_end[i])
            k = 0
            for j in range(1, n_seg):
                if si >= seg_start[i, j]:
                    k += 1
            sig = si - seg_start[i, k]
            th0, k0, d = theta0[i, k], kappa0[i, k], dk[i, k]
            th = th0 + sig * (k0 + 0.5 * d * sig)
            if k0 != 0.0 or d != 0.0:
                h = sig - sig_prev
                turn_h = h * max(abs(k0 + d * sig_prev), abs(k0 + d * sig))
                if k == k_prev and 0.0 <= h <= STEP_MAX_LENGTH and turn_h <= STEP_MAX_TURN:
                    # a short step on the same arc: integrate from the previous sample
                    ccos = 0.0
                    csin = 0.0
                    for q in range(n_step):
                        u = sig_prev + h * GL_STEP_U[q]
                        a = th0 + u * (k0 + 0.5 * d * u)
                        ccos += GL_STEP_W2[q] * math.cos(a)
                        csin += GL_STEP_W2[q] * math.sin(a)
                    px = px_prev + h * ccos
                    py = py_prev + h * csin
                else:
                    ccos = 0.0
                    csin = 0.0
                    for q in range(n_q):
                        u = sig * gl_u[q]
                        a = th0 + u * (k0 + 0.5 * d * u)
                        ccos += gl_w2[q] * math.cos(a)
                        csin += gl_w2[q] * math.sin(a)
                    px = x0[i, k] + sig * ccos
                    py = y0[i, k] + sig * csin
            else:
                if th0 != th_line:  # the same heading gives the same cos and sin: reuse
                    th_line, c_line, s_line = th0, math.cos(th0), math.sin(th0)
                px = x0[i, k] + sig * c_line
                py = y0[i, k] + sig * s_line
            k_prev, sig_prev, px_prev, py_prev = k, sig, px, py
            xc[i, t] = px
            yc[i, t] = py
            thc[i, t] = th
            kappa[i, t] = k0 + d * sig
            if turn:
                dx, dy = px - cx, py - cy
                xw[i, t] = cx + cphi * dx - sphi * dy
                yw[i, t] = cy + sphi * dx + cphi * dy
                thw[i, t] = th + phi
            else:
                xw[i, t] = px
                yw[i, t] = py
                thw[i, t] = th


def _sample_packed(seg, s_end, s, gl_u, gl_w2, phi, cx, cy):
    """:func:`sample` of packed paths ``seg`` (7, N, K) (seg_start, x0, y0, theta0,
    kappa0, dk, length) at arc lengths ``s`` (N, T) [m], into new arrays: ``xc, yc,
    thetac, kappa, x, y, theta`` (N, T) each."""
    n, T = s.shape
    xc = np.empty((n, T))
    yc = np.empty((n, T))
    thc = np.empty((n, T))
    kappa = np.empty((n, T))
    x = np.empty((n, T))
    y = np.empty((n, T))
    th = np.empty((n, T))
    sample(
        seg[0], seg[1], seg[2], seg[3], seg[4], seg[5], s_end, s, gl_u, gl_w2, phi, cx, cy,
        xc, yc, thc, kappa, x, y, th,
    )  # fmt: skip
    return xc, yc, thc, kappa, x, y, th


_nanmax = njit(_nanmax, inline=True)
assemble = njit(_assemble)
sample = njit(_sample)
sample_packed = njit(_sample_packed, inline=True)
