"""Road geometry in a vehicle's canonical frame (DESIGN.md sections 2 and 6).

Every vehicle's geometry is expressed in a frame where it approaches from the
south, driving north on the lane ``x in [0, l]`` (``l`` = lane width), with the
stop line at ``y = R``:

- drivable area: the union of the north-south strip ``|x| <= l`` and the
  east-west strip ``R <= y <= R + 2l``;
- intersection box (conflict zone): ``x in [-l, l]``, ``y in [R, R + 2l]``;
- approach arm: ``y < R``; exit arm of the route: ``x < -l`` (left),
  ``y > R + 2l`` (straight), ``x > l`` (right).

Lane edges are rays (half-lines) starting at the box boundary and pointing
away from it. Outside the box the lane-boundary term substitutes the closest
point of each edge of the vehicle's own lane for the opponent's vertices in
eq. 11 ("respect the lane boundaries"); inside the box there are no lane
edges and the off-road distance of the box corners is used instead
(**[choice: lane-off-road]**: the ellipse reaches ``TTC * v`` ahead of the car, so
testing it against the curb corners in front of a turning car would forbid every left
turn above walking speed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gtp_env.geometry.boxes import (
    _as_float_array,
    _check_corners,
    _check_finite,
    _check_points,
    _check_positive,
)
from gtp_env.geometry.ellipse import ellipse_value

__all__ = [
    "ROUTES",
    "LaneEdges",
    "RouteLaneEdges",
    "closest_point_on_segment",
    "closest_point_on_ray",
    "off_road_distance",
    "lane_edges",
    "lane_boundary_value",
    "in_approach_arm",
    "in_exit_arm",
    "in_box",
    "corners_in_box",
]

Route = Literal["left", "straight", "right"]
ROUTES: tuple[str, ...] = ("left", "straight", "right")


def _check_road(lane_width: float, R: float) -> tuple[float, float]:
    """Validates the road parameters: ``lane_width`` > 0 and finite ``R`` [m]."""
    try:
        lane_width, R = float(lane_width), float(R)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"lane_width and R must be real scalars [m], got {lane_width!r}, {R!r}"
        ) from exc
    if not (np.isfinite(lane_width) and lane_width > 0.0):
        raise ValueError(f"lane_width must be finite and > 0 [m], got {lane_width}")
    if not np.isfinite(R):
        raise ValueError(f"R (stop-line y [m]) must be finite, got {R}")
    return lane_width, R


def _check_route(route: str) -> str:
    if route not in ROUTES:
        raise ValueError(f"route must be one of {ROUTES}, got {route!r}")
    return route


def closest_point_on_segment(points: ArrayLike, a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Closest point of the segment ``[a, b]`` to each point.

    Args:
        points: Points [m], shape ``(..., 2)``.
        a: Segment start [m], shape ``(..., 2)`` broadcasting with ``points``.
        b: Segment end [m], same; ``a == b`` (a point) is allowed.

    Returns:
        Closest points [m], shape ``broadcast(points, a, b)``, ``(..., 2)``.

    Raises:
        ValueError: On NaN/inf or arrays not of shape ``(..., 2)``. For a
            half-line use :func:`closest_point_on_ray`.
    """
    p = _check_points("points", points)
    a = _check_points("a", a)
    b = _check_points("b", b)
    ab = b - a
    den = np.einsum("...i,...i->...", ab, ab)
    num = np.einsum("...i,...i->...", p - a, ab)
    t = np.divide(
        num, den, out=np.zeros(np.broadcast_shapes(num.shape, den.shape)), where=den > 0.0
    )
    np.clip(t, 0.0, 1.0, out=t)
    return a + t[..., None] * ab


def closest_point_on_ray(
    points: ArrayLike, origin: ArrayLike, direction: ArrayLike
) -> NDArray[np.float64]:
    """Closest point of the half-line ``origin + t * direction, t >= 0`` to each point.

    Args:
        points: Points [m], shape ``(..., 2)``.
        origin: Ray start [m], shape ``(..., 2)`` broadcasting with ``points``.
        direction: Ray direction, shape ``(..., 2)``, non-zero (need not be unit).

    Returns:
        Closest points [m], shape ``broadcast(points, origin, direction)``.

    Raises:
        ValueError: On NaN/inf, a zero direction or arrays not ``(..., 2)``.
    """
    p = _check_points("points", points)
    o = _check_points("origin", origin)
    d = _check_points("direction", direction)
    den = np.einsum("...i,...i->...", d, d)
    if not (den > 0.0).all():
        raise ValueError("direction must be a non-zero vector, got a zero direction")
    t = np.einsum("...i,...i->...", p - o, d) / den
    np.maximum(t, 0.0, out=t)
    return o + t[..., None] * d


