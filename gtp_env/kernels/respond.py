"""One player's strategies against one trajectory of the other: the solver's inner loop.

The solver's best-response searches ask, many times per solve, for the payoff Q of a
batch of one player's strategies against the other player's one trajectory
(:func:`gtp_env.model.payoff.strategy_payoffs_against`). :func:`plan_own` is the
player's part of that question in one compiled call, from its paths' segments:

1. the speed plan (:mod:`gtp_env.kernels.speed`) of every row;
2. each row's lower bound of Q, ``w_eff I_eff + lambda * max(curvature excess,
   infeasible violation)`` (what :func:`gtp_env.model.payoff.payoff_lower_bound`
   computes, with numpy's summation order: :func:`gtp_env.kernels.step.pairwise_sum`);
   a row whose bound reaches its threshold ``above`` stops here;
3. for the rows left: the sampled trajectory (:func:`gtp_env.kernels.paths.sample`),
   the ellipse's semi-major axis (eq. 12), the own-trajectory terms
   (:mod:`gtp_env.kernels.own_terms`) and the rows of the assembly
   (:data:`gtp_env.kernels.assembly.OWN_ROWS`).

It calls the same compiled functions as the model's rollout and payoff, in the same
order on the same values, so its numbers are theirs to the last bit (tested): it saves
the Python between them and the arrays of the rows the bound rules out.
"""

from __future__ import annotations

import numpy as np

from gtp_env.kernels import assembly, njit
from gtp_env.kernels import own_terms as own_kernel
from gtp_env.kernels import paths as path_kernel
from gtp_env.kernels import speed as speed_kernel
from gtp_env.kernels.step import _pairwise_sum as pairwise_sum

PARAMS = (
    "a_max",
    "b_max",
    "b_plan",
    "a_lat",
    "dt",
    "ds",
    "s_stop",
    "stop_reach",
    "kappa_max",
    "w_eff",
    "penalty_lambda",
    "infeasible_violation",
    "v_max",
    "ttc",
    "half_length",
    "length",
    "width",
    "d",
    "lane_width",
    "R",
    "phi",
    "cos_phi",
    "sin_phi",
    "cx",
    "cy",
    "off_road_scale",
)
"""Entries of :func:`plan_own`'s ``params`` array, in order: the speed plan's limits
[m/s^2], step [s], grid [m], stop position and reach [m]; ``kappa_max`` [1/m]; the
payoff's ``w_eff``, ``lambda``, infeasible violation, ``V_max`` [m/s]; TTC [s]; half the
length, the length, width and semi-minor axis ``d`` of the safety ellipse [m]; the road
[m]; the approach's rotation [rad], its cosine and sine; the intersection centre [m];
the off-road scale [m]."""
(
    A_MAX,
    B_MAX,
    B_PLAN,
    A_LAT,
    DT,
    DS,
    S_STOP,
    STOP_REACH,
    KAPPA_MAX,
    W_EFF,
    PENALTY_LAMBDA,
    INFEASIBLE_VIOLATION,
    V_MAX,
    TTC,
    HALF_LENGTH,
    LENGTH,
    WIDTH,
    SEMI_MINOR,
    LANE_WIDTH,
    ROAD_R,
    PHI,
    COS_PHI,
    SIN_PHI,
    CX,
    CY,
    OFF_ROAD_SCALE,
) = range(len(PARAMS))


