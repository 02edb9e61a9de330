"""The speed plan of DESIGN.md section 5 as one compiled loop per vehicle.

**[choice: speed-law]** (the paper gives no speed law): along its path each vehicle
tracks its cruise speed ``v_c`` with acceleration at most ``a_max`` and braking
at most ``b_max``, and slows ahead of curves so that its lateral acceleration
``v^2 |kappa|`` stays under ``a_lat_max``. With a wait ``tau > 0`` it stops with
its front bumper at the stop line, waits ``tau`` seconds, then goes on to
``v_c``. A stop it can no longer make (too fast, too close, or already past
the line) is skipped and flagged.

Per vehicle: the speed limit on an arc-length grid (step ``ds``) from the
curvature of its path (linear in ``s`` on each clothoid segment, so its peaks
are on grid points or segment ends, which are added to the cell that holds
them), capped by ``v_c``, made braking-consistent by a backward pass
(``v(s)^2 <= v(s')^2 + 2 b (s' - s)``); then the time loop, which reads the minimum
of the limit over one step's reach ahead of the vehicle, so a step never ends above it.
The function is plain Python compiled by numba; without numba it runs as is
(slowly), and tests compare both.
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env.kernels import njit

APPROACH, WAIT, GO = 0, 1, 2
"""Phases of a vehicle with a planned stop."""


def _grid_size(v_top, a_max, b_plan, dt, n_steps, ds):
    """Cells of one step's reach and of the whole speed-limit grid for top speed v_top."""
    width = int(math.ceil((v_top + a_max * dt) * dt / ds)) + 1
    travel = v_top * n_steps * dt + v_top * v_top / (2.0 * b_plan) + 5.0
    return width, int(math.ceil(travel / ds)) + width + 2


def _speed_plan(
    seg_start,
    kappa0,
    dk,
    seg_len,
    s0,
    v0,
    v_c,
    tau,
    a_max,
    b_max,
    b_plan,
    a_lat,
    dt,
    n_steps,
    ds,
    s_stop,
    stop_reach,
    s_out,
    v_out,
    skipped,
):
    n, n_seg = seg_start.shape
    widths = np.empty(n, dtype=np.int64)
    n_grids = np.empty(n, dtype=np.int64)
    for i in range(n):
        widths[i], n_grids[i] = _grid_size(max(v0[i], v_c[i]), a_max, b_plan, dt, n_steps, ds)
    size = 0
    for i in range(n):
        size = max(size, n_grids[i])
    lims = np.empty((n, size))
    lims_stop = np.empty((n, size))
    phases = np.empty(n, dtype=np.int64)
    g_tails = np.empty(n, dtype=np.int64)
    for i in range(n):
        width, n_grid = widths[i], n_grids[i]

        # -- curvature cap and cruise speed on the grid, as squared speeds [m^2/s^2]
        lim = lims[i]
        vc2 = v_c[i] * v_c[i]
        # cells from g_tail on lie on a straight last segment, two cells past the end of every
        # curve: their limit is the cruise speed (the braking pass leaves it there too)
        g_tail = n_grid
        if kappa0[i, n_seg - 1] == 0.0 and dk[i, n_seg - 1] == 0.0:
            into = (seg_start[i, n_seg - 1] - s0[i]) / ds
            if into < n_grid:
                g_tail = max(int(math.floor(into)) + 3, 0) if into > -3.0 else 0
                g_tail = min(g_tail, n_grid)
        g_tails[i] = g_tail
        for g in range(g_tail, n_grid):
            lim[g] = vc2
        seg = 0
        for g in range(g_tail):
            s = s0[i] + g * ds
            while seg + 1 < n_seg and seg_start[i, seg + 1] <= s:
                seg += 1
            k0, d = kappa0[i, seg], dk[i, seg]
            if k0 == 0.0 and d == 0.0:  # straight: a_lat / 1e-12 is far above any v_c^2
                lim[g] = vc2
                continue
            sig = min(max(s - seg_start[i, seg], 0.0), seg_len[i, seg])
            kap = abs(k0 + d * sig)
            lim[g] = min(a_lat / max(kap, 1e-12), vc2)
        for k in range(n_seg):
            k_end = max(abs(kappa0[i, k]), abs(kappa0[i, k] + dk[i, k] * seg_len[i, k]))
            cap = a_lat / max(k_end, 1e-12)
            cell = int(math.floor((seg_start[i, k] + seg_len[i, k] - s0[i]) / ds))
            for c in (cell, cell + 1):
                if 0 <= c < n_grid and cap < lim[c]:
                    lim[c] = cap

        # -- braking-consistent (backward pass), then the stop profile
        w_min = math.inf
        if g_tail < n_grid:  # the tail's least lim + 2 b s is at its first cell
            w_min = vc2 + 2.0 * b_plan * (s0[i] + g_tail * ds)
        for g in range(g_tail - 1, -1, -1):
            s = s0[i] + g * ds
            w_min = min(w_min, lim[g] + 2.0 * b_plan * s)
            lim[g] = max(w_min - 2.0 * b_plan * s, 0.0)
        # -- a planned stop: skipped if it cannot be made from t = 0, else its profile
        phases[i] = GO
        if tau[i] > 0:
            can_stop = s0[i] <= s_stop + stop_reach and (
                v0[i] * v0[i] / (2.0 * b_max) <= s_stop - s0[i] + stop_reach
            )
            if not can_stop:
                skipped[i] = True
            else:
                phases[i] = APPROACH
                lim_stop = lims_stop[i]
                for g in range(n_grid):
                    s = s0[i] + g * ds
                    # the target sits `width` cells ahead, so the minimum over one step's
                    # reach lands it on s_stop
                    lim_stop[g] = min(lim[g], 2.0 * b_plan * max(s_stop + width * ds - s, 0.0))

    # -- time loop, all vehicles in step: their chains are independent, so the CPU
    # overlaps them (one vehicle at a time waits on each step's latency)
    wait_left = tau.copy()
    for i in range(n):
        s_out[i, 0], v_out[i, 0] = s0[i], v0[i]
    for k in range(n_steps):
        for i in range(n):
            s, v, phase = s_out[i, k], v_out[i, k], phases[i]
            n_grid = n_grids[i]
            g = min(max(int((s - s0[i]) * (1.0 / ds)), 0), n_grid - 1)
            # the limit is the minimum over one step's reach, read where the vehicle is
            # (a squared speed); the square root only where it binds
            top = min(n_grid, g + widths[i] + 1)
            v_up = v + a_max * dt
            if phase == WAIT:
                v_new = min(v_up, 0.0)
            else:
                if phase == APPROACH:
                    m = lims_stop[i, g]
                    for h in range(g + 1, top):
                        m = min(m, lims_stop[i, h])
                elif g >= g_tails[i]:  # every cell from g on is the tail's: the cruise speed
                    m = v_c[i] * v_c[i]
                else:
                    m = lims[i, g]
                    for h in range(g + 1, top):
                        m = min(m, lims[i, h])
                v_new = v_up if v_up * v_up <= m else math.sqrt(m)
            v_new = max(v_new, v - b_max * dt)
            v_new = max(v_new, 0.0)
            arrived = phase == APPROACH and v_new <= 1e-9 and s >= s_stop - stop_reach
            if arrived:
                v_new = 0.0
                phase = WAIT
            elif phase == WAIT:
                wait_left[i] -= dt
            if phase == WAIT and wait_left[i] <= 1e-9:
                phase = GO
            phases[i] = phase
            s_out[i, k + 1] = s + 0.5 * (v + v_new) * dt
            v_out[i, k + 1] = v_new