def off_road_distance(points: ArrayLike, lane_width: float, R: float) -> NDArray[np.float64]:
    """Largest distance of any of K points to the drivable area [m].

    The drivable area is the union of the north-south strip ``|x| <= l`` and
    the east-west strip ``R <= y <= R + 2l``; the distance to the union is the
    smaller of the distances to each strip, 0 on the road.

    Args:
        points: Points [m] in the canonical frame, shape ``(..., K, 2)``, K >= 1
            (typically the 4 corners of the vehicle's box).
        lane_width: Lane width ``l`` [m], > 0.
        R: Stop-line y [m].

    Returns:
        ``max_K dist(point, road)`` [m], shape ``(...)``.

    Raises:
        ValueError: On NaN/inf, a shape not ``(..., K, 2)`` with K >= 1, or bad
            road parameters.
    """
    lw, R = _check_road(lane_width, R)
    p = _check_points("points", points, min_ndim=2)
    if p.shape[-2] == 0:
        raise ValueError(f"points must hold at least one point (K >= 1), got shape {p.shape}")
    d_ns = np.abs(p[..., 0])
    d_ns -= lw  # signed distance to the north-south strip (<= 0 inside)
    d_ew = np.abs(p[..., 1] - (R + lw))
    d_ew -= lw  # signed distance to the east-west strip
    np.minimum(d_ns, d_ew, out=d_ns)
    np.maximum(d_ns, 0.0, out=d_ns)
    return d_ns.max(axis=-1)


@dataclass(frozen=True)
class LaneEdges:
    """The two edges of one lane as rays (read-only arrays).

    Attributes:
        origins: Ray starts [m], shape ``(2, 2)`` (edge, xy), on the box boundary.
        directions: Unit ray directions, shape ``(2, 2)``, pointing away from the box.
    """

    origins: NDArray[np.float64]
    directions: NDArray[np.float64]


@dataclass(frozen=True)
class RouteLaneEdges:
    """Edges of a route's approach lane and exit lane.

    Attributes:
        approach: Edges ``x = 0`` and ``x = l`` for ``y <= R``, pointing south.
        exit: Edges of the exit lane of the route, pointing away from the box.
    """

    approach: LaneEdges
    exit: LaneEdges


def _lane(origins: list[list[float]], direction: list[float]) -> LaneEdges:
    o = np.array(origins, dtype=np.float64)
    d = np.array([direction, direction], dtype=np.float64)
    o.flags.writeable = False
    d.flags.writeable = False
    return LaneEdges(origins=o, directions=d)


def lane_edges(route: Route, lane_width: float, R: float) -> RouteLaneEdges:
    """Approach- and exit-lane edges of a route in the canonical frame.

    Args:
        route: ``"left"``, ``"straight"`` or ``"right"``.
        lane_width: Lane width ``l`` [m], > 0.
        R: Stop-line y [m].

    Returns:
        Approach edges: rays from ``(0, R)`` and ``(l, R)`` pointing south.
        Exit edges: left (westbound lane ``y in [R+l, R+2l]``): rays from
        ``(-l, R+l)``, ``(-l, R+2l)`` pointing west; straight (northbound lane
        ``x in [0, l]``): from ``(0, R+2l)``, ``(l, R+2l)`` pointing north;
        right (eastbound lane ``y in [R, R+l]``): from ``(l, R)``, ``(l, R+l)``
        pointing east.

    Raises:
        ValueError: On an unknown route or bad road parameters.
    """
    lw, R = _check_road(lane_width, R)
    _check_route(route)
    approach = _lane([[0.0, R], [lw, R]], [0.0, -1.0])
    if route == "left":
        exit_ = _lane([[-lw, R + lw], [-lw, R + 2.0 * lw]], [-1.0, 0.0])
    elif route == "straight":
        exit_ = _lane([[0.0, R + 2.0 * lw], [lw, R + 2.0 * lw]], [0.0, 1.0])
    else:
        exit_ = _lane([[lw, R], [lw, R + lw]], [1.0, 0.0])
    return RouteLaneEdges(approach=approach, exit=exit_)


def in_approach_arm(y: ArrayLike, R: float) -> NDArray[np.bool_]:
    """Whether centres lie on the approach arm, ``y < R`` (south of the stop line).

    Args:
        y: Centre y [m] in the canonical frame, any shape.
        R: Stop-line y [m].

    Returns:
        Boolean array of ``y``'s shape.
    """
    return np.asarray(np.asarray(y, dtype=np.float64) < float(R))


def in_exit_arm(
    route: Route, x: ArrayLike, y: ArrayLike, lane_width: float, R: float
) -> NDArray[np.bool_]:
    """Whether centres lie on the route's exit arm (past the box).

    Left: ``x < -l``; straight: ``y > R + 2l``; right: ``x > l``.

    Args:
        route: ``"left"``, ``"straight"`` or ``"right"``.
        x: Centre x [m] in the canonical frame.
        y: Centre y [m], broadcasting with ``x``.
        lane_width: Lane width ``l`` [m], > 0.
        R: Stop-line y [m].

    Returns:
        Boolean array of the broadcast shape of ``x`` and ``y``.

    Raises:
        ValueError: On an unknown route or bad road parameters.
    """
    lw, R = _check_road(lane_width, R)
    _check_route(route)
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    shape = np.broadcast_shapes(x.shape, y.shape)
    if route == "left":
        res = x < -lw
    elif route == "straight":
        res = y > R + 2.0 * lw
    else:
        res = x > lw
    return np.broadcast_to(res, shape).copy() if res.shape != shape else np.asarray(res)


