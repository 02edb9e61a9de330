"""Compiled pieces of the environment's step (the hot path of receding play and RL training).

Each is plain Python compiled by numba and computes what the model's public
functions compute, minus their validation and array plumbing (inputs come
from the environment, already checked); tests hold them equal:

- :func:`advance`: one vehicle's rollout of ``k`` steps (the speed plan of
  :mod:`gtp_env.kernels.speed`, then :func:`gtp_env.kernels.paths.sample`), written
  straight into the episode's track buffer, as :func:`gtp_env.model.rollout.rollout`;
- :func:`first_contact`: the gap to collision (eqs. 7-8,
  :func:`gtp_env.kernels.gap.gap_to_collision_pose`) over a chunk of instants;
- :func:`zone_scan`: conflict-zone status (a corner in the intersection box,
  DESIGN.md section 2) over executed points, and the distance of the nearest
  corner to the box at the last one;
- :func:`observation`: the 16 entries of :mod:`gtp_env.envs.observation`
  (:func:`observation_pair`: both agents' at once, from the track buffers);
- :func:`pair_payoff`: every payoff term of the executed pair (eqs. 6-16), as
  :func:`gtp_env.model.payoff.payoff_matrix` of the two one-row trajectories, from
  the track buffers (its own-trajectory and pair passes are the compiled
  kernels of :mod:`gtp_env.kernels.own_terms` and :mod:`gtp_env.kernels.pair`).

Track buffer rows (:data:`ROWS`): ``s, v, x, y, theta, xc, yc, thetac, kappa``.
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env.kernels import njit
from gtp_env.kernels import own_terms as own_terms_kernel
from gtp_env.kernels import pair as pair_kernel
from gtp_env.kernels import paths as path_kernel
from gtp_env.kernels import speed as speed_plan
from gtp_env.kernels.assembly import assemble
from gtp_env.kernels.gap import gap_to_collision_pose

ROWS = ("s", "v", "x", "y", "theta", "xc", "yc", "thetac", "kappa")
"""Rows of a track buffer, in order."""

_plan = speed_plan._compiled
_sample = path_kernel.sample
_own_terms = own_terms_kernel._compiled
_pair_terms = pair_kernel._compiled
_pair_radii = pair_kernel.pair_radii_compiled

PLAYER_PARAMS = (
    "length",
    "width",
    "kappa_max",
    "route",
    "ttc",
    "d_safe",
    "v_max",
    "lane_width",
    "R",
    "off_road_scale",
    "rear",
    "cos_phi",
    "sin_phi",
)
"""Per-player entries of :func:`pair_payoff`'s ``player`` rows (route: ``ROUTE_CODE``)."""
(
    P_LENGTH,
    P_WIDTH,
    P_KAPPA_MAX,
    P_ROUTE,
    P_TTC,
    P_D_SAFE,
    P_V_MAX,
    P_LANE_WIDTH,
    P_R,
    P_OFF_ROAD_SCALE,
    P_REAR,
    P_COS_PHI,
    P_SIN_PHI,
) = range(len(PLAYER_PARAMS))
SHARED_PARAMS = ("no_interaction",)
"""Entries of :func:`pair_payoff`'s ``shared`` array."""
S_NO_INTERACTION = 0
PAIR_PAYOFF_TERMS = (
    "Q",
    "f",
    "penalty",
    "C",
    "I_safe",
    "I_eff",
    "safety_zone",
    "lane_boundary",
    "off_road",
    "curvature_excess",
    "infeasible",
    "min_gtc",
    "arg_min_gtc",
    "collision",
)
"""Columns of :func:`pair_payoff`'s output rows: the player's terms (as
:class:`gtp_env.model.payoff.PlayerPayoff`; ``Q``, ``f``, ``penalty``, ``C`` and
``I_safe`` are left NaN for :func:`complete_pair_payoff`, once eq. 9 is known), then the
shared min GTC [m], the grid index of its first instant and the collision flag (1.0 or
0.0)."""
(
    T_Q,
    T_F,
    T_PENALTY,
    T_C,
    T_I_SAFE,
    T_I_EFF,
    T_ZONE,
    T_LANE,
    T_OFF_ROAD,
    T_CURVATURE,
    T_INFEASIBLE,
    T_MIN_GTC,
    T_ARG_MIN_GTC,
    T_COLLISION,
) = range(len(PAIR_PAYOFF_TERMS))
PATH_TERMS = ("feasible", "max_abs_kappa")
"""Columns of :func:`pair_payoff`'s ``path_terms`` rows."""
PATH_FEASIBLE, PATH_MAX_ABS_KAPPA = range(len(PATH_TERMS))


