"""Pure-numpy geometry of the GTP-UDrive game: boxes, GTC, safety ellipses, road.

Conventions (used by every function here):

- World frame in metres [m]: x east, y north; angles in radians [rad], CCW
  from +x.
- A box (a vehicle's oriented bounding box, OBB) is its centre ``(x, y)``,
  heading ``theta``, ``length`` along the heading and ``width`` across it.
- Corners arrays have shape ``(..., 4, 2)`` in counter-clockwise order:
  front-right, front-left, rear-left, rear-right.
- Every function broadcasts over arbitrary leading dimensions ``...``.
- Bad inputs (NaN/inf, wrong shapes, non-positive sizes) raise ``ValueError``;
  only the hot-path kernel :func:`gap_to_collision_poses` (and
  ``ellipse_value(..., check=False)``) skip validation.
- Road functions work in a vehicle's canonical frame (see
  :mod:`gtp_env.geometry.road`): it approaches from the south on the lane
  ``x in [0, l]``, stop line ``y = R``, intersection box
  ``[-l, l] x [R, R + 2l]``.

Paper equations: GTC by the Separating Axis Theorem (eqs. 7-8) in
:mod:`~gtp_env.geometry.sat`; the elliptic safety zone (eqs. 10-12) in
:mod:`~gtp_env.geometry.ellipse`; lane boundaries and off-road distance
(DESIGN.md section 6) in :mod:`~gtp_env.geometry.road`.
"""

from __future__ import annotations

from gtp_env.geometry.boxes import box_corners
from gtp_env.geometry.ellipse import (
    ellipse_value,
    rear_semi_axis,
    safety_zone_axes,
    safety_zone_outline,
)
from gtp_env.geometry.road import (
    ROUTES,
    LaneEdges,
    RouteLaneEdges,
    closest_point_on_ray,
    closest_point_on_segment,
    corners_in_box,
    in_approach_arm,
    in_box,
    in_exit_arm,
    lane_boundary_value,
    lane_edges,
    off_road_distance,
)
from gtp_env.geometry.sat import gap_to_collision, gap_to_collision_poses

__all__ = [
    "ROUTES",
    "LaneEdges",
    "RouteLaneEdges",
    "box_corners",
    "closest_point_on_ray",
    "closest_point_on_segment",
    "corners_in_box",
    "ellipse_value",
    "gap_to_collision",
    "gap_to_collision_poses",
    "in_approach_arm",
    "in_box",
    "in_exit_arm",
    "lane_boundary_value",
    "lane_edges",
    "off_road_distance",
    "rear_semi_axis",
    "safety_zone_axes",
    "safety_zone_outline",
]
