"""The shield's body check: the ego's box on its route against every car's box as rolled out.

The lane strips of :mod:`agents.highway.shield` (one car width about each centre line)
hold a car only while its body lies along its lane; a car at the end of a turn is still
at an angle, its corners outside its strip (issue 21, held-out seed 5069: a car turning
left from the east into the south exit lane reached the ego standing 1.8 m past its stop
line, with no strip conflict). :func:`footprints` checks bodies instead
**[choice: highway-footprint]**: for every car of highway-env's road rolled forward without
the ego (:func:`agents.highway.simulate.road_rollout`, its position and heading at every
simulation step) and every place ``s`` of the ego's route ahead (every
:data:`FOOTPRINT_DS`), whether the ego's box centred there on its centre line would
overlap the car's box grown by :data:`FOOTPRINT_PAD` (separating axes, as highway-env's
crash test ``are_polygons_intersecting``). A plan is then as far from a
car as the time between the ego's being at a place and the car's covering it there
(:meth:`Footprint.separation`).

A car *behind* the ego, in line with it and heading its way (within :data:`FOLLOW_LATERAL`
and :data:`FOLLOW_HEADING`) is not counted there: in the rollout without the ego it drives
through the ego's place, in highway-env its IDM brakes behind the ego. A car *ahead* on the ego's route is counted: the plan may
not run into it (issue 21, dev seed 1003: the car ahead was only capped by IDM after the
choice).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from highway_env.vehicle.kinematics import Vehicle

from agents.highway.road import RoutePath

FOOTPRINT_PAD = 0.25
"""Each car's box is grown by this on every side [m] (the ego's route is its centre line;
highway-env's controller lags in a turn)."""
FOOTPRINT_DS = 0.5
"""Spacing of the ego's places along its route [m]."""
FOLLOW_HEADING = math.radians(45.0)
"""A car behind the ego within this of its heading follows it (not counted) [rad]."""
FOLLOW_LATERAL = 1.0
"""... and within this of its centre line [m]: a car beside it, merging, is counted (issue
21, dev seed 1106: a car merging into the exit lane beside the ego)."""
REACH = 12.0
"""Box centres farther apart than this cannot touch [m] (5 m x 2 m bodies, padded)."""


def _axes(heading: np.ndarray) -> np.ndarray:
    """Unit axes (..., 2, 2) of boxes: along and across ``heading`` (...,) [rad]."""
    c, s = np.cos(heading), np.sin(heading)
    return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)


def boxes_overlap(
    p1: np.ndarray,
    h1: np.ndarray,
    size1: tuple[float, float],
    p2: np.ndarray,
    h2: np.ndarray,
    size2: tuple[float, float],
) -> np.ndarray:
    """Whether oriented boxes overlap (separating-axis test), elementwise over ``...``.

    Args:
        p1, p2: centres (..., 2) [m]; h1, h2: headings (...,) [rad];
        size1, size2: ``(length, width)`` [m].
    """
    a1, a2 = _axes(h1), _axes(h2)
    half1 = 0.5 * np.asarray(size1, dtype=np.float64)
    half2 = 0.5 * np.asarray(size2, dtype=np.float64)
    d = p2 - p1
    ok = np.ones(np.broadcast_shapes(d.shape[:-1], h1.shape, h2.shape), dtype=bool)
    for axes in (a1, a2):
        for k in range(2):
            n = axes[..., k, :]
            r1 = half1[0] * np.abs(np.sum(a1[..., 0, :] * n, -1)) + half1[1] * np.abs(
                np.sum(a1[..., 1, :] * n, -1)
            )
            r2 = half2[0] * np.abs(np.sum(a2[..., 0, :] * n, -1)) + half2[1] * np.abs(
                np.sum(a2[..., 1, :] * n, -1)
            )
            ok &= np.abs(np.sum(d * n, -1)) < r1 + r2
    return ok


