"""Compiled pieces of the environment's step (the hot path of receding play and RL training).

Each is plain Python compiled by numba and computes what the model's public
functions compute, minus their validation and array plumbing (inputs come
from the environment, already checked); tests hold them equal:

- :func:`advance`: one vehicle's rollout of ``k`` steps (the speed plan of
  :mod:`gtp_env.speed_plan`, then :func:`gtp_env.path_kernel.sample`), written
  straight into the episode's track buffer, as :func:`gtp_env.rollout.rollout`;
- :func:`gtc_pose`: the gap to collision of two boxes from their poses (eqs.
  7-8), as :func:`gtp_env.geometry.gap_to_collision_poses`, and
  :func:`first_contact` over a chunk of instants;
- :func:`zone_scan`: conflict-zone status (a corner in the intersection box,
  DESIGN.md section 2) over executed points, and the distance of the nearest
  corner to the box at the last one;
- :func:`observation`: the 16 entries of :mod:`gtp_env.envs.observation`.

Track buffer rows (:data:`ROWS`): ``s, v, x, y, theta, xc, yc, thetac, kappa``.
"""

from __future__ import annotations

import math

import numpy as np

from gtp_env import path_kernel, speed_plan

try:
    import numba
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None

ROWS = ("s", "v", "x", "y", "theta", "xc", "yc", "thetac", "kappa")
"""Rows of a track buffer, in order."""

_plan = speed_plan._compiled
_sample = path_kernel.sample


def _advance(
    seg_start, x0, y0, theta0, kappa0, dk, length, s_end, s0, v0, v_c, tau,
    a_max, b_max, b_plan, a_lat, dt, k, ds, s_stop, stop_reach, gl_u, gl_w2, phi, cx, cy,
    buf, n0,
):  # fmt: skip
    """Roll one vehicle (one-row path arrays) ``k`` steps on from (s0, v0) (arrays (1,));
    write the points 1..k into ``buf[:, n0 : n0 + k]``; return stop_skipped."""
    s_out = np.empty((1, k + 1))
    v_out = np.empty((1, k + 1))
    skipped = np.zeros(1, dtype=np.bool_)
    _plan(
        seg_start, kappa0, dk, length, s0, v0, v_c, tau, a_max, b_max, b_plan, a_lat, dt, k,
        ds, s_stop, stop_reach, s_out, v_out, skipped,
    )  # fmt: skip
    hi = n0 + k
    _sample(
        seg_start, x0, y0, theta0, kappa0, dk, s_end, s_out[:, 1:], gl_u, gl_w2, phi, cx, cy,
        buf[5:6, n0:hi], buf[6:7, n0:hi], buf[7:8, n0:hi], buf[8:9, n0:hi],
        buf[2:3, n0:hi], buf[3:4, n0:hi], buf[4:5, n0:hi],
    )  # fmt: skip
    for i in range(k):
        buf[0, n0 + i] = s_out[0, i + 1]
        buf[1, n0 + i] = v_out[0, i + 1]
    return skipped[0]


def _gtc_pose(xa, ya, ca, sa, hla, hwa, xb, yb, cb, sb, hlb, hwb):
    """Gap to collision [m] of boxes a, b (centre, cos/sin of heading, half length/width)."""
    dx, dy = xb - xa, yb - ya
    C = abs(ca * cb + sa * sb)  # |cos(theta_b - theta_a)|
    S = abs(sb * ca - cb * sa)  # |sin(theta_b - theta_a)|
    g = abs(ca * dx + sa * dy) - hla - (hlb * C + hwb * S)
    g = max(g, abs(-sa * dx + ca * dy) - hwa - (hlb * S + hwb * C))
    g = max(g, abs(cb * dx + sb * dy) - hlb - (hla * C + hwa * S))
    g = max(g, abs(-sb * dx + cb * dy) - hwb - (hla * S + hwa * C))
    return max(g, 0.0)  # eq. 8


def _first_contact(buf_a, buf_b, lo, hi, hla, hwa, hlb, hwb, gtc):
    """GTC over points lo..hi-1 of two track buffers into ``gtc[:hi - lo]``; the first
    index (from 0) with GTC <= 0, or -1."""
    for i in range(lo, hi):
        ta, tb = buf_a[4, i], buf_b[4, i]
        g = _gtc_pose(buf_a[2, i], buf_a[3, i], math.cos(ta), math.sin(ta), hla, hwa,
                      buf_b[2, i], buf_b[3, i], math.cos(tb), math.sin(tb), hlb, hwb)  # fmt: skip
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
        x, y, th = buf[5, i], buf[6, i], buf[7, i]
        c, s = math.cos(th), math.sin(th)
        inside = False
        dist = math.inf
        for sl in (1.0, -1.0):
            for sw in (-1.0, 1.0):
                px = x + sl * hl * c - sw * hw * s
                py = y + sl * hl * s + sw * hw * c
                if -lw <= px <= lw and R <= py <= R + 2.0 * lw:
                    inside = True
                ddx = max(abs(px) - lw, 0.0)
                ddy = max(max(R - py, py - (R + 2.0 * lw)), 0.0)
                dist = min(dist, math.hypot(ddx, ddy))
        if inside:
            entered = True
        elif entered:
            cleared = True
    return entered, cleared, inside, dist


def _observation(
    xc, yc, thc, x, y, th, v, s, length, zone, committed,
    ox, oy, oth, ov, ozone, R, P, v_max, t_frac, low, high, out,
):  # fmt: skip
    """The observation of ``own`` against ``other`` (layout: gtp_env.envs.observation)."""
    c, sn = math.cos(th), math.sin(th)
    dx, dy = ox - x, oy - y
    dth = oth - th
    raw = (
        xc / P, (yc - R) / P, math.cos(thc), math.sin(thc), v / v_max, s / P,
        -(s + 0.5 * length) / P, zone / P, 1.0 if committed else 0.0,
        (c * dx + sn * dy) / P, (-sn * dx + c * dy) / P, math.cos(dth), math.sin(dth),
        ov / v_max, ozone / P, t_frac,
    )  # fmt: skip
    for j in range(16):
        out[j] = min(max(np.float32(raw[j]), low[j]), high[j])


if numba is not None:
    _gtc_pose = numba.njit(cache=True, inline="always")(_gtc_pose)
    advance = numba.njit(cache=True, nogil=True)(_advance)
    gtc_pose = _gtc_pose
    first_contact = numba.njit(cache=True, nogil=True)(_first_contact)
    zone_scan = numba.njit(cache=True, nogil=True)(_zone_scan)
    observation = numba.njit(cache=True, nogil=True)(_observation)
else:  # pragma: no cover
    advance, gtc_pose, first_contact = _advance, _gtc_pose, _first_contact
    zone_scan, observation = _zone_scan, _observation