def _advance(seg, s_end, v_c, tau, k, params, gl_u, gl_w2, buf, n0):
    """Roll one vehicle ``k`` steps on from its point ``n0 - 1`` of ``buf``; write the
    points 1..k into ``buf[:, n0 : n0 + k]``; return stop_skipped.

    ``seg`` (7, 1, K): the one-row path's segment arrays (``PathBatch.packed``),
    ``s_end`` (1,); ``v_c`` [m/s], ``tau`` [s]; ``params``: a_max, b_max, b_plan,
    a_lat, dt, ds, s_stop, stop_reach, phi, cx, cy (:data:`ADVANCE_PARAMS`).
    """
    s_out = np.empty((1, k + 1))
    v_out = np.empty((1, k + 1))
    skipped = np.zeros(1, dtype=np.bool_)
    a_max, b_max, b_plan, a_lat, dt, ds, s_stop, stop_reach, phi, cx, cy = (
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
        params[6],
        params[7],
        params[8],
        params[9],
        params[10],
    )
    _plan(
        seg[0],
        seg[4],
        seg[5],
        seg[6],
        buf[0, n0 - 1 : n0],
        buf[1, n0 - 1 : n0],
        np.array([v_c]),
        np.array([tau]),
        a_max,
        b_max,
        b_plan,
        a_lat,
        dt,
        k,
        ds,
        s_stop,
        stop_reach,
        s_out,
        v_out,
        skipped,
    )
    hi = n0 + k
    _sample(
        seg[0],
        seg[1],
        seg[2],
        seg[3],
        seg[4],
        seg[5],
        s_end,
        s_out[:, 1:],
        gl_u,
        gl_w2,
        phi,
        cx,
        cy,
        buf[5:6, n0:hi],
        buf[6:7, n0:hi],
        buf[7:8, n0:hi],
        buf[8:9, n0:hi],
        buf[2:3, n0:hi],
        buf[3:4, n0:hi],
        buf[4:5, n0:hi],
    )
    for i in range(k):
        buf[0, n0 + i] = s_out[0, i + 1]
        buf[1, n0 + i] = v_out[0, i + 1]
    return skipped[0]


ADVANCE_PARAMS = (
    "a_max",
    "b_max",
    "b_plan",
    "a_lat",
    "dt",
    "ds",
    "s_stop",
    "stop_reach",
    "phi",
    "cx",
    "cy",
)
"""The entries of :func:`advance`'s ``params`` array, in order."""


def _first_contact(buf_a, buf_b, lo, hi, hla, hwa, hlb, hwb, gtc):
    """GTC over points lo..hi-1 of two track buffers into ``gtc[:hi - lo]``; the first
    index (from 0) with GTC <= 0, or -1."""
    for i in range(lo, hi):
        ta, tb = buf_a[4, i], buf_b[4, i]
        g = gap_to_collision_pose(
            buf_a[2, i],
            buf_a[3, i],
            math.cos(ta),
            math.sin(ta),
            hla,
            hwa,
            buf_b[2, i],
            buf_b[3, i],
            math.cos(tb),
            math.sin(tb),
            hlb,
            hwb,
        )
        gtc[i - lo] = g
        if g <= 0.0:
            return i - lo
    return -1


def _zone_scan(buf, lo, hi, hl, hw, lw, R, entered, cleared):
    """Conflict-zone status over points lo..hi-1: ``(entered, cleared, inside at the
    last point, distance of its nearest corner to the box [m])``."""
    inside = False
    dist = 0.0
    for i in range(lo, hi):
        if cleared and i < hi - 1:
            continue  # entered and cleared stay set: only the last point is still read
        x, y, th = buf[5, i], buf[6, i], buf[7, i]
        c, s = math.cos(th), math.sin(th)
        inside = False
        dist = math.inf
        last = i == hi - 1
        for sl in (1.0, -1.0):
            for sw in (-1.0, 1.0):
                px = x + sl * hl * c - sw * hw * s
                py = y + sl * hl * s + sw * hw * c
                if -lw <= px <= lw and R <= py <= R + 2.0 * lw:
                    inside = True
                if last:  # the distance is reported for the last point only
                    ddx = max(abs(px) - lw, 0.0)
                    ddy = max(max(R - py, py - (R + 2.0 * lw)), 0.0)
                    dist = min(dist, math.hypot(ddx, ddy))
        if inside:
            entered = True
        elif entered:
            cleared = True
    return entered, cleared, inside, dist