@dataclass(frozen=True)
class Footprint:
    """One car's occupancy of the ego's route in space and time."""

    s0: float
    """Arc length of the first place of the grid [m]."""
    ds: float
    """Spacing of the places [m]."""
    times: np.ndarray
    """Rollout times (K,) [s]."""
    gap: np.ndarray
    """(K, G): time from each rollout time to the nearest time the car covers place g [s]
    (0 while it covers it; inf: never within the rollout)."""

    def separation(self, t: np.ndarray, s_hw: np.ndarray) -> float:
        """Smallest time between the ego at its places and the car covering them [s].

        ``t`` (T,) [s] and ``s_hw`` (T,) [m]: a plan in highway-env arc length; only the
        rollout's times are checked (inf: never near).
        """
        m = self.times <= float(t[-1]) + 1e-9
        if not m.any():
            return np.inf
        s_k = np.interp(self.times[m], t, s_hw)
        g = np.rint((s_k - self.s0) / self.ds).astype(np.int64)
        inside = (g >= 0) & (g < self.gap.shape[1])
        if not inside.any():
            return np.inf
        k = np.flatnonzero(m)[inside]
        return float(np.min(self.gap[k, g[inside]]))


def _time_gaps(occupied: np.ndarray, times: np.ndarray) -> np.ndarray:
    """For each (k, g): the time to the nearest k' with ``occupied[k', g]`` [s] (inf: none)."""
    last = np.full(occupied.shape[1], -np.inf)
    before = np.empty(occupied.shape)
    for k in range(occupied.shape[0]):
        last = np.where(occupied[k], times[k], last)
        before[k] = times[k] - last
    nxt = np.full(occupied.shape[1], np.inf)
    after = np.empty(occupied.shape)
    for k in range(occupied.shape[0] - 1, -1, -1):
        nxt = np.where(occupied[k], times[k], nxt)
        after[k] = nxt - times[k]
    return np.minimum(before, after)


def footprints(
    path: RoutePath,
    s_ego: float,
    times: np.ndarray,
    states: dict[int, list[tuple]],
    reach: float = 80.0,
    pad: float = FOOTPRINT_PAD,
    ds: float = FOOTPRINT_DS,
) -> dict[int, Footprint]:
    """Each rolled-out car's :class:`Footprint` on the ego's route from ``s_ego`` [m].

    Args:
        path: the ego's route; s_ego: its arc length now [m].
        times: rollout times (K,) [s]; states: per car (key: ``id`` of the original), the
            rollout states of :func:`~agents.highway.simulate.road_rollout` (position (2,)
            [m] at index 2, heading [rad] at index 4).
        reach: length of the route checked ahead of the ego [m].
        pad: growth of each car's box [m]; ds: spacing of the ego's places [m].

    Returns:
        Footprints of the cars that touch a place of the route within the rollout.
    """
    s_end = min(s_ego + reach, path.offsets[2] + path.lanes[2].length)
    s_grid, pts, heads = path.polyline(s_ego - ds, max(s_end, s_ego), ds)
    s0 = float(s_grid[0])
    size_ego = (float(Vehicle.LENGTH), float(Vehicle.WIDTH))
    size_car = (float(Vehicle.LENGTH) + 2 * pad, float(Vehicle.WIDTH) + 2 * pad)
    out = {}
    for key, rows in states.items():
        pos = np.array([r[2] for r in rows], dtype=np.float64)  # (K, 2)
        head = np.array([r[4] for r in rows], dtype=np.float64)  # (K,)
        d = pos[:, None, :] - pts[None, :, :]  # (K, G, 2)
        near = np.einsum("kgi,kgi->kg", d, d) < REACH * REACH
        if not near.any():
            continue
        kk, gg = np.nonzero(near)
        hit = boxes_overlap(pts[gg], heads[gg], size_ego, pos[kk], head[kk], size_car)
        # a car behind the ego and heading its way follows it in highway-env
        c, sn = np.cos(heads[gg]), np.sin(heads[gg])
        lon = d[kk, gg, 0] * c + d[kk, gg, 1] * sn
        lat = -d[kk, gg, 0] * sn + d[kk, gg, 1] * c
        dh = np.abs((head[kk] - heads[gg] + np.pi) % (2 * np.pi) - np.pi)
        hit &= ~((lon < 0.0) & (np.abs(lat) < FOLLOW_LATERAL) & (dh < FOLLOW_HEADING))
        if not hit.any():
            continue
        occupied = np.zeros(near.shape, dtype=bool)
        occupied[kk[hit], gg[hit]] = True
        out[key] = Footprint(s0, ds, np.asarray(times), _time_gaps(occupied, np.asarray(times)))
    return out
