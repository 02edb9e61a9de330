"""Canonical frame of each approach and its map to the world frame.

Every vehicle's path, lane edges and stop line are built in its *canonical
frame*, in which it approaches from the south driving north on the lane
``x in [0, l]`` with its stop line at ``y = R``. The intersection is symmetric
under quarter turns about its centre ``(0, R + l)``, so the world pose of a
vehicle arriving from another arm is that canonical pose turned about the
centre by the approach angle: south 0, east pi/2, north pi, west -pi/2.
"""

from __future__ import annotations

import numpy as np

APPROACH_ANGLE = {"south": 0.0, "east": 0.5 * np.pi, "north": np.pi, "west": -0.5 * np.pi}
"""Rotation from the canonical frame to the world frame per approach [rad]."""


def intersection_centre(lane_width: float, R: float) -> tuple[float, float]:
    """Centre of the intersection box (0, R + l) [m]."""
    return 0.0, R + lane_width


def turn_about_centre(x, y, theta, phi: float, lane_width: float, R: float):
    """Pose (x [m], y [m], theta [rad]) turned by ``phi`` [rad] about the intersection
    centre, for arrays of any shape or scalars."""
    if phi == 0.0:
        return x, y, theta
    cx, cy = intersection_centre(lane_width, R)
    c, s = np.cos(phi), np.sin(phi)
    dx, dy = x - cx, y - cy
    return cx + c * dx - s * dy, cy + s * dx + c * dy, theta + phi


def to_world(
    x: np.ndarray, y: np.ndarray, theta: np.ndarray, approach: str, lane_width: float, R: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Canonical pose (x [m], y [m], theta [rad]) -> world pose, for arrays of any shape."""
    return turn_about_centre(x, y, theta, APPROACH_ANGLE[approach], lane_width, R)