def _observation(
    xc,
    yc,
    thc,
    x,
    y,
    th,
    v,
    s,
    length,
    zone,
    committed,
    ox,
    oy,
    oth,
    ov,
    ozone,
    R,
    P,
    v_max,
    t_frac,
    low,
    high,
    out,
):
    """The observation of ``own`` against ``other`` (layout: gtp_env.envs.observation)."""
    c, sn = math.cos(th), math.sin(th)
    dx, dy = ox - x, oy - y
    dth = oth - th
    raw = (
        xc / P,
        (yc - R) / P,
        math.cos(thc),
        math.sin(thc),
        v / v_max,
        s / P,
        -(s + 0.5 * length) / P,
        zone / P,
        1.0 if committed else 0.0,
        (c * dx + sn * dy) / P,
        (-sn * dx + c * dy) / P,
        math.cos(dth),
        math.sin(dth),
        ov / v_max,
        ozone / P,
        t_frac,
    )
    for j in range(16):
        out[j] = min(max(np.float32(raw[j]), low[j]), high[j])


def _observation_pair(
    buf_a, ia, za, ca, la, buf_b, ib, zb, cb, lb, R, P, v_max, t_frac, low, high, out
):
    """Both observations, ``out[0]`` of vehicle a and ``out[1]`` of b, from the points
    ``ia`` / ``ib`` of their track buffers, signed zone distances ``za`` / ``zb``,
    committed flags ``ca`` / ``cb`` and lengths ``la`` / ``lb``."""
    for own in range(2):
        bo, io, zo, co, lo_ = (buf_a, ia, za, ca, la) if own == 0 else (buf_b, ib, zb, cb, lb)
        bt, it, zt = (buf_b, ib, zb) if own == 0 else (buf_a, ia, za)
        _observation(
            bo[5, io],
            bo[6, io],
            bo[7, io],
            bo[2, io],
            bo[3, io],
            bo[4, io],
            bo[1, io],
            bo[0, io],
            lo_,
            zo,
            co,
            bt[2, it],
            bt[3, it],
            bt[4, it],
            bt[1, it],
            zt,
            R,
            P,
            v_max,
            t_frac,
            low,
            high,
            out[own],
        )


