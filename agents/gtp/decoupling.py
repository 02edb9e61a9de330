"""When the game has come apart: a player's payoff that no other strategy can change.

A player's payoff Q (eq. 15) depends on the other player's strategy through two terms
only: the safety indicator I_safe (eq. 9), over the instants when *both* cars are in the
conflict zone (**[choice: isafe-window]**), and the player's own safety zone (eqs. 10-12)
against the other's box vertices. Once a player is through the conflict zone, on the
straight exit ``L3`` of its committed path and moving away, both can be settled for
every strategy of both players from the geometry alone:

- its speeds are >= 0, so it never comes back: the window of eq. 9 is empty,
  ``min_gtc`` is ``NO_INTERACTION_GTC`` whatever the other does;
- its ellipse (semi-axes ``D = L/2 + TTC v`` ahead, ``L/2 + d_safe`` behind,
  ``W/2 + d_safe`` across) stays in the half-strip :class:`ZoneRegion` that starts
  ``L/2 + d_safe`` behind its centre and runs ahead along its exit;
- every box vertex the other car can have in the horizon lies in the union of
  :func:`reach`'s pieces: its straight parts (the approach ``L1``, the straight
  fallback of an infeasible path, the exit ``L3``) as convex polygons swept by its box,
  and its curve ``S2``, whose centre ``p`` satisfies
  ``|p - start| + dist(p, P3) <= length``: the arc is at least the chord, ``S2`` ends at
  ``p3`` in ``P3``, and a feasible ``S2`` is at most ``MAX_LENGTH_RATIO`` times the
  waypoint polyline (:mod:`gtp_env.model.paths`; the largest polyline over the box
  corners when the waypoints are still free).

If no piece comes within ``MARGIN`` of the half-strip (lower bounds of the distances),
the player's payoff is the same for every strategy of the other: it has a best response
of its own, and the other's part of the game cannot change it. The test is a sufficient
condition, exact by construction: a ``False`` says nothing.
"""

from __future__ import annotations

import math

import numpy as np

from agents.gtp.game import OTHER, path_store
from gtp_env.config import ScenarioConfig
from gtp_env.geometry import box_corners, rear_semi_axis
from gtp_env.geometry.frames import APPROACH_ANGLE, turn_about_centre
from gtp_env.model.paths import _HEADINGS, MAX_LENGTH_RATIO
from gtp_env.model.scene import Scene, rollout_agent

FAR = 1.0e4
"""Length of every half-strip and swept exit [m]: beyond any travel in a horizon."""
MARGIN = 1.0e-6
"""Smallest gap counted as apart [m] (the rollouts' positions are integrated numerically)."""


def independent_of_other(scene: Scene, agent: str) -> bool:
    """Whether ``agent``'s payoff Q (eq. 15) is the same for every strategy of the other
    player, from every strategy of its own (module docstring): ``agent`` is through the
    conflict zone on its exit and no vertex the other can reach enters its safety zone's
    half-strip."""
    if agent not in OTHER:
        raise ValueError(f"agent must be 'ego' or 'opponent', got {agent!r}")
    cfg = scene.config
    pose = through_pose(scene, agent)
    if pose is None:
        return False
    other = OTHER[agent]
    # work in the other's canonical frame: its road pieces are given there
    lw, R = cfg.road.lane_width, cfg.road.R
    x, y, th = turn_about_centre(*pose, -APPROACH_ANGLE[cfg.player(other).approach], lw, R)
    veh = cfg.player(agent).vehicle
    region = ZoneRegion(
        x, y, th, rear_semi_axis(veh.length, cfg.safety.d_safe), 0.5 * veh.width + cfg.safety.d_safe
    )
    polygons, curves = reach(scene, other)
    for poly in polygons:
        if separation(poly, region) <= MARGIN:
            return False
    r = 0.5 * math.hypot(cfg.player(other).vehicle.length, cfg.player(other).vehicle.width)
    for start, p3, length in curves:
        near_start = region.point_distance(start)
        near_end = region.point_distance(p3[0]) if len(p3) == 1 else separation(p3, region)
        if near_start + near_end - 2.0 * r - length <= MARGIN:
            return False
    return True


