"""The solver's payoff call in two compiled calls: strategy rows against one trajectory.

A best-response search asks many times per solve for Q (eq. 15) of a batch of one
player's strategies against the other player's one trajectory
(:meth:`agents.gtp.game.Game.payoffs_against`). The steps of that question, each a
compiled kernel already, are chained here so that the Python between them goes:

:func:`respond` (before eq. 9's exponential)
    1. each row's known payoff or bound (:func:`gtp_env.kernels.rowtable.lookup_payoffs`);
    2. the distinct rows left, with the player's committed waypoints if any;
    3. their paths from the store, the missing ones fitted (:func:`stored_paths`: the G2
       fits of :mod:`gtp_env.kernels.g2fit`, assembled by
       :func:`gtp_env.kernels.paths.assemble`, as ``build_paths`` does);
    4. speed plans, bounds and own terms (:func:`gtp_env.kernels.respond.plan_own`);
    5. the pair terms of the rows under their thresholds (:mod:`gtp_env.kernels.pair`).

:func:`finish` (after it)
    6. the assembly of Q (:func:`gtp_env.kernels.assembly.assemble`), the tables updated
       and every row's answer filled in.

The exponential of eq. 9 stays numpy's, between the two
(:func:`gtp_env.model.payoff.safety_indicator`), so every number is the one that
:func:`gtp_env.model.payoff.strategy_payoffs_against` computes, to the last bit.
"""

from __future__ import annotations

import numpy as np

from gtp_env.kernels import assembly, g2fit, njit
from gtp_env.kernels import pair as pair_kernel
from gtp_env.kernels import paths as path_kernel
from gtp_env.kernels import respond as respond_kernel
from gtp_env.kernels.rowtable import lookup_paths, lookup_payoffs, store_paths

RIGHT = path_kernel.ROUTE_CODES["right"]

FIT = ("route", "x1", "y1", "th1", "th2", "th3", "exit_length")
"""The first entries of a store's constants (:data:`STORE`), what its fits read: the
route's code (:data:`gtp_env.kernels.paths.ROUTE_CODES`), the turn start ``p1`` [m],
the headings at ``p1, p2, p3`` [rad], the exit length [m]."""


def _stored_paths(wp, b, index, seg, rows, feasible, count, fit, consts, gl_u, gl_w2, idx):
    """Store indices ``idx`` (N,) of waypoint rows ``wp`` (N, 4) [m] (their bits ``b``),
    fitting and keeping the rows not stored yet (each distinct row once; a store that
    would overflow starts over). ``count`` (1,): the rows stored, updated."""
    n = wp.shape[0]
    capacity = seg.shape[1]
    missing = np.empty(n, dtype=np.int64)
    m = lookup_paths(b, index, idx, missing)
    if m == 0:
        return
    if count[0] + m > capacity:  # full: start over
        index.clear()
        count[0] = 0
        m = lookup_paths(b, index, idx, missing)
        if m > capacity:
            raise ValueError("a batch has more distinct waypoint rows than the path store holds")
    route = int(fit[0])
    new = np.empty((m, 4))
    for j in range(m):
        for c in range(4):
            new[j, c] = np.round(wp[missing[j], c], 9)  # as build_paths rounds them
    n_arcs = 3 if route == RIGHT else 6
    status = np.empty(m, dtype=np.int64)
    raw = np.empty((m, 6 * n_arcs))
    g2fit.fit_rows_into(route, fit[1], fit[2], fit[3], fit[4], fit[5], new, status, raw)
    k = seg.shape[2]
    new_seg = np.empty((7, m, k))
    new_feasible = np.empty(m, dtype=np.bool_)
    kappa_end = np.empty((2, m))
    path_kernel.assemble(
        route, new, status, raw, consts, gl_u, gl_w2, new_seg, new_feasible, kappa_end
    )
    at = count[0]
    for j in range(m):
        for f in range(7):
            for c in range(k):
                seg[f, at + j, c] = new_seg[f, j, c]
        rows[0, at + j] = kappa_end[1, j] + fit[6]  # s_end
        rows[1, at + j] = kappa_end[0, j]  # max_abs_kappa
        rows[2, at + j] = kappa_end[1, j]  # curve_end
        feasible[at + j] = new_feasible[j]
    store_paths(b, missing[:m], at, index, idx)
    count[0] = at + m


