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

The Fresnel integrals follow the library too: ``FresnelCS`` (series below 1, rational
approximation below 6, asymptotic expansion above) and the generalized integrals
``int_0^1 t^k exp(i (a t^2 / 2 + b t + c)) dt``, k < 3, by the Fresnel integrals for
``|a| >= A_THRESHOLD`` and by the series in ``a`` over the ``a = 0`` integrals
(recurrence and reduced Lommel functions) below it.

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
A_THRESHOLD = 0.01
"""Below this ``|a|`` the generalized Fresnel integrals use the series in ``a``."""
A_SERIES_SIZE = 3
"""Terms of that series."""
SOLVE_EPS = 1e-10
"""Pivot below which the 2x2 Newton system counts as singular (pseudo-inverse)."""
WORK_SIZE = 48
"""Length of each scratch row of the ``a = 0`` integrals (at most 3 + 4 * 3 + 2 = 17 used)."""
N_SLOTS = 5
"""Call sites of the generalized Fresnel integrals with a cache of their ``a = 0`` integrals
(each depends on ``b`` alone): the arcs S0, S1, SM+, SM- of the Newton system, the rest."""
_KEY_B = WORK_SIZE - 2
_KEY_NK = WORK_SIZE - 1
"""Columns of a cache row holding its key: ``b`` and its sign (xs, ys rows), ``nk``."""

_PI = math.pi
_PI_2 = math.pi / 2.0
_2PI = 2.0 * math.pi
_1_PI = 0.318309886183790671537767526745
_1_SQRT_PI = 0.564189583547756286948079451561
_HALF_ULP = 5.5e-17
"""Below ``|x| * 2^-54`` (5.55e-17), a term added to ``x`` rounds back to ``x``."""
_DMAX = math.pi
"""Default bound on an outer arc's turning [rad] (library: ``Dmax <= 0`` -> pi)."""
_DMAX_K = math.pi / 8.0
"""Default bound on an outer arc's curvature change [rad] (library: ``dmax <= 0`` -> pi/8)."""

# Rational approximations of the auxiliary functions f and g of FresnelCS (W. J. Thompson,
# "Atlas for computing mathematical functions", 1997, as the library uses them).
_FN = np.array(
    [
        0.49999988085884732562,
        1.3511177791210715095,
        1.3175407836168659241,
        1.1861149300293854992,
        0.7709627298888346769,
        0.4173874338787963957,
        0.19044202705272903923,
        0.06655998896627697537,
        0.022789258616785717418,
        0.0040116689358507943804,
        0.0012192036851249883877,
    ]
)
_FD = np.array(
    [
        1.0,
        2.7022305772400260215,
        4.2059268151438492767,
        4.5221882840107715516,
        3.7240352281630359588,
        2.4589286254678152943,
        1.3125491629443702962,
        0.5997685720120932908,
        0.20907680750378849485,
        0.07159621634657901433,
        0.012602969513793714191,
        0.0038302423512931250065,
    ]
)
_GN = np.array(
    [
        0.50000014392706344801,
        0.032346434925349128728,
        0.17619325157863254363,
        0.038606273170706486252,
        0.023693692309257725361,
        0.007092018516845033662,
        0.0012492123212412087428,
        0.00044023040894778468486,
        -8.80266827476172521e-6,
        -1.4033554916580018648e-8,
        2.3509221782155474353e-10,
    ]
)
_GD = np.array(
    [
        1.0,
        2.0646987497019598937,
        2.9109311766948031235,
        2.6561936751333032911,
        2.0195563983177268073,
        1.1167891129189363902,
        0.57267874755973172715,
        0.19408481169593070798,
        0.07634808341431248904,
        0.011573247407207865977,
        0.0044099273693067311209,
        -0.00009070958410429993314,
    ]
)


# ------------------------------------------------------------------------------ helpers


def new_work():
    """Scratch of the generalized Fresnel integrals, its caches empty: (2 * N_SLOTS, WORK_SIZE)."""
    return np.full((2 * N_SLOTS, WORK_SIZE), np.nan)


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


