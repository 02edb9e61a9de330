"""Fresnel and generalized Fresnel integrals, compiled, as pyclothoids 0.2.0 computes them.

The integrals behind the three-arc G2 fit of :mod:`gtp_env.kernels.g2fit` (paper eqs. 1-2):
``FresnelCS`` (``C(y), S(y) = int_0^y cos/sin(pi t^2 / 2) dt``: series below 1, rational
approximation below 6, asymptotic expansion above) and the generalized integrals
``int_0^1 t^k exp(i (a t^2 / 2 + b t + c)) dt``, k < 3, by the Fresnel integrals for
``|a| >= A_THRESHOLD`` and by the series in ``a`` over the ``a = 0`` integrals (recurrence
and reduced Lommel functions) below it. The same floating-point operations in the same
order as the library's C++ (no fastmath), so the fits built on them keep its bits; series
terms below half an ulp of their sum are skipped, and the ``a = 0`` integrals are cached per
call site by ``b`` in a scratch array (:func:`new_work`).
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env.kernels import njit

A_THRESHOLD = 0.01
"""Below this ``|a|`` the generalized Fresnel integrals use the series in ``a``."""
A_SERIES_SIZE = 3
"""Terms of that series."""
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


# ---------------------------------------------------------------------------- scratch


def new_work():
    """Scratch of the generalized Fresnel integrals, its caches empty: (2 * N_SLOTS, WORK_SIZE)."""
    return np.full((2 * N_SLOTS, WORK_SIZE), np.nan)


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


new_work = njit(new_work)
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
