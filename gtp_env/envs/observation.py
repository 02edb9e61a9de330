"""Per-agent observation: a bounded, normalized float32 vector (16 entries).

Each agent observes itself in its *canonical frame* (the frame in which it
approaches from the south, driving north; see :mod:`gtp_env.geometry.frames`) and the
other vehicle *relative to its own body frame* (x forward, y to the left).
Every entry is a physical quantity divided by a fixed scale and clipped into
the bounds of :data:`OBSERVATION_FIELDS`, so the space is bounded and the same
for both agents:

===  ===============  =====================================================  ==========  =============
idx  name             quantity                                               scale       bounds
===  ===============  =====================================================  ==========  =============
0    ``x``            own canonical x                                        200 m       [-1, 1]
1    ``y``            own canonical y - R (metres past the stop line)        200 m       [-1, 1]
2    ``cos_theta``    cos of own canonical heading                           1           [-1, 1]
3    ``sin_theta``    sin of own canonical heading                           1           [-1, 1]
4    ``v``            own speed                                              V_max m/s   [0, 1]
5    ``s``            own arc length along its path (0 at p1)                200 m       [-1, 1]
6    ``d_stop``       front bumper to the stop line (> 0 before it)          200 m       [-1, 1]
7    ``d_zone``       own distance to the conflict zone (signed, see below)  200 m       [-1, 1]
8    ``committed``    1 once its waypoints are locked (in the curve), else 0  1           [0, 1]
9    ``other_dx``     other's centre, forward in own body frame              200 m       [-1, 1]
10   ``other_dy``     other's centre, to the left in own body frame          200 m       [-1, 1]
11   ``other_cos``    cos of other's heading minus own heading               1           [-1, 1]
12   ``other_sin``    sin of other's heading minus own heading               1           [-1, 1]
13   ``other_v``      other's speed                                          V_max m/s   [0, 1]
14   ``other_d_zone`` other's distance to the conflict zone (signed)         200 m       [-1, 1]
15   ``time``         time since the start of the episode                    T_h s       [0, 1]
===  ===============  =====================================================  ==========  =============

Distance to the conflict zone (the intersection box ``x in [-l, l]``,
``y in [R, R + 2l]``): before the vehicle has entered it, the distance from
its nearest box corner to the zone [m] (> 0); 0 while any corner is inside;
after it has cleared the zone, minus that distance (< 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from gtp_env.config import MAX_DISTANCE, ScenarioConfig
from gtp_env.kernels import step as kernels

POSITION_SCALE = MAX_DISTANCE
"""Scale of every position and distance entry [m] (200 m: the longest initial distance)."""

OBSERVATION_FIELDS: tuple[tuple[str, float, float], ...] = (
    ("x", -1.0, 1.0),
    ("y", -1.0, 1.0),
    ("cos_theta", -1.0, 1.0),
    ("sin_theta", -1.0, 1.0),
    ("v", 0.0, 1.0),
    ("s", -1.0, 1.0),
    ("d_stop", -1.0, 1.0),
    ("d_zone", -1.0, 1.0),
    ("committed", 0.0, 1.0),
    ("other_dx", -1.0, 1.0),
    ("other_dy", -1.0, 1.0),
    ("other_cos", -1.0, 1.0),
    ("other_sin", -1.0, 1.0),
    ("other_v", 0.0, 1.0),
    ("other_d_zone", -1.0, 1.0),
    ("time", 0.0, 1.0),
)
"""(name, low, high) of each observation entry, in order."""

OBSERVATION_NAMES = tuple(name for name, _, _ in OBSERVATION_FIELDS)
OBS_DIM = len(OBSERVATION_FIELDS)
OBS_LOW = np.array([lo for _, lo, _ in OBSERVATION_FIELDS], dtype=np.float32)
OBS_HIGH = np.array([hi for _, _, hi in OBSERVATION_FIELDS], dtype=np.float32)


def observation_space() -> spaces.Box:
    """A new ``Box(OBS_LOW, OBS_HIGH, (16,), float32)``."""
    return spaces.Box(OBS_LOW.copy(), OBS_HIGH.copy(), dtype=np.float32)


@dataclass(frozen=True)
class VehicleView:
    """What the observation needs of one vehicle at one instant."""

    xc: float
    """Canonical x [m]."""
    yc: float
    """Canonical y [m]."""
    thetac: float
    """Canonical heading [rad]."""
    x: float
    """World x [m]."""
    y: float
    """World y [m]."""
    theta: float
    """World heading [rad]."""
    v: float
    """Speed [m/s]."""
    s: float
    """Arc length along the path, 0 at p1 [m]."""
    length: float
    """Vehicle length [m]."""
    committed: bool
    """Waypoints locked (the vehicle is in or past its curve)."""
    zone_distance: float
    """Signed distance to the conflict zone [m] (see the module docstring)."""


def zone_distance(corners: np.ndarray, lane_width: float, R: float) -> float:
    """Distance from the nearest of 4 corners (shape (4, 2), canonical frame) to the box [m].

    0 when a corner is inside the (closed) intersection box.
    """
    dx = np.maximum(np.abs(corners[:, 0]) - lane_width, 0.0)
    dy = np.maximum(np.maximum(R - corners[:, 1], corners[:, 1] - (R + 2.0 * lane_width)), 0.0)
    return float(np.hypot(dx, dy).min())


def build_observation(own: VehicleView, other: VehicleView, cfg: ScenarioConfig, time: float):
    """The normalized, clipped float32 observation (16,) of ``own`` (layout: module docstring)."""
    out = np.empty(OBS_DIM, dtype=np.float32)
    kernels.observation(
        own.xc,
        own.yc,
        own.thetac,
        own.x,
        own.y,
        own.theta,
        own.v,
        own.s,
        own.length,
        own.zone_distance,
        own.committed,
        other.x,
        other.y,
        other.theta,
        other.v,
        other.zone_distance,
        cfg.road.R,
        POSITION_SCALE,
        cfg.safety.v_max,
        time / cfg.time.horizon,
        OBS_LOW,
        OBS_HIGH,
        out,
    )
    return out