# ----------------------------------------------------------------------- Fresnel integrals


def _fresnel_cs(y):
    """Fresnel integrals ``C(y), S(y)`` (``int_0^y cos/sin(pi t^2 / 2) dt``) and ``ok``
    (False where the library's asymptotic expansion asserts: NaN argument)."""
    c, s_out, ok, _, _, _ = _fresnel_cs_trig(y)
    return c, s_out, ok


def _fresnel_cs_trig(y):
    """:func:`_fresnel_cs` and, for ``|y| >= 1``, the ``sin, cos`` of ``pi y^2 / 2`` it
    computed on the way: ``(C, S, ok, have_trig, sin, cos)``."""
    eps = 1e-15
    x = y if y > 0 else -y
    ok = True
    have_trig = False
    sin_u = cos_u = 0.0
    if x < 1.0:
        s = _PI_2 * (x * x)
        t = -s * s
        # cosine integral series
        twofn = 0.0
        fact = 1.0
        denterm = 1.0
        numterm = 1.0
        sm = 1.0
        while True:
            twofn += 2.0
            fact *= twofn * (twofn - 1.0)
            denterm += 4.0
            numterm *= t
            term = numterm / (fact * denterm)
            sm += term
            if not abs(term) > eps * abs(sm):
                break
        c = x * sm
        # sine integral series
        twofn = 1.0
        fact = 1.0
        denterm = 3.0
        numterm = 1.0
        sm = 1.0 / 3.0
        while True:
            twofn += 2.0
            fact *= twofn * (twofn - 1.0)
            denterm += 4.0
            numterm *= t
            term = numterm / (fact * denterm)
            sm += term
            if not abs(term) > eps * abs(sm):
                break
        s_out = _PI_2 * sm * (x * x * x)
    elif x < 6.0:
        # rational approximations of f and g
        sumn = 0.0
        sumd = _FD[11]
        for k in range(10, -1, -1):
            sumn = _FN[k] + x * sumn
            sumd = _FD[k] + x * sumd
        f = sumn / sumd
        sumn = 0.0
        sumd = _GD[11]
        for k in range(10, -1, -1):
            sumn = _GN[k] + x * sumn
            sumd = _GD[k] + x * sumd
        g = sumn / sumd
        u = _PI_2 * (x * x)
        sin_u = math.sin(u)
        cos_u = math.cos(u)
        have_trig = True
        c = 0.5 + f * sin_u - g * cos_u
        s_out = 0.5 - f * cos_u - g * sin_u
    else:
        # x >= 6: asymptotic expansions of f and g
        s = _PI * x * x
        t = -1 / (s * s)
        eps10 = 0.1 * eps
        numterm = -1.0
        term = 1.0
        sm = 1.0
        oldterm = 1.0
        while True:
            numterm += 4.0
            term *= numterm * (numterm - 2.0) * t
            sm += term
            absterm = abs(term)
            if not oldterm >= absterm:
                ok = False
                break
            oldterm = absterm
            if not absterm > eps10 * abs(sm):
                break
        f = sm / (_PI * x)
        numterm = -1.0
        term = 1.0
        sm = 1.0
        oldterm = 1.0
        while ok:
            numterm += 4.0
            term *= numterm * (numterm + 2.0) * t
            sm += term
            absterm = abs(term)
            if not oldterm >= absterm:
                ok = False
                break
            oldterm = absterm
            if not absterm > eps10 * abs(sm):
                break
        g = _PI * x
        g = sm / (g * g * x)
        u = _PI_2 * (x * x)
        sin_u = math.sin(u)
        cos_u = math.cos(u)
        have_trig = True
        c = 0.5 + f * sin_u - g * cos_u
        s_out = 0.5 - f * cos_u - g * sin_u
    if y < 0:
        c = -c
        s_out = -s_out
    return c, s_out, ok, have_trig, sin_u, cos_u