stored_paths = njit(_stored_paths, nogil=False)  # the path store is the process's


PLAYER = ("s0", "v0", "route", "n_steps", "has_fixed", "is_ego", "x2", "y2", "x3", "y3")
"""Entries of :func:`respond`'s ``player`` array: the player's arc length [m] and speed
[m/s] now, its route's code (:data:`gtp_env.kernels.own_terms.ROUTE_CODE`), the time
steps, whether its waypoints are committed (1.0) and to which [m], and whether it is the
ego (1.0)."""
STORE = FIT + ("consts",)
"""A store's ``fit`` array: :data:`FIT`, then the assembly constants of
:func:`gtp_env.kernels.paths.assemble`."""
Q, BAR, BOUND = range(3)
"""Rows of :func:`respond`'s float work array (N each): every row's answer; the threshold
of each row to evaluate; its bound, then its Q."""
SLOT, NEED, KEPT = range(3)
"""Rows of its int work array: each row's entry among the rows to evaluate (-1: known);
those rows (their first occurrences); the ones under their thresholds."""


def _respond(x, above, use_above, memo, bounds, index, seg_store, rows_store, feas_store,
             count, store, player, params, other, oz, pair_sizes, iwork, fwork):  # fmt: skip
    """Steps 1-5 of the module docstring for the strategy rows ``x`` (N, 6).

    ``store``: the path store's :data:`STORE` array; ``player``: :data:`PLAYER`;
    ``params``: :data:`gtp_env.kernels.respond.PARAMS`; ``other`` (5, 1, T): the other
    trajectory's position [m], cos and sin of its heading and semi-major axis [m], and
    ``oz`` (1, T) its conflict-zone occupancy; ``pair_sizes``: le, we, lo, wo, de, do,
    rear_e, rear_o, r_e, r_o, lb_r, the no-interaction gap (the pair kernel's, ego first);
    ``iwork`` (3, N) int64 and ``fwork`` (3, N) float64: :data:`SLOT`... and :data:`Q`...

    Returns:
        ``(m, n_kept, min_gtc, zone, own)``: the distinct rows to evaluate (the first
        ``m`` of ``iwork[NEED]``, their bounds in ``fwork[BOUND]``), how many are under
        their thresholds (``iwork[KEPT]``, indices into them), and those rows' min GTC,
        own safety zone (n_kept,) and own terms (5, n_kept).
    """
    q, need_bar, bound = fwork[Q], fwork[BAR], fwork[BOUND]
    slot, need_rows, kept = iwork[SLOT], iwork[NEED], iwork[KEPT]
    fit, consts = store[: len(FIT)], store[len(FIT) :]
    s0, v0, route, n_steps = player[0], player[1], int(player[2]), int(player[3])
    has_fixed, is_ego = player[4] > 0.5, player[5] > 0.5
    fixed_wp = player[6:10]
    gl_u, gl_w2 = path_kernel.GL_U, path_kernel.GL_W2
    ox, oy, oc, osn, od = other[0], other[1], other[2], other[3], other[4]
    b = x.view(np.int64)
    m = lookup_payoffs(b, above, use_above, memo, bounds, q, slot, need_rows, need_bar)
    n_rows = len(assembly.OWN_ROWS)
    if m == 0:
        return 0, 0, np.empty(0), np.empty(0), np.empty((n_rows, 0))
    wp = np.empty((m, 4))
    vc = np.empty(m)
    tau = np.empty(m)
    thr = np.empty(m)
    for j in range(m):
        i = need_rows[j]
        for c in range(4):
            wp[j, c] = fixed_wp[c] if has_fixed else x[i, c]
        vc[j] = x[i, 4]
        tau[j] = x[i, 5]
        thr[j] = need_bar[j] if use_above else np.inf
    idx = np.empty(m, dtype=np.int64)
    stored_paths(
        wp, wp.view(np.int64), index, seg_store, rows_store, feas_store, count, fit, consts,
        gl_u, gl_w2, idx,
    )  # fmt: skip
    k = seg_store.shape[2]
    seg = np.empty((7, m, k))
    s_end = np.empty(m)
    kap = np.empty(m)
    feasible = np.empty(m, dtype=np.bool_)
    for j in range(m):
        for f in range(7):
            for c in range(k):
                seg[f, j, c] = seg_store[f, idx[j], c]
        s_end[j] = rows_store[0, idx[j]]
        kap[j] = rows_store[1, idx[j]]
        feasible[j] = feas_store[idx[j]]
    n_kept, xs, ys, cos_w, sin_w, D, in_zone, own = respond_kernel._plan_own_compiled(
        seg, s_end, feasible, kap, np.full(m, s0), np.full(m, v0), vc, tau, thr, params, route,
        n_steps, gl_u, gl_w2, bound, kept,
    )  # fmt: skip
    if n_kept == 0:
        return m, 0, np.empty(0), np.empty(0), own
    p = pair_sizes
    mine = (xs, ys, cos_w, sin_w, D, in_zone)
    theirs = (ox, oy, oc, osn, od, oz)
    first, second = (mine, theirs) if is_ego else (theirs, mine)  # the kernel: ego first
    shape = (n_kept, 1) if is_ego else (1, n_kept)
    out_gtc = np.empty(shape)
    out_ze = np.empty(shape)
    out_zo = np.empty(shape)
    pair_kernel._compiled(
        *first, *second, p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10],
        p[11], out_gtc, np.empty(shape, dtype=np.int64), out_ze, out_zo,
        np.empty(shape, dtype=np.bool_),
    )  # fmt: skip
    own_zone = out_ze if is_ego else out_zo
    min_gtc = out_gtc.reshape(n_kept)
    zone = own_zone.reshape(n_kept)
    return m, n_kept, min_gtc, zone, own