def through_pose(scene: Scene, agent: str) -> tuple[float, float, float] | None:
    """``agent``'s world pose (x, y [m], heading [rad]) when it is on the straight exit of
    its committed path with its whole box past the conflict zone along its heading (so it
    stays out of it at any speed >= 0); else None."""
    cfg = scene.config
    st = scene.vehicle(agent)
    if st.waypoints is None:
        return None
    p3, th3, curve_end, _ = committed_exit(cfg, agent, st.waypoints)
    if st.s < curve_end:
        return None
    u = st.s - curve_end
    xc, yc = p3[0] + u * math.cos(th3), p3[1] + u * math.sin(th3)
    lw, R = cfg.road.lane_width, cfg.road.R
    x, y, th = turn_about_centre(xc, yc, th3, APPROACH_ANGLE[cfg.player(agent).approach], lw, R)
    veh = cfg.player(agent).vehicle
    hx, hy = math.cos(th), math.sin(th)
    # the box's rear edge, projected on its heading, against the conflict zone's far side
    rear = x * hx + y * hy - 0.5 * veh.length
    far_side = max(cx * hx + cy * hy for cx in (-lw, lw) for cy in (R, R + 2.0 * lw))
    if rear <= far_side + MARGIN:
        return None
    return float(x), float(y), float(th)


def committed_exit(cfg: ScenarioConfig, agent: str, waypoints):
    """``(p3, theta3, curve_end, feasible)`` of ``agent``'s path through ``waypoints``
    (canonical frame [m, rad], ``curve_end`` the arc length at ``p3`` [m]): where its
    straight exit starts; an infeasible path's is its straight fallback's (heading north
    from p1, :mod:`gtp_env.model.paths`), from the process's path store of the road (the
    solver's). Kept per configuration and waypoints."""
    cache = cfg.__dict__.setdefault("_committed_exits", {})  # not a field (as agent_bounds)
    key = (agent, tuple(waypoints))
    hit = cache.get(key)
    if hit is not None:
        return hit
    road, route = cfg.road, cfg.player(agent).route
    store = path_store(route, road.lane_width, road.R)
    _, feasible, _, curve_end, _ = store.packed(np.array([waypoints], dtype=np.float64))
    curve_end, feasible = float(curve_end[0]), bool(feasible[0])
    if feasible:
        hit = (float(waypoints[2]), float(waypoints[3])), _HEADINGS[route][2], curve_end, True
    else:
        hit = (0.5 * road.lane_width, road.R + curve_end), 0.5 * math.pi, curve_end, False
    if len(cache) > 4096:  # a pure cache: start over
        cache.clear()
    cache[key] = hit
    return hit


def reach(scene: Scene, agent: str) -> tuple[list[np.ndarray], list[tuple]]:
    """Where ``agent``'s box can be over the horizon, for every strategy, in its canonical
    frame: ``(polygons, curves)``, convex polygons (K, 2) [m] that hold its box on its
    straight parts, and ``(start (2,), P3 (K, 2), length)`` of each curve whose centre
    ``p`` satisfies ``|p - start| + dist(p, P3) <= length`` [m]."""
    cfg = scene.config
    st = scene.vehicle(agent)
    lw, R = cfg.road.lane_width, cfg.road.R
    veh = cfg.player(agent).vehicle
    hl, hw, xl = 0.5 * veh.length, 0.5 * veh.width, 0.5 * lw
    s_now = float(st.s)

    def lane_rect(y_top: float) -> np.ndarray:  # the box swept north on the lane centre
        y_low = R + min(s_now, 0.0) - hl
        return _corners(xl - hw, xl + hw, y_low, y_top)

    if st.waypoints is None:  # free waypoints: any path of the box, or the straight fallback
        exit_hull, curve = _free_pieces(cfg, agent)
        return [lane_rect(R + FAR), exit_hull], [curve]
    p3, th3, curve_end, feasible = committed_exit(cfg, agent, st.waypoints)
    if not feasible:
        return [lane_rect(R + FAR)], []
    polygons, curves = [], []
    if s_now < 0.0:
        polygons.append(lane_rect(R + hl))
    if s_now < curve_end:
        if s_now <= 0.0:
            start = np.array([xl, R])
        else:
            traj = rollout_agent(scene, agent, scene.nominal(agent)[None, :], n_steps=1)
            start = np.array([traj.xc[0, 0], traj.yc[0, 0]])
        curves.append((start, np.array([p3]), curve_end - max(s_now, 0.0)))
        polygons.append(swept_box(p3[0], p3[1], th3, veh.length, veh.width))
    else:
        u = s_now - curve_end
        x, y = p3[0] + u * math.cos(th3), p3[1] + u * math.sin(th3)
        polygons.append(swept_box(x, y, th3, veh.length, veh.width))
    return polygons, curves