def _fresnel_cs3(t):
    """``C_k, S_k`` for k = 0, 1, 2 (the library's ``FresnelCS(3, t, ...)``):
    the Fresnel integrals and their first two moments, and ``ok``."""
    c0, s0, ok, have_trig, ss, cc = _fresnel_cs_trig(t)
    if not have_trig:  # (|t| * |t| is t * t: the same angle, the same sin and cos)
        tt = _PI_2 * (t * t)
        ss = math.sin(tt)
        cc = math.cos(tt)
    c1 = ss * _1_PI
    s1 = (1 - cc) * _1_PI
    c2 = (t * ss - s0) * _1_PI
    s2 = (c0 - t * cc) * _1_PI
    return c0, c1, c2, s0, s1, s2, ok


def _xy_a_large1(a, b):
    """``X_0, Y_0`` of the generalized integral (c = 0) for ``|a| >= A_THRESHOLD``."""
    s = 1.0 if a > 0 else -1.0
    absa = abs(a)
    z = _1_SQRT_PI * math.sqrt(absa)
    ell = s * b * _1_SQRT_PI / math.sqrt(absa)
    g = -0.5 * s * (b * b) / absa
    cg = math.cos(g) / z
    sg = math.sin(g) / z
    cl, sl, ok_l = _fresnel_cs(ell)
    cz, sz, ok_z = _fresnel_cs(ell + z)
    dc0 = cz - cl
    ds0 = sz - sl
    x = cg * dc0 - s * sg * ds0
    y = sg * dc0 + s * cg * ds0
    return x, y, ok_l and ok_z


def _xy_a_large3(a, b):
    """``X_k, Y_k`` (k = 0, 1, 2; c = 0) for ``|a| >= A_THRESHOLD``, and ``ok``."""
    s = 1.0 if a > 0 else -1.0
    absa = abs(a)
    z = _1_SQRT_PI * math.sqrt(absa)
    ell = s * b * _1_SQRT_PI / math.sqrt(absa)
    g = -0.5 * s * (b * b) / absa
    cg = math.cos(g) / z
    sg = math.sin(g) / z
    cl0, cl1, cl2, sl0, sl1, sl2, ok_l = _fresnel_cs3(ell)
    cz0, cz1, cz2, sz0, sz1, sz2, ok_z = _fresnel_cs3(ell + z)
    dc0 = cz0 - cl0
    ds0 = sz0 - sl0
    x0 = cg * dc0 - s * sg * ds0
    y0 = sg * dc0 + s * cg * ds0
    cg /= z
    sg /= z
    dc1 = cz1 - cl1
    ds1 = sz1 - sl1
    dcc = dc1 - ell * dc0
    dss = ds1 - ell * ds0
    x1 = cg * dcc - s * sg * dss
    y1 = sg * dcc + s * cg * dss
    dc2 = cz2 - cl2
    ds2 = sz2 - sl2
    dcc = dc2 + ell * (ell * dc0 - 2 * dc1)
    dss = ds2 + ell * (ell * ds0 - 2 * ds1)
    cg = cg / z
    sg = sg / z
    x2 = cg * dcc - s * sg * dss
    y2 = sg * dcc + s * cg * dss
    return x0, x1, x2, y0, y1, y2, ok_l and ok_z


def _lommel_reduced(mu, nu, b):
    """Reduced Lommel function ``s_{mu,nu}(b)`` by its power series (<= 100 terms)."""
    tmp = 1 / ((mu + nu + 1) * (mu - nu + 1))
    res = tmp
    absb = abs(b)
    for n in range(1, 101):
        tmp *= (-b / (2 * n + mu - nu + 1)) * (b / (2 * n + mu + nu + 1))
        res += tmp
        if abs(tmp) < abs(res) * 1e-50:
            break
        # The library runs on to 1e-50; once a term is below half an ulp of the sum and
        # the terms shrink from here on (|b| below the next denominators), the sum cannot
        # change any more: stop, the same bits.
        if abs(tmp) < abs(res) * _HALF_ULP and absb < 2 * n + 2 + mu - nu + 1:
            break
    return res