_grid_size = njit(_grid_size, inline=True)
_compiled = njit(_speed_plan)


def lookahead(
    v0: float, v_c: float, a_max: float, b_plan: float, dt: float, n_steps: int, ds: float
) -> float:
    """How far past its start ``s0`` the speed plan of one vehicle reads its path [m].

    The plan samples the curvature on ``[s0, s0 + lookahead)`` only, and the vehicle
    never gets that far within ``n_steps``. So while ``s0 + lookahead < 0`` the plan
    and the driven points lie on the straight approach ``L1``, which every path of a
    route shares: the curve does not change them (the receding environment skips
    fitting curves that far from the line).
    """
    _, n_grid = _grid_size.py_func(max(v0, v_c), a_max, b_plan, dt, n_steps, ds)
    return (n_grid + 1) * ds


def speed_plan(
    seg_start: np.ndarray,
    kappa0: np.ndarray,
    dk: np.ndarray,
    seg_len: np.ndarray,
    s0: np.ndarray,
    v0: np.ndarray,
    v_c: np.ndarray,
    tau: np.ndarray,
    *,
    a_max: float,
    b_max: float,
    b_plan: float,
    a_lat: float,
    dt: float,
    n_steps: int,
    ds: float,
    s_stop: float,
    stop_reach: float,
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arc length [m] and speed [m/s] of N vehicles on the time grid, shape (N, n_steps + 1).

    Args:
        seg_start, kappa0, dk, seg_len: each path's segments (N, K): start arc length [m],
            start curvature [1/m], sharpness [1/m^2], length [m].
        s0, v0: initial arc length [m] and speed [m/s], (N,).
        v_c, tau: cruise speed [m/s] and wait at the stop line [s], (N,).
        a_max, b_max: acceleration and braking limits [m/s^2]; b_plan: the braking the
            plan anticipates with [m/s^2]; a_lat: lateral acceleration cap [m/s^2].
        dt, n_steps: time step [s] and number of steps.
        ds: arc-length grid step [m]; s_stop: stop position of the centre [m];
        stop_reach: distance behind s_stop within which a vehicle at rest counts as stopped [m].
        compiled: run the numba kernel (False: the same code in plain Python).

    Returns:
        ``(s, v, stop_skipped)`` with ``stop_skipped`` (N,) bool.
    """
    n = s0.shape[0]
    s_out = np.empty((n, n_steps + 1))
    v_out = np.empty((n, n_steps + 1))
    skipped = np.zeros(n, dtype=np.bool_)
    f = np.ascontiguousarray
    fn = _compiled if compiled else _speed_plan
    fn(
        f(seg_start, dtype=np.float64),
        f(kappa0, dtype=np.float64),
        f(dk, dtype=np.float64),
        f(seg_len, dtype=np.float64),
        f(s0, dtype=np.float64),
        f(v0, dtype=np.float64),
        f(v_c, dtype=np.float64),
        f(tau, dtype=np.float64),
        float(a_max),
        float(b_max),
        float(b_plan),
        float(a_lat),
        float(dt),
        int(n_steps),
        float(ds),
        float(s_stop),
        float(stop_reach),
        s_out,
        v_out,
        skipped,
    )
    return s_out, v_out, skipped