def in_box(points: ArrayLike, lane_width: float, R: float) -> NDArray[np.bool_]:
    """Whether points lie in the (closed) intersection box ``[-l, l] x [R, R + 2l]``.

    Args:
        points: Points [m] in the canonical frame, shape ``(..., 2)``.
        lane_width: Lane width ``l`` [m], > 0.
        R: Stop-line y [m].

    Returns:
        Boolean array, shape ``(...)``.

    Raises:
        ValueError: On NaN/inf, a shape not ``(..., 2)`` or bad road parameters.
    """
    lw, R = _check_road(lane_width, R)
    p = _check_points("points", points)
    px, py = p[..., 0], p[..., 1]
    return (np.abs(px) <= lw) & (py >= R) & (py <= R + 2.0 * lw)


def corners_in_box(corners: ArrayLike, lane_width: float, R: float) -> NDArray[np.bool_]:
    """Conflict-zone occupancy: whether any corner of a box is in the intersection box.

    A vehicle enters the conflict zone when a corner of its box is inside and
    clears it when all four have left (DESIGN.md section 2).

    Args:
        corners: Box corners [m] in the canonical frame, shape ``(..., 4, 2)``.
        lane_width: Lane width ``l`` [m], > 0.
        R: Stop-line y [m].

    Returns:
        Boolean array, shape ``(...)``.

    Raises:
        ValueError: On NaN/inf, a shape not ``(..., 4, 2)`` or bad road parameters.
    """
    c = _check_corners("corners", corners)
    return in_box(c, lane_width, R).any(axis=-1)


def lane_boundary_value(
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    semi_major: ArrayLike,
    semi_minor: ArrayLike,
    route: Route,
    lane_width: float,
    R: float,
) -> NDArray[np.float64]:
    """Lane-keeping constraint value (DESIGN.md section 6, "lane boundaries").

    The closest point of each edge of the vehicle's own lane replaces the
    opponent's vertices in eq. 11: ``max over the two edges of
    ellipse_value(closest point)``. The lane is the approach lane when the
    centre is on the approach arm (``y < R``; checked first), the route's exit
    lane when it is on the exit arm; inside the box (or anywhere else) there
    are no lane edges and the value is ``-inf`` (the off-road term covers it).

    Args:
        x: Vehicle centre x [m] in its canonical frame, e.g. shape ``(N, T)``.
        y: Vehicle centre y [m], broadcasting with ``x``.
        theta: Heading [rad], broadcasting.
        semi_major: Ellipse semi-axis ``D`` [m] (eq. 12), > 0, broadcasting.
        semi_minor: Ellipse semi-axis ``d`` [m] (eq. 12), > 0, broadcasting.
        route: ``"left"``, ``"straight"`` or ``"right"``.
        lane_width: Lane width ``l`` [m], > 0.
        R: Stop-line y [m].

    Returns:
        Constraint value, shape = broadcast shape of the array inputs:
        positive = an edge is inside the safety ellipse (violated), ``-inf``
        where no lane edge applies.

    Raises:
        ValueError: On NaN/inf, non-positive semi-axes, an unknown route, bad
            road parameters or shapes that do not broadcast.
    """
    lw, R = _check_road(lane_width, R)
    edges = lane_edges(route, lw, R)
    x, y, theta = (_as_float_array(n, v) for n, v in (("x", x), ("y", y), ("theta", theta)))
    semi_major = _as_float_array("semi_major", semi_major)
    semi_minor = _as_float_array("semi_minor", semi_minor)
    for name, arr in (("x", x), ("y", y), ("theta", theta)):
        _check_finite(name, arr)
    _check_positive("semi_major", semi_major)
    _check_positive("semi_minor", semi_minor)
    try:
        shape = np.broadcast_shapes(
            x.shape, y.shape, theta.shape, semi_major.shape, semi_minor.shape
        )
    except ValueError as exc:
        raise ValueError(
            f"shapes do not broadcast: x{x.shape}, y{y.shape}, theta{theta.shape}, "
            f"semi_major{semi_major.shape}, semi_minor{semi_minor.shape}"
        ) from exc

    xb, yb = np.broadcast_to(x, shape), np.broadcast_to(y, shape)
    centre = np.stack((xb, yb), axis=-1)[..., None, :]  # (..., 1, 2)
    on_approach = in_approach_arm(yb, R)
    on_exit = in_exit_arm(route, xb, yb, lw, R) & ~on_approach
    out = np.full(shape, -np.inf)
    for lane, mask in ((edges.approach, on_approach), (edges.exit, on_exit)):
        if not mask.any():
            continue
        # Closest point on each of the lane's two edges, (n, 2, 2).
        pts = closest_point_on_ray(centre[mask], lane.origins, lane.directions)
        val = ellipse_value(
            pts,
            xb[mask],
            yb[mask],
            np.broadcast_to(theta, shape)[mask],
            np.broadcast_to(semi_major, shape)[mask],
            np.broadcast_to(semi_minor, shape)[mask],
            check=False,
        )
        out[mask] = val.max(axis=-1)
    return out
