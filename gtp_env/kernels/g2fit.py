"""Compiled three-arc G2 clothoid fits, batched over rows (paper eqs. 1-2, "Clothoid Fitting").

A numba port of the fit that :func:`gtp_env.model.paths._fit_rows` asks of pyclothoids
0.2.0 (``G2solve3arc().build``): E. Bertolazzi and M. Frego, "On the G2 Hermite
interpolation problem with clothoids", J. Comput. Appl. Math. 341 (2018) 99-116.
Given two poses with curvature, ``(x0, y0, theta0, kappa0)`` and ``(x1, y1, theta1,
kappa1)``, three clothoid arcs ``S0 (+) SM (+) S1`` join them with position, heading and
curvature continuous. The problem is scaled to the standard frame (``p0 = (-1, 0)``,
``p1 = (1, 0)``); the lengths ``s0, s1`` of the outer arcs are fixed by the library's
default rule (from the G1 clothoid through the two poses, the bounds ``Dmax = pi`` on the
outer arcs' turning and ``dmax = pi/8`` on their curvature change, shrunk when the
headings differ by a lot); the middle arc's half length ``sM`` and its mid heading
``thM`` solve the two closing equations ``F(sM, thM) = 0`` by undamped Newton from the
G1 clothoid's guess (``|F| < TOLERANCE``, at most ``MAX_ITER`` steps). The library's
status is the number of Newton steps taken, or -1 when Newton stops without
converging, the Jacobian vanishes, or an internal check of the library throws (which its
``build`` catches): all reproduced here. The one failure met on finite input is two
coinciding points (after the 1e-9 m rounding): the library's arcs then get length 0 and
infinite sharpness, and moving their origins asserts on a NaN Fresnel argument.

The Fresnel integrals follow the library too (:mod:`gtp_env.kernels.fresnel`).

The same floating-point operations in the same order as the C++ (no fastmath; glibc's
``sin``, ``cos``, ``atan2``, ``hypot``): given the same inputs, the same bits and the same
statuses. Skipped are only operations whose results cannot change the outcome (series
terms below half an ulp of their sum, integrals the library evaluates but nobody reads:
only whether they would throw is kept), and repeated evaluations are cached (the ``a = 0``
integrals by ``b``, ``cos``/``sin`` of fixed angles). ``_fit_rows`` computes ``kappa2``
with Python's ``math.hypot``, which can differ from the C library's in the last bit; that
ulp moves the two-G2 routes' fits by up to about 3e-11 relative (``dk``), measured on 20,000
box rows. ``tests/kernels/test_g2fit.py`` holds the kernel to the library.

``FIT_FAILED`` keeps ``_fit_rows``' status for a library call that throws into Python;
no finite input met here does (``build`` catches its own exceptions and returns -1), so
the kernel returns -1 wherever the library does.
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env.kernels import njit
from gtp_env.kernels.fresnel import (
    _1_PI,
    _2PI,
    _PI,
    _PI_2,
    _gfresnel1,
    _gfresnel3,
    _gfresnel_throws,
    new_work,
)
from gtp_env.kernels.paths import ROUTE_CODES

__all__ = ["FIT_FAILED", "MAX_ITER", "ROUTE_CODES", "TOLERANCE", "fit_rows", "fit_rows_into"]

FIT_FAILED = -1000
"""Status of a fit the library call would throw on (``_fit_rows``' ``_FIT_FAILED``)."""
TOLERANCE = 1e-10
"""Newton stops when ``hypot(F) <`` this (the library's default, standard frame) [-]."""
MAX_ITER = 100
"""Most Newton steps of a fit (the library's default)."""
G1_TOLERANCE = 1e-12
"""Tolerance of the G1 fit that guesses the start (``ClothoidCurve::build_G1``) [-]."""
G1_MAX_ITER = 10
"""The G1 fit's Newton stops after this many steps past the first."""
SOLVE_EPS = 1e-10
"""Pivot below which the 2x2 Newton system counts as singular (pseudo-inverse)."""
_DMAX = math.pi
"""Default bound on an outer arc's turning [rad] (library: ``Dmax <= 0`` -> pi)."""
_DMAX_K = math.pi / 8.0
"""Default bound on an outer arc's curvature change [rad] (library: ``dmax <= 0`` -> pi/8)."""


# ------------------------------------------------------------------------------ helpers
def _div(a, b):
    """IEEE ``a / b`` (inf or NaN for ``b = 0``, as the C++ gives; numba would raise)."""
    if b != 0.0:
        return a / b
    if a != a or a == 0.0:
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


def _c_round(x):
    """C ``round``: halfway cases away from zero (Python's ``round`` goes to even)."""
    t = float(math.trunc(x)) if math.isfinite(x) else x
    if abs(x - t) >= 0.5:
        t += math.copysign(1.0, x)
    return t


def _range_symm(ang):
    """The angle in ``[-pi, pi]`` (the library's ``rangeSymm``) [rad]."""
    ang = np.fmod(ang, _2PI)
    while ang < -_PI:
        ang += _2PI
    while ang > _PI:
        ang -= _2PI
    return ang


# ------------------------------------------------------------------------------- G1 guess


def _g1_standard(th0, th1, work):
    """The G1 clothoid from ``(-1, 0, th0)`` to ``(1, 0, th1)`` (Bertolazzi & Frego 2015,
    the library's ``build_G1``): ``(kappa0 [1], dk [1], L [1], ok)`` in the standard frame
    (``ok`` False where the library throws: Newton not converged, length not positive)."""
    cf0, cf1, cf2 = 2.989696028701907, 0.716228953608281, -0.458969738821509
    cf3, cf4, cf5 = -0.502821153340377, 0.261062141752652, -0.045854475238709
    dx = 2.0  # (1, 0) - (-1, 0)
    dy = 0.0
    r = math.hypot(dx, dy)
    phi = math.atan2(dy, dx)
    phi0 = th0 - phi
    phi1 = th1 - phi
    phi0 -= _2PI * _c_round(phi0 / _2PI)
    phi1 -= _2PI * _c_round(phi1 / _2PI)
    if phi0 > _PI:
        phi0 -= _2PI
    elif phi0 < -_PI:
        phi0 += _2PI
    if phi1 > _PI:
        phi1 -= _2PI
    elif phi1 < -_PI:
        phi1 += _2PI
    delta = phi1 - phi0
    # starting point of Newton on A
    x = phi0 * _1_PI
    y = phi1 * _1_PI
    xy = x * y
    y *= y
    x *= x
    a = (phi0 + phi1) * (
        cf0 + xy * (cf1 + xy * cf2) + (cf3 + xy * cf4) * (x + y) + cf5 * (x * x + y * y)
    )
    g = 0.0
    niter = 0
    cos_phi0 = math.cos(phi0)
    sin_phi0 = math.sin(phi0)
    while True:
        ic0, ic1, ic2, is0, is1, is2, ok = _gfresnel3(2 * a, delta - a, cos_phi0, sin_phi0, work, 4)
        if not ok:
            return 0.0, 0.0, 0.0, False
        g = is0
        dg = ic2 - ic1
        a -= _div(g, dg)
        niter += 1
        if not (niter <= G1_MAX_ITER and abs(g) > G1_TOLERANCE):
            break
    if not abs(g) <= G1_TOLERANCE:
        return 0.0, 0.0, 0.0, False
    ic0, is0, ok = _gfresnel1(2 * a, delta - a, cos_phi0, sin_phi0, work, 4)
    if not ok:
        return 0.0, 0.0, 0.0, False
    length = _div(r, ic0)
    if not length > 0:
        return 0.0, 0.0, 0.0, False
    kappa0 = (delta - a) / length
    dk = 2 * a / length / length
    return kappa0, dk, length, True


# ------------------------------------------------------------------------ the 3-arc solve


def _frame_funcs(sm, thm, k0, k1, trig, s0, s1, c, work):
    """``F`` and its Jacobian ``J`` in ``(sM, thM)`` (the library's ``evalFJ``), and ``ok``;
    ``trig``: ``cos th0, sin th0, cos th1, sin th1`` (fixed over a fit)."""
    c0, c1, c2, c3, c4, c5, c6 = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    c7, c8, c9, c10, c11, c12, c13, c14 = c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14]
    dsm = _div(1.0, c13 + (c14 + sm) * sm)
    dsmsm = dsm * sm
    dk0 = dsm * (c0 * thm + sm * (c1 * thm + c2 - sm * k0) + c3)
    dk1 = dsm * (c0 * thm + sm * (c4 * thm + c5 + sm * k1) + c6)
    dkm = dsmsm * (thm * (c7 - 2 * sm) + c8 * sm + c9)
    km = dsmsm * (c10 * thm + c11 * sm + c12)
    cth0, sth0, cth1, sth1 = trig
    cthm = math.cos(thm)
    sthm = math.sin(thm)
    x00, x01, x02, y00, y01, y02, ok0 = _gfresnel3(dk0, k0, cth0, sth0, work, 0)
    x10, x11, x12, y10, y11, y12, ok1 = _gfresnel3(dk1, -k1, cth1, sth1, work, 1)
    xp0, xp1, xp2, yp0, yp1, yp2, okp = _gfresnel3(dkm, km, cthm, sthm, work, 2)
    xm0, xm1, xm2, ym0, ym1, ym2, okm = _gfresnel3(dkm, -km, cthm, sthm, work, 3)
    ok = ok0 and ok1 and okp and okm
    t0 = xp0 + xm0
    t1 = yp0 + ym0
    f0 = s0 * x00 + s1 * x10 + sm * t0 - 2
    f1 = s0 * y00 + s1 * y10 + sm * t1 - 0
    dsm2 = dsm * dsm
    g0 = -(2 * sm + c14) * dsm2
    g1 = (c13 - sm * sm) * dsm2
    g2 = sm * (sm * c14 + 2 * c13) * dsm2
    dk0_sm = (c0 * thm + c3) * g0 + (c1 * thm + c2) * g1 - k0 * g2
    dk1_sm = (c0 * thm + c6) * g0 + (c4 * thm + c5) * g1 + k1 * g2
    dkm_sm = (c7 * thm + c9) * g1 + (c8 - 2 * thm) * g2
    km_sm = (c10 * thm + c12) * g1 + c11 * g2
    dk0_thm = (c0 + c1 * sm) * dsm
    dk1_thm = (c0 + c4 * sm) * dsm
    dkm_thm = (c7 - 2 * sm) * dsmsm
    km_thm = c10 * dsmsm
    e0 = -0.5 * s0 * y02
    e1 = -0.5 * s1 * y12
    e2 = -0.5 * sm * (ym2 + yp2)
    e3 = sm * (ym1 - yp1)
    e4 = 0.5 * s0 * x02
    e5 = 0.5 * s1 * x12
    e6 = 0.5 * sm * (xm2 + xp2)
    e7 = sm * (xp1 - xm1)
    j00 = e0 * dk0_sm + e1 * dk1_sm + e2 * dkm_sm + e3 * km_sm + t0
    j01 = e0 * dk0_thm + e1 * dk1_thm + e2 * dkm_thm + e3 * km_thm - sm * t1
    j10 = e4 * dk0_sm + e5 * dk1_sm + e6 * dkm_sm + e7 * km_sm + t1
    j11 = e4 * dk0_thm + e5 * dk1_thm + e6 * dkm_thm + e7 * km_thm + sm * t0
    return f0, f1, j00, j01, j10, j11, ok