def _plan_own(
    seg,
    s_end,
    feasible,
    max_abs_kappa,
    s0,
    v0,
    v_c,
    tau,
    above,
    params,
    route,
    n_steps,
    gl_u,
    gl_w2,
    bound,
    kept,
):
    n, n_seg = seg.shape[1], seg.shape[2]
    T = n_steps + 1
    p = params
    # -- 1. a bound before the speed plan: each step's speed is at most u, the recursion
    # of the plan's own limits (accelerate at a_max up to v_c, brake at b_max, >= 0)
    u = np.empty(T)
    plan = np.empty(n, dtype=np.int64)
    n_plan = 0
    a_dt, b_dt = p[A_MAX] * p[DT], p[B_MAX] * p[DT]
    for i in range(n):
        curv = max(max_abs_kappa[i] / p[KAPPA_MAX] - 1.0, 0.0)
        worst = curv if feasible[i] else max(curv, p[INFEASIBLE_VIOLATION])
        bound[i] = -np.inf
        if above[i] < np.inf:
            cap = v_c[i] + 1e-9  # the plan's sqrt of a squared speed may pass v_c by an ulp
            u[0] = v0[i]
            for k in range(n_steps):
                u[k + 1] = max(max(min(u[k] + a_dt, cap), u[k] - b_dt), 0.0)
            mean = pairwise_sum(u, T) / T
            eff = (p[V_MAX] - mean) / p[V_MAX] if mean <= p[V_MAX] else 0.0
            bound[i] = p[W_EFF] * eff + p[PENALTY_LAMBDA] * worst
        if bound[i] < above[i]:
            plan[n_plan] = i
            n_plan += 1
    if n_plan == 0:
        return _no_rows(T)
    # -- 2. the speed plan of the rows left
    sub = np.empty((7, n_plan, n_seg))
    s0_p, v0_p, vc_p, tau_p = np.empty(n_plan), np.empty(n_plan), np.empty(n_plan), np.empty(n_plan)
    for r in range(n_plan):
        i = plan[r]
        for f in range(7):
            for j in range(n_seg):
                sub[f, r, j] = seg[f, i, j]
        s0_p[r], v0_p[r], vc_p[r], tau_p[r] = s0[i], v0[i], v_c[i], tau[i]
    s_all = np.empty((n_plan, T))
    v_all = np.empty((n_plan, T))
    skipped = np.zeros(n_plan, dtype=np.bool_)
    speed_kernel._compiled(
        sub[0],
        sub[4],
        sub[5],
        sub[6],
        s0_p,
        v0_p,
        vc_p,
        tau_p,
        p[A_MAX],
        p[B_MAX],
        p[B_PLAN],
        p[A_LAT],
        p[DT],
        n_steps,
        p[DS],
        p[S_STOP],
        p[STOP_REACH],
        s_all,
        v_all,
        skipped,
    )
    # -- 3. the lower bound of Q: w_eff I_eff (eq. 6) + lambda max(curvature, infeasible)
    i_eff = np.empty(n_plan)
    m = 0
    for r in range(n_plan):
        i = plan[r]
        i_eff[r] = abs(p[V_MAX] - pairwise_sum(v_all[r], T) / T) / p[V_MAX]
        curv = max(max_abs_kappa[i] / p[KAPPA_MAX] - 1.0, 0.0)
        worst = curv if feasible[i] else max(curv, p[INFEASIBLE_VIOLATION])
        bound[i] = p[W_EFF] * i_eff[r] + p[PENALTY_LAMBDA] * worst
        if bound[i] < above[i]:
            kept[m] = r  # a row of the planned ones, for now
            m += 1
    if m == 0:
        return _no_rows(T)
    # -- 4. the rows left: trajectory, eq. 12's semi-major axis, own terms
    cos_w = np.empty((m, T))
    sin_w = np.empty((m, T))
    D = np.empty((m, T))
    in_zone = np.empty((m, T), dtype=np.bool_)
    own = np.empty((len(assembly.OWN_ROWS), m))
    seg_k = np.empty((7, m, n_seg))
    sub_end = np.empty(m)
    s_k = np.empty((m, T))
    for r in range(m):
        c = kept[r]
        for f in range(7):
            for j in range(n_seg):
                seg_k[f, r, j] = sub[f, c, j]
        sub_end[r] = s_end[plan[c]]
        for k in range(T):
            s_k[r, k] = s_all[c, k]
            D[r, k] = p[TTC] * v_all[c, k]
            D[r, k] += p[HALF_LENGTH]
    xc, yc, thc, _, x, y, _ = path_kernel.sample_packed(
        seg_k, sub_end, s_k, gl_u, gl_w2, p[PHI], p[CX], p[CY]
    )
    lane = np.empty(m)
    off = np.empty(m)
    own_kernel._compiled(
        xc,
        yc,
        thc,
        D,
        p[SEMI_MINOR],
        p[LENGTH],
        p[WIDTH],
        p[LANE_WIDTH],
        p[ROAD_R],
        route,
        p[COS_PHI],
        p[SIN_PHI],
        lane,
        off,
        in_zone,
        cos_w,
        sin_w,
    )
    for r in range(m):
        c = kept[r]
        i = plan[c]
        own[assembly.LANE, r] = max(lane[r], 0.0)
        own[assembly.OFF_ROAD, r] = off[r] / p[OFF_ROAD_SCALE]
        own[assembly.CURVATURE, r] = max(max_abs_kappa[i] / p[KAPPA_MAX] - 1.0, 0.0)
        own[assembly.INFEASIBLE, r] = 0.0 if feasible[i] else 1.0
        own[assembly.I_EFF, r] = i_eff[c]
        kept[r] = i
    return m, x, y, cos_w, sin_w, D, in_zone, own