def _block_sum(a, lo, n):
    """``a[lo : lo + n].sum()`` for ``n <= 128``, in numpy's order (8 running sums)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r = a[lo : lo + 8].copy()
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for j in range(i, n):
        res += a[lo + j]
    return res


def _pairwise_sum(a, n):
    """``a[:n].sum()`` in numpy's pairwise order (blocks of at most 128 elements, halves
    above), so that it equals ``np.add.reduce`` to the last bit. Iterative: numba's
    cache does not hold recursive functions."""
    if n <= 128:
        return _block_sum(a, 0, n)
    # post-order walk of numpy's split tree; a node is (lo, n, its halves are summed)
    nodes = np.empty((64, 3), dtype=np.int64)
    sums = np.empty(64)
    top, n_sums = 1, 0
    nodes[0, 0], nodes[0, 1], nodes[0, 2] = 0, n, 0
    while top > 0:
        top -= 1
        lo, m, merge = nodes[top, 0], nodes[top, 1], nodes[top, 2]
        if merge:
            n_sums -= 1
            sums[n_sums - 1] += sums[n_sums]
        elif m <= 128:
            sums[n_sums] = _block_sum(a, lo, m)
            n_sums += 1
        else:
            half = m // 2
            half -= half % 8
            nodes[top, 0], nodes[top, 1], nodes[top, 2] = lo, m, 1
            nodes[top + 1, 0], nodes[top + 1, 1], nodes[top + 1, 2] = lo + half, m - half, 0
            nodes[top + 2, 0], nodes[top + 2, 1], nodes[top + 2, 2] = lo, half, 0
            top += 3
    return sums[0]


def _pair_payoff(buf_e, buf_o, n, path_terms, player, shared, out):
    """Both players' payoff terms of the first ``n`` points of two track buffers, but
    for those that need ``I_safe`` (:func:`complete_pair_payoff` adds them).

    ``path_terms`` (2, :data:`PATH_TERMS`): each player's ``feasible`` (1.0 / 0.0) and
    ``max_abs_kappa`` [1/m]; ``player`` (2, :data:`PLAYER_PARAMS`), ``shared``
    (:data:`SHARED_PARAMS`); ``out`` (2, :data:`PAIR_PAYOFF_TERMS`), row 0 the ego's.
    """
    D = np.empty((2, 1, n))
    cos = np.empty((2, 1, n))
    sin = np.empty((2, 1, n))
    in_zone = np.empty((2, 1, n), dtype=np.bool_)
    lane, off = np.empty(1), np.empty(1)
    for p in range(2):
        buf, pr = (buf_e, player[0]) if p == 0 else (buf_o, player[1])
        for k in range(n):
            D[p, 0, k] = pr[P_TTC] * buf[1, k] + 0.5 * pr[P_LENGTH]  # eq. 12
        v_mean = _pairwise_sum(buf[1], n) / n
        _own_terms(
            buf[5:6, :n],
            buf[6:7, :n],
            buf[7:8, :n],
            D[p],
            0.5 * pr[P_WIDTH] + pr[P_D_SAFE],
            pr[P_LENGTH],
            pr[P_WIDTH],
            pr[P_LANE_WIDTH],
            pr[P_R],
            int(pr[P_ROUTE]),
            pr[P_COS_PHI],
            pr[P_SIN_PHI],
            lane,
            off,
            in_zone[p],
            cos[p],
            sin[p],
        )
        row = out[p]
        row[T_Q] = row[T_F] = row[T_PENALTY] = row[T_C] = row[T_I_SAFE] = math.nan
        row[T_LANE] = max(lane[0], 0.0)
        row[T_OFF_ROAD] = off[0] / pr[P_OFF_ROAD_SCALE]
        row[T_CURVATURE] = max(path_terms[p, PATH_MAX_ABS_KAPPA] / pr[P_KAPPA_MAX] - 1.0, 0.0)
        row[T_I_EFF] = abs(pr[P_V_MAX] - v_mean) / pr[P_V_MAX]  # eq. 6
        row[T_INFEASIBLE] = 1.0 if path_terms[p, PATH_FEASIBLE] < 0.5 else 0.0
    pe, po = player[0], player[1]
    r_e, r_o, lb_r = _pair_radii(pe[P_LENGTH], pe[P_WIDTH], po[P_LENGTH], po[P_WIDTH])
    min_gtc, arg = np.empty((1, 1)), np.empty((1, 1), dtype=np.int64)
    zone_e, zone_o = np.empty((1, 1)), np.empty((1, 1))
    collision = np.empty((1, 1), dtype=np.bool_)
    _pair_terms(
        buf_e[2:3, :n],
        buf_e[3:4, :n],
        cos[0],
        sin[0],
        D[0],
        in_zone[0],
        buf_o[2:3, :n],
        buf_o[3:4, :n],
        cos[1],
        sin[1],
        D[1],
        in_zone[1],
        pe[P_LENGTH],
        pe[P_WIDTH],
        po[P_LENGTH],
        po[P_WIDTH],
        0.5 * pe[P_WIDTH] + pe[P_D_SAFE],
        0.5 * po[P_WIDTH] + po[P_D_SAFE],
        pe[P_REAR],
        po[P_REAR],
        r_e,
        r_o,
        lb_r,
        shared[S_NO_INTERACTION],
        min_gtc,
        arg,
        zone_e,
        zone_o,
        collision,
    )
    for p in range(2):
        row = out[p]
        row[T_ZONE] = zone_e[0, 0] if p == 0 else zone_o[0, 0]
        row[T_MIN_GTC], row[T_ARG_MIN_GTC] = min_gtc[0, 0], arg[0, 0]
        row[T_COLLISION] = 1.0 if collision[0, 0] else 0.0


def _complete_pair_payoff(out, i_safe, weights):
    """Fill ``Q``, ``f``, ``penalty``, ``C`` and ``I_safe`` of both rows of a
    :func:`pair_payoff` output from the safety indicator (eq. 9) by the one assembly
    (:func:`gtp_env.kernels.assembly.assemble`; ``weights``: its ``WEIGHTS``)."""
    for p in range(2):
        row = out[p]
        C, penalty, f, Q = assemble(
            row[T_ZONE],
            row[T_LANE],
            row[T_OFF_ROAD],
            row[T_CURVATURE],
            row[T_INFEASIBLE] > 0.5,
            i_safe,
            row[T_I_EFF],
            weights,
        )
        row[T_Q], row[T_F], row[T_PENALTY], row[T_C], row[T_I_SAFE] = Q, f, penalty, C, i_safe


_block_sum = njit(_block_sum, inline=True)
_pairwise_sum = njit(_pairwise_sum)
advance = njit(_advance)
first_contact = njit(_first_contact)
zone_scan = njit(_zone_scan)
_observation = observation = njit(_observation)
observation_pair = njit(_observation_pair)
pair_payoff = njit(_pair_payoff)
complete_pair_payoff = njit(_complete_pair_payoff)