def _solve2x2(a00, a01, a10, a11, b0, b1):
    """``A x = b`` by LU with full pivoting, the pseudo-inverse when the pivot is below
    ``SOLVE_EPS`` (the library's ``Solve2x2``): ``(factorized, x0, x1)``; ``factorized``
    False when ``A`` is zero."""
    amax = abs(a00)
    tmp = abs(a01)
    ij = 0
    if tmp > amax:
        ij = 1
        amax = tmp
    tmp = abs(a10)
    if tmp > amax:
        ij = 2
        amax = tmp
    tmp = abs(a11)
    if tmp > amax:
        ij = 3
        amax = tmp
    if amax == 0.0:
        return False, 0.0, 0.0
    swap_j = (ij & 1) == 1
    swap_i = (ij & 2) == 2
    # LU of the permuted matrix P A Q
    if swap_i:
        r0c0, r0c1, r1c0, r1c1 = a10, a11, a00, a01
        bi0, bi1 = b1, b0
    else:
        r0c0, r0c1, r1c0, r1c1 = a00, a01, a10, a11
        bi0, bi1 = b0, b1
    if swap_j:
        lu00, lu01, lu10, lu11 = r0c1, r0c0, r1c1, r1c0
    else:
        lu00, lu01, lu10, lu11 = r0c0, r0c1, r1c0, r1c1
    lu10 /= lu00
    lu11 -= lu10 * lu01
    if abs(lu11) < SOLVE_EPS:
        # L^+ P b
        t = (bi0 + lu10 * bi1) / ((1 + lu10 * lu10) * (lu00 * lu00 + lu01 * lu01))
        xj0 = t * lu00
        xj1 = t * lu01
    else:
        xj0 = bi0
        xj1 = bi1 - lu10 * xj0
        xj1 /= lu11
        xj0 = (xj0 - lu01 * xj1) / lu00
    if swap_j:
        return True, xj1, xj0
    return True, xj0, xj1