def _no_rows(T):
    """:func:`_plan_own`'s answer when no row is left."""
    e = np.empty((0, T))
    return 0, e, e, e, e, e, np.empty((0, T), dtype=np.bool_), np.empty((len(assembly.OWN_ROWS), 0))


_no_rows = njit(_no_rows, inline=True)
_plan_own_compiled = njit(_plan_own)


def plan_own(
    seg: np.ndarray,
    s_end: np.ndarray,
    feasible: np.ndarray,
    max_abs_kappa: np.ndarray,
    s0: np.ndarray,
    v0: np.ndarray,
    v_c: np.ndarray,
    tau: np.ndarray,
    above: np.ndarray,
    params: np.ndarray,
    route: int,
    n_steps: int,
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Lower bounds of Q of N strategies, and the own terms of those under their threshold.

    Args:
        seg: (7, N, K) the paths' segments (:attr:`gtp_env.model.paths.PathBatch.packed`).
        s_end, feasible, max_abs_kappa: (N,) each path's last arc length [m], whether it
            was built, its peak curvature [1/m].
        s0, v0, v_c, tau: (N,) start arc length [m] and speed [m/s], cruise speed [m/s]
            and wait [s] of each row.
        above: (N,) the payoff each row must get under to be evaluated further.
        params: :data:`PARAMS`; route: the route's code
            (:data:`gtp_env.kernels.own_terms.ROUTE_CODE`); n_steps: time steps.

    Returns:
        ``(bound, kept, own)``: each row's lower bound of Q (N,); the indices of the rows
        whose bound is under ``above`` (M,); and their ``x``, ``y`` (world position [m]),
        ``cos``, ``sin`` (of the world heading), ``D`` (semi-major axis [m]), ``in_zone``,
        each (M, T), and ``rows`` (5, M), the assembly's own rows.
    """
    n = seg.shape[1]
    bound = np.empty(n)
    kept = np.empty(n, dtype=np.int64)
    m, x, y, cos_w, sin_w, D, in_zone, own = _plan_own_compiled(
        seg,
        s_end,
        feasible,
        max_abs_kappa,
        s0,
        v0,
        v_c,
        tau,
        above,
        params,
        route,
        n_steps,
        path_kernel.GL_U,
        path_kernel.GL_W2,
        bound,
        kept,
    )
    terms = {"x": x, "y": y, "cos": cos_w, "sin": sin_w, "D": D, "in_zone": in_zone, "rows": own}
    return bound, kept[:m], terms