def _xy_a_zero(nk, b, xs, ys):
    """``X_k, Y_k = int_0^1 t^k cos/sin(b t) dt`` for k < nk into ``xs``, ``ys``:
    recurrence where it is stable (k < 2 b), reduced Lommel functions above."""
    sb = math.sin(b)
    cb = math.cos(b)
    b2 = b * b
    if abs(b) < 1e-3:
        xs[0] = 1 - (b2 / 6) * (1 - (b2 / 20) * (1 - (b2 / 42)))
        ys[0] = (b / 2) * (1 - (b2 / 12) * (1 - (b2 / 30)))
    else:
        xs[0] = sb / b
        ys[0] = (1 - cb) / b
    fb = math.floor(2 * b)  # C++: int(floor(2 b)) clamped into [1, nk - 1]
    if fb >= nk:
        m = nk - 1
    elif not fb >= 1:
        m = 1
    else:
        m = int(fb)
    for k in range(1, m):
        xs[k] = (sb - k * ys[k - 1]) / b
        ys[k] = (k * xs[k - 1] - cb) / b
    if m < nk:
        aa = b * sb
        dd = sb - b * cb
        bb = b * dd
        cc = -b2 * sb
        r_la = _lommel_reduced(m + 0.5, 1.5, b)
        r_ld = _lommel_reduced(m + 0.5, 0.5, b)
        for k in range(m, nk):
            r_lb = _lommel_reduced(k + 1.5, 0.5, b)
            r_lc = _lommel_reduced(k + 1.5, 1.5, b)
            xs[k] = (k * aa * r_la + bb * r_lb + cb) / (1 + k)
            ys[k] = (cc * r_lc + sb) / (2 + k) + dd * r_ld
            r_la = r_lc
            r_ld = r_lb


def _xy_a_zero_cached(nk, b, work, slot):
    """The rows ``xs, ys`` of ``work`` holding :func:`_xy_a_zero` ``(nk, b)`` for this
    call site (``slot``): recomputed only when ``b`` (its bits) or ``nk`` changed."""
    xs = work[2 * slot]
    ys = work[2 * slot + 1]
    sign = math.copysign(1.0, b)
    if not (xs[_KEY_B] == b and ys[_KEY_B] == sign and xs[_KEY_NK] == nk):
        _xy_a_zero(nk, b, xs, ys)
        xs[_KEY_B] = b
        ys[_KEY_B] = sign
        xs[_KEY_NK] = nk
    return xs, ys


def _xy_a_small1(a, b, work, slot):
    """``X_0, Y_0`` (c = 0) for ``|a| < A_THRESHOLD``: series in ``a`` (A_SERIES_SIZE terms)."""
    p = A_SERIES_SIZE
    xs, ys = _xy_a_zero_cached(4 * p + 3, b, work, slot)
    x = xs[0] - (a / 2) * ys[2]
    y = ys[0] + (a / 2) * xs[2]
    t = 1.0
    aa = -a * a / 4
    for n in range(1, p + 1):
        t *= aa / (2 * n * (2 * n - 1))
        bf = a / (4 * n + 2)
        jj = 4 * n
        x += t * (xs[jj] - bf * ys[jj + 2])
        y += t * (ys[jj] + bf * xs[jj + 2])
    return x, y


def _xy_a_small3(a, b, work, slot):
    """``X_k, Y_k`` (k = 0, 1, 2; c = 0) for ``|a| < A_THRESHOLD``."""
    p = A_SERIES_SIZE
    xs, ys = _xy_a_zero_cached(3 + 4 * p + 2, b, work, slot)
    x0 = xs[0] - (a / 2) * ys[2]
    y0 = ys[0] + (a / 2) * xs[2]
    x1 = xs[1] - (a / 2) * ys[3]
    y1 = ys[1] + (a / 2) * xs[3]
    x2 = xs[2] - (a / 2) * ys[4]
    y2 = ys[2] + (a / 2) * xs[4]
    t = 1.0
    aa = -a * a / 4
    for n in range(1, p + 1):
        t *= aa / (2 * n * (2 * n - 1))
        bf = a / (4 * n + 2)
        jj = 4 * n
        x0 += t * (xs[jj] - bf * ys[jj + 2])
        y0 += t * (ys[jj] + bf * xs[jj + 2])
        x1 += t * (xs[jj + 1] - bf * ys[jj + 3])
        y1 += t * (ys[jj + 1] + bf * xs[jj + 3])
        x2 += t * (xs[jj + 2] - bf * ys[jj + 4])
        y2 += t * (ys[jj + 2] + bf * xs[jj + 4])
    return x0, x1, x2, y0, y1, y2