def _g2_build(x0, y0, theta0, kappa0, x1, y1, theta1, kappa1, c, work):
    """One three-arc G2 fit (the library's ``G2solve3arc::build`` with its defaults).

    Args:
        x0, y0, theta0, kappa0: start pose [m, m, rad, 1/m].
        x1, y1, theta1, kappa1: end pose [m, m, rad, 1/m].
        c: scratch float64 (15,) for the solve's coefficients.
        work: scratch float64 (2 * N_SLOTS, WORK_SIZE) (:func:`new_work`).

    Returns:
        ``(status, theta_start, dk0, length0, dkM, lengthM, dk1, length1)``: the library's
        status (Newton steps, or -1), the first arc's heading [rad], each arc's sharpness
        [1/m^2] and length [m] (NaN where the status is negative).
    """
    nan = math.nan
    fail = (-1, nan, nan, nan, nan, nan, nan, nan)
    dx = x1 - x0
    dy = y1 - y0
    phi = math.atan2(dy, dx)
    lscale = _div(2.0, math.hypot(dx, dy))
    th0 = _range_symm(theta0 - phi)
    th1 = _range_symm(theta1 - phi)
    kk0 = kappa0 / lscale
    kk1 = kappa1 / lscale
    # the G1 clothoid through both poses: the outer arcs' lengths and Newton's start
    ka, sg_dk, sg_len, ok = _g1_standard(th0, th1, work)
    if not ok:
        return fail
    kb = ka + sg_len * sg_dk
    dk = abs(sg_dk)
    l3 = sg_len / 3
    tmp = 0.5 * abs(kk0 - ka) / _DMAX_K
    s0 = l3
    if tmp * s0 > 1:
        s0 = 1 / tmp
    tmp = (abs(kk0 + ka) + s0 * dk) / (2 * _DMAX)
    if tmp * s0 > 1:
        s0 = 1 / tmp
    tmp = 0.5 * abs(kk1 - kb) / _DMAX_K
    s1 = l3
    if tmp * s1 > 1:
        s1 = 1 / tmp
    tmp = (abs(kk1 + kb) + s1 * dk) / (2 * _DMAX)
    if tmp * s1 > 1:
        s1 = 1 / tmp
    dth = abs(th0 - th1) / _2PI
    dth2 = dth * dth
    cs = math.cos(dth2 * dth2 * _PI_2)
    scale = cs * cs * cs
    s0 *= scale
    s1 *= scale
    big_l = (3 * l3 - s0 - s1) / 2
    sq = s0 + big_l
    thm = th0 + sq * (ka + 0.5 * sq * sg_dk)
    th1 = th0 + sg_len * (ka + 0.5 * sg_len * sg_dk)  # the G1 clothoid's end heading
    kk0 *= s0
    kk1 *= s1
    t0 = 2 * th0 + kk0
    t1 = 2 * th1 - kk1
    c[0] = s0 * s1
    c[1] = 2 * s0
    c[2] = 0.25 * ((kk1 - 6 * (kk0 + th0) - 2 * th1) * s0 - 3 * kk0 * s1)
    c[3] = -c[0] * (kk0 + th0)
    c[4] = 2 * s1
    c[5] = 0.25 * ((6 * (kk1 - th1) - kk0 - 2 * th0) * s1 + 3 * kk1 * s0)
    c[6] = c[0] * (kk1 - th1)
    c[7] = -0.5 * (s0 + s1)
    c[8] = th0 + th1 + 0.5 * (kk0 - kk1)
    c[9] = 0.25 * (t1 * s0 + t0 * s1)
    c[10] = 0.5 * (s1 - s0)
    c[11] = 0.5 * (th1 - th0) - 0.25 * (kk0 + kk1)
    c[12] = 0.25 * (t1 * s0 - t0 * s1)
    c[13] = 0.5 * s0 * s1
    c[14] = 0.75 * (s0 + s1)
    # undamped Newton on (sM, thM)
    trig = (math.cos(th0), math.sin(th0), math.cos(th1), math.sin(th1))
    sm = big_l
    it = 0
    converged = False
    while True:
        f0, f1, j00, j01, j10, j11, ok = _frame_funcs(sm, thm, kk0, kk1, trig, s0, s1, c, work)
        if not ok:  # the library's Fresnel assertion throws: caught, not converged
            return fail
        converged = math.hypot(f0, f1) < TOLERANCE
        if converged:
            break
        factorized, d0, d1 = _solve2x2(j00, j01, j10, j11, f0, f1)
        if not factorized:
            break
        sm -= d0
        thm -= d1
        it += 1
        if it >= MAX_ITER:
            break
    if converged:
        converged = math.isfinite(sm) and math.isfinite(thm)
    if not converged:
        return fail
    # the solution, scaled back (the library's buildSolution)
    c0, c1, c2, c3, c4, c5, c6 = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    c7, c8, c9, c10, c11, c12, c13, c14 = c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14]
    dsm = _div(1.0, c13 + (c14 + sm) * sm)
    dk0 = dsm * (c0 * thm + sm * (c1 * thm - kk0 * sm + c2) + c3)
    dk1 = dsm * (c0 * thm + sm * (c4 * thm + kk1 * sm + c5) + c6)
    dkm = dsm * sm * (c7 * thm + sm * (c8 - 2 * thm) + c9)
    km = dsm * sm * (c10 * thm + c11 * sm + c12)
    # the library evaluates the middle arc's start here (not read back); it throws where
    # its Fresnel integrals assert (NaN arguments)
    if _gfresnel_throws(dk0, kk0) or _gfresnel_throws(dkm, -km):
        return fail
    len0 = s0 / lscale
    len1 = s1 / lscale
    len_m = sm / lscale
    r0 = _div(lscale, s0)
    r1 = _div(lscale, s1)
    rm = _div(lscale, sm)
    dk0 *= r0 * r0
    dk1 *= r1 * r1
    dkm *= rm * rm
    km *= rm
    # the library then moves the origin of S1 and SM to their starts (s = -L1, -LM): the
    # Fresnel integrals there assert on NaN, e.g. when the two points coincide (L = 0,
    # dk = inf), and the library returns -1
    s_or = -len1
    if _gfresnel_throws(s_or * dk1 * s_or, kappa1 * s_or):
        return fail
    s_or = -len_m
    if _gfresnel_throws(s_or * dkm * s_or, km * s_or):
        return fail
    return it, phi + th0, dk0, len0, dkm, 2 * len_m, dk1, len1