respond = njit(_respond, nogil=False)  # it writes to the process's path store


def _finish(x, m, n_kept, i_safe, zone, own, weights, memo, bounds, iwork, fwork):
    """Step 6 of the module docstring: Q of the kept rows (eqs. 13, 15, 16) into their
    ``fwork[BOUND]`` entries, the exact ones into ``memo``, the others into ``bounds``,
    and every waiting row's answer into ``fwork[Q]``."""
    q, bound = fwork[Q], fwork[BOUND]
    slot, need_rows, kept = iwork[SLOT], iwork[NEED], iwork[KEPT]
    b = x.view(np.int64)
    exact = np.zeros(m, dtype=np.bool_)
    for r in range(n_kept):
        _, _, _, q_row = assembly.assemble(
            zone[r],
            own[assembly.LANE, r],
            own[assembly.OFF_ROAD, r],
            own[assembly.CURVATURE, r],
            own[assembly.INFEASIBLE, r] > 0.5,
            i_safe[r],
            own[assembly.I_EFF, r],
            weights,
        )
        bound[kept[r]] = q_row
        exact[kept[r]] = True
    for j in range(m):
        i = need_rows[j]
        k = (b[i, 0], b[i, 1], b[i, 2], b[i, 3], b[i, 4], b[i, 5])
        if exact[j]:
            memo[k] = bound[j]
        else:
            bounds[k] = bound[j]
    for i in range(q.shape[0]):
        if slot[i] >= 0:
            q[i] = bound[slot[i]]


finish = njit(_finish)