def _gfresnel1(a, b, cosc, sinc, work, slot):
    """Generalized Fresnel integrals ``int_0^1 cos/sin(a t^2 / 2 + b t + c) dt`` and ``ok``,
    given ``cosc, sinc = cos(c), sin(c)`` (a caller holding ``c`` fixed computes them once)."""
    if abs(a) < A_THRESHOLD:
        xx, yy = _xy_a_small1(a, b, work, slot)
        ok = True
    else:
        xx, yy, ok = _xy_a_large1(a, b)
    return xx * cosc - yy * sinc, xx * sinc + yy * cosc, ok


def _fresnel_arg_throws(x):
    """Whether ``FresnelCS(x)`` asserts in the library: NaN, or (never met) a non-converging
    asymptotic expansion for ``|x| >= 6``."""
    if x != x:
        return True
    if abs(x) < 6.0:
        return False
    return not _fresnel_cs(x)[2]


def _gfresnel_throws(a, b):
    """Whether the library's scalar ``GeneralizedFresnelCS(a, b, c)`` throws, without the
    integrals: only its ``|a| >= A_THRESHOLD`` branch asserts, on the Fresnel arguments of
    :func:`_xy_a_large1` (the same operations)."""
    if abs(a) < A_THRESHOLD:
        return False
    s = 1.0 if a > 0 else -1.0
    absa = abs(a)
    z = _1_SQRT_PI * math.sqrt(absa)
    ell = s * b * _1_SQRT_PI / math.sqrt(absa)
    return _fresnel_arg_throws(ell) or _fresnel_arg_throws(ell + z)


def _gfresnel3(a, b, cosc, sinc, work, slot):
    """``int_0^1 t^k cos/sin(a t^2 / 2 + b t + c) dt`` for k = 0, 1, 2:
    ``(C0, C1, C2, S0, S1, S2, ok)``, given ``cos(c), sin(c)``."""
    if abs(a) < A_THRESHOLD:
        x0, x1, x2, y0, y1, y2 = _xy_a_small3(a, b, work, slot)
        ok = True
    else:
        x0, x1, x2, y0, y1, y2, ok = _xy_a_large3(a, b)
    return (
        x0 * cosc - y0 * sinc,
        x1 * cosc - y1 * sinc,
        x2 * cosc - y2 * sinc,
        x0 * sinc + y0 * cosc,
        x1 * sinc + y1 * cosc,
        x2 * sinc + y2 * cosc,
        ok,
    )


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


new_work = njit(new_work)
_div = njit(_div, inline=True)
_c_round = njit(_c_round, inline=True)
_range_symm = njit(_range_symm, inline=True)
_fresnel_cs_trig = njit(_fresnel_cs_trig)
_fresnel_cs = njit(_fresnel_cs)
_fresnel_cs3 = njit(_fresnel_cs3)
_xy_a_large1 = njit(_xy_a_large1)
_xy_a_large3 = njit(_xy_a_large3)
_lommel_reduced = njit(_lommel_reduced)
_xy_a_zero = njit(_xy_a_zero)
_xy_a_zero_cached = njit(_xy_a_zero_cached)
_xy_a_small1 = njit(_xy_a_small1)
_xy_a_small3 = njit(_xy_a_small3)
_gfresnel1 = njit(_gfresnel1)
_gfresnel3 = njit(_gfresnel3)
_fresnel_arg_throws = njit(_fresnel_arg_throws)
_gfresnel_throws = njit(_gfresnel_throws)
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