# ----------------------------------------------------------------------------- the batch


def _put_fit(raw, i, base, x, y, k, fit):
    """Write one fit into ``raw[i, base:base + 18]``, the layout of ``_fit_rows``: the first
    arc ``(x, y, theta_start, k, dk, length)``, the others ``(0, 0, 0, 0, dk, length)``."""
    st, theta_start, dk0, len0, dkm, len_m, dk1, len1 = fit
    for j in range(18):
        raw[i, base + j] = 0.0
    if st < 0:
        for j in range(18):
            raw[i, base + j] = math.nan
        return
    raw[i, base] = x
    raw[i, base + 1] = y
    raw[i, base + 2] = theta_start
    raw[i, base + 3] = k
    raw[i, base + 4] = dk0
    raw[i, base + 5] = len0
    raw[i, base + 10] = dkm
    raw[i, base + 11] = len_m
    raw[i, base + 16] = dk1
    raw[i, base + 17] = len1


def _fit_rows_into(route_code, x1, y1, th1, th2, th3, rows, status, raw):
    """:func:`fit_rows` into preallocated ``status`` (N,) int64 and ``raw`` (N, n_arcs * 6)."""
    n = rows.shape[0]
    c = np.empty(15)
    work = new_work()
    if route_code == 2:
        col = 2 if rows.shape[1] == 4 else 0  # (x2, y2, x3, y3) or (x3, y3)
        for i in range(n):
            x3 = rows[i, col]
            y3 = rows[i, col + 1]
            fit = _g2_build(x1, y1, th1, 0.0, x3, y3, th3, 0.0, c, work)
            status[i] = fit[0]
            _put_fit(raw, i, 0, x1, y1, 0.0, fit)
        return
    for i in range(n):
        x2, y2, x3, y3 = rows[i, 0], rows[i, 1], rows[i, 2], rows[i, 3]
        # kappa2: the signed Menger curvature of p1, p2, p3 (0 where it is undefined)
        ax, ay = x2 - x1, y2 - y1
        bx, by = x3 - x2, y3 - y2
        den = math.hypot(ax, ay) * math.hypot(bx, by) * math.hypot(x3 - x1, y3 - y1)
        k2 = 2.0 * (ax * by - ay * bx) / den if den > 0.0 else 0.0
        fa = _g2_build(x1, y1, th1, 0.0, x2, y2, th2, k2, c, work)  # G2(p1 -> p2)
        fb = _g2_build(x2, y2, th2, k2, x3, y3, th3, 0.0, c, work)  # G2(p2 -> p3)
        status[i] = fa[0] if fa[0] <= fb[0] else fb[0]
        _put_fit(raw, i, 0, x1, y1, 0.0, fa)
        _put_fit(raw, i, 18, x2, y2, k2, fb)