def _free_pieces(cfg: ScenarioConfig, agent: str) -> tuple[np.ndarray, tuple]:
    """The exit's swept hull and the curve of :func:`reach` for free waypoints (they
    depend on the configuration only: kept on it)."""
    cache = cfg.__dict__.setdefault("_free_reach", {})
    hit = cache.get(agent)
    if hit is None:
        box, R, veh = cfg.box(agent), cfg.road.R, cfg.player(agent).vehicle
        th3 = _HEADINGS[cfg.player(agent).route][2]
        p3_box = _corners(box.x3.low, box.x3.high, box.y3.low + R, box.y3.high + R)
        c = box_corners(p3_box[:, 0], p3_box[:, 1], th3, veh.length, veh.width).reshape(-1, 2)
        exit_hull = hull(np.concatenate([c, c + FAR * np.array([math.cos(th3), math.sin(th3)])]))
        p1 = np.array([0.5 * cfg.road.lane_width, R])
        hit = cache[agent] = (
            exit_hull,
            (p1, p3_box, MAX_LENGTH_RATIO * longest_polyline(cfg, agent)),
        )
    return hit


def swept_box(x: float, y: float, th: float, length: float, width: float) -> np.ndarray:
    """The rectangle (4, 2) [m] a box of ``length`` x ``width`` at ``(x, y)`` heading ``th``
    covers as it moves ``FAR`` ahead, counter-clockwise."""
    hx, hy = math.cos(th), math.sin(th)
    nx, ny = -hy, hx
    bx, by = x - 0.5 * length * hx, y - 0.5 * length * hy
    fx, fy = x + (0.5 * length + FAR) * hx, y + (0.5 * length + FAR) * hy
    w = 0.5 * width
    return np.array(
        [
            [bx - w * nx, by - w * ny],
            [fx - w * nx, fy - w * ny],
            [fx + w * nx, fy + w * ny],
            [bx + w * nx, by + w * ny],
        ]
    )


def longest_polyline(cfg: ScenarioConfig, agent: str) -> float:
    """The longest waypoint polyline ``p1-p2-p3`` (``p1-p3`` for a right turn) over
    ``agent``'s strategy box [m]: a convex function of the waypoints, so at a corner."""
    box, R, route = cfg.box(agent), cfg.road.R, cfg.player(agent).route
    p1 = np.array([0.5 * cfg.road.lane_width, R])
    p2 = _corners(box.x2.low, box.x2.high, box.y2.low + R, box.y2.high + R)
    p3 = _corners(box.x3.low, box.x3.high, box.y3.low + R, box.y3.high + R)
    if route == "right":
        return float(np.linalg.norm(p3 - p1, axis=1).max())
    a = np.linalg.norm(p2 - p1, axis=1)[:, None]
    b = np.linalg.norm(p3[None, :, :] - p2[:, None, :], axis=2)
    return float((a + b).max())


class ZoneRegion:
    """The half-strip that holds a safety ellipse from its centre ``(x, y)`` [m] on,
    as its centre moves ahead along ``th`` [rad]: ``rear`` [m] behind the first centre,
    ``FAR`` ahead, ``half_width`` [m] to each side."""

    def __init__(self, x: float, y: float, th: float, rear: float, half_width: float) -> None:
        self.c = np.array([x, y])
        self.h = np.array([math.cos(th), math.sin(th)])
        self.n = np.array([-self.h[1], self.h[0]])
        self.rear, self.half = float(rear), float(half_width)
        back, front = self.c - self.rear * self.h, self.c + FAR * self.h
        w = self.half * self.n
        self.corners = np.array([back - w, front - w, front + w, back + w])
        self.axes = np.stack([self.h, self.n])
        """Its edge normals (2, 2)."""

    def point_distance(self, p: np.ndarray) -> float:
        """Euclidean distance [m] of the point ``p`` (2,) to the half-strip."""
        d = np.asarray(p, dtype=np.float64) - self.c
        u, v = float(d @ self.h), float(d @ self.n)
        du = max(-self.rear - u, 0.0, u - FAR)
        dv = max(abs(v) - self.half, 0.0)
        return math.hypot(du, dv)


def separation(poly: np.ndarray, region: ZoneRegion) -> float:
    """A lower bound of the distance [m] between the convex polygon ``poly`` (K, 2),
    vertices in order, and ``region`` (0 when they overlap): the largest gap between
    their projections on an edge normal of either (separating axes)."""
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    lengths = np.hypot(normals[:, 0], normals[:, 1])
    axes = np.concatenate([normals[lengths > 0.0] / lengths[lengths > 0.0, None], region.axes])
    pa, pb = poly @ axes.T, region.corners @ axes.T
    gap = np.maximum(pb.min(axis=0) - pa.max(axis=0), pa.min(axis=0) - pb.max(axis=0))
    return max(float(gap.max()), 0.0)


def hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (K, 2) of points (N, 2), counter-clockwise (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _corners(x_low: float, x_high: float, y_low: float, y_high: float) -> np.ndarray:
    """The corners (4, 2) of an axis-aligned box, counter-clockwise [m]."""
    return np.array([[x_low, y_low], [x_high, y_low], [x_high, y_high], [x_low, y_high]])