def fit_rows(route_code, x1, y1, th1, th2, th3, rows):
    """The raw G2 fits of ``S2`` for N waypoint rows, exactly the layout of
    :func:`gtp_env.model.paths._fit_rows` (as arrays), checked arguments.

    Args:
        route_code: :data:`ROUTE_CODES` (0 left, 1 straight, 2 right).
        x1, y1: the turn start ``p1`` [m] (``(lane_width / 2, R)``).
        th1, th2, th3: the route's headings at ``p1, p2, p3`` [rad].
        rows: float ``(N, 4)`` ``(x2, y2, x3, y3)`` [m] (rounded as the caller rounds them);
            for ``"right"`` also ``(N, 2)`` ``(x3, y3)``.

    Returns:
        ``status`` int64 (N,): the smaller status of a row's fits (Newton steps, or -1);
        ``raw`` float64 (N, n_arcs * 6): per arc ``(x0, y0, theta0, kappa0, dk, length)``
        [m, m, rad, 1/m, 1/m^2, m]; a fit's first arc carries its start pose (the library's
        ThetaStart), its second and third arcs only ``dk`` and ``length`` (zeros elsewhere);
        two fits per row meeting at ``p2`` with the signed Menger curvature of ``p1, p2, p3``
        for left and straight, one fit for right. A failed fit's 18 entries are NaN (the
        library leaves its previous arcs in place there; ``_fit_rows`` reads those).

    Raises:
        ValueError: an unknown route code or rows of the wrong shape.
    """
    codes = tuple(ROUTE_CODES.values())
    if route_code not in codes:
        raise ValueError(f"route_code must be one of {codes}, got {route_code!r}")
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    widths = (2, 4) if route_code == ROUTE_CODES["right"] else (4,)
    if rows.ndim != 2 or rows.shape[1] not in widths:
        raise ValueError(
            f"rows: expected shape (N, {' or '.join(map(str, widths))}), got {rows.shape}"
        )
    n_arcs = 3 if route_code == ROUTE_CODES["right"] else 6
    status = np.empty(rows.shape[0], dtype=np.int64)
    raw = np.empty((rows.shape[0], 6 * n_arcs))
    fit_rows_into(
        int(route_code), float(x1), float(y1), float(th1), float(th2), float(th3), rows, status, raw
    )
    return status, raw


_div = njit(_div, inline=True)
_c_round = njit(_c_round, inline=True)
_range_symm = njit(_range_symm, inline=True)
_g1_standard = njit(_g1_standard)
_frame_funcs = njit(_frame_funcs)
_solve2x2 = njit(_solve2x2)
_g2_build = njit(_g2_build)
_put_fit = njit(_put_fit)
fit_rows_into = njit(_fit_rows_into)
"""``fit_rows_into(route_code, x1, y1, th1, th2, th3, rows, status, raw)``: :func:`fit_rows`
compiled, writing into preallocated ``status`` (N,) int64 and ``raw`` (N, n_arcs * 6)
float64, unchecked (the caller passes a valid route code, a float64 ``(N, 4)`` array, or
``(N, 2)`` for right, and outputs of the matching shapes; callable from compiled code)."""
