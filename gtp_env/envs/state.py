"""The global state, as PettingZoo defines it: a bounded float32 vector in ``state_space``.

:meth:`gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv.state` returns both vehicles'
full state and the episode clock, for centralized critics (MAPPO, QMIX, TorchRL's
``return_state=True``, RLlib's global observations). Positions are in the *world* frame
(one frame for both vehicles), relative to the intersection centre ``(0, R + l)``; each
entry is a physical quantity divided by a fixed scale and clipped into its bounds, so the
space is bounded. Entries ``0-12`` are the ego's, ``13-25`` the opponent's (the same
fields, prefixed ``opponent_``), then the clock:

===  ==================  =================================================  =========  ========
idx  name                quantity                                           scale      bounds
===  ==================  =================================================  =========  ========
0    ``ego_x``           world x, from the intersection centre              200 m      [-1, 1]
1    ``ego_y``           world y, from the intersection centre              200 m      [-1, 1]
2    ``ego_cos_theta``   cos of the world heading                           1          [-1, 1]
3    ``ego_sin_theta``   sin of the world heading                           1          [-1, 1]
4    ``ego_v``           speed                                              V_max m/s  [0, 1]
5    ``ego_s``           arc length along its path (0 at p1)                200 m      [-1, 1]
6    ``ego_kappa``       path curvature at its position                     1 1/m      [-1, 1]
7    ``ego_d_zone``      signed distance to the conflict zone (as the obs)  200 m      [-1, 1]
8    ``ego_committed``   1 once its waypoints are locked (in the curve)     1          [0, 1]
9    ``ego_x2``          committed waypoint x2 (strategy units), else 0     20 m       [-1, 1]
10   ``ego_y2``          committed waypoint y2 (past the stop line), else 0 20 m       [-1, 1]
11   ``ego_x3``          committed waypoint x3, else 0                      20 m       [-1, 1]
12   ``ego_y3``          committed waypoint y3 (past the stop line), else 0 20 m       [-1, 1]
13   ``opponent_x``      ... the same 13 fields for the opponent ...        ...        ...
26   ``time``            time since the start of the episode                T_ep s     [0, 1]
===  ==================  =================================================  =========  ========

``T_ep`` is the episode duration (``scenario.time.episode_duration``, 30 s by default);
one-shot episodes end at ``T_h`` (0.4 with the defaults). The structured scene the
model-based agents read is ``env.scene`` (:class:`gtp_env.model.scene.Scene`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from gtp_env.config import AGENTS, MAX_DISTANCE, ScenarioConfig
from gtp_env.geometry.frames import intersection_centre

POSITION_SCALE = MAX_DISTANCE
"""Scale of the positions, arc lengths and distances [m]."""
WAYPOINT_SCALE = 20.0
"""Scale of the committed waypoints [m] (the strategy boxes span about +-9 m)."""

VEHICLE_STATE_FIELDS: tuple[tuple[str, float, float], ...] = (
    ("x", -1.0, 1.0),
    ("y", -1.0, 1.0),
    ("cos_theta", -1.0, 1.0),
    ("sin_theta", -1.0, 1.0),
    ("v", 0.0, 1.0),
    ("s", -1.0, 1.0),
    ("kappa", -1.0, 1.0),
    ("d_zone", -1.0, 1.0),
    ("committed", 0.0, 1.0),
    ("x2", -1.0, 1.0),
    ("y2", -1.0, 1.0),
    ("x3", -1.0, 1.0),
    ("y3", -1.0, 1.0),
)
"""(name, low, high) of each vehicle's entries, in order."""

STATE_FIELDS: tuple[tuple[str, float, float], ...] = (
    *((f"{agent}_{name}", lo, hi) for agent in AGENTS for name, lo, hi in VEHICLE_STATE_FIELDS),
    ("time", 0.0, 1.0),
)
"""(name, low, high) of each state entry, in order (module docstring)."""

STATE_NAMES = tuple(name for name, _, _ in STATE_FIELDS)
STATE_DIM = len(STATE_FIELDS)
STATE_LOW = np.array([lo for _, lo, _ in STATE_FIELDS], dtype=np.float32)
STATE_HIGH = np.array([hi for _, _, hi in STATE_FIELDS], dtype=np.float32)


def state_space() -> spaces.Box:
    """A new ``Box(STATE_LOW, STATE_HIGH, (27,), float32)``."""
    return spaces.Box(STATE_LOW.copy(), STATE_HIGH.copy(), dtype=np.float32)


def signed_zone_distance(track: Any) -> float:
    """A track's distance to the conflict zone as observed [m]: > 0 before it, 0 inside,
    minus the distance once cleared (:mod:`gtp_env.envs.observation`)."""
    if track.inside:
        return 0.0
    return -track.zone_distance if track.cleared else track.zone_distance


def build_state(tracks: dict[str, Any], scene: Any, cfg: ScenarioConfig) -> np.ndarray:
    """The state vector (module docstring) of the tracks' last points and the scene.

    Args:
        tracks: ``{agent: Track}`` (:class:`gtp_env.envs.episode.Track`), each at the
            scene's instant.
        scene: the current :class:`gtp_env.model.scene.Scene` (committed waypoints, time).
        cfg: the scenario.
    """
    cx, cy = intersection_centre(cfg.road.lane_width, cfg.road.R)
    v_max = cfg.safety.v_max
    values: list[float] = []
    for agent in AGENTS:
        s, v, x, y, theta, _, _, _, kappa = tracks[agent].point()
        wp = scene.vehicle(agent).waypoints
        x2, y2, x3, y3 = (0.0, 0.0, 0.0, 0.0) if wp is None else wp
        values += [
            (x - cx) / POSITION_SCALE,
            (y - cy) / POSITION_SCALE,
            np.cos(theta),
            np.sin(theta),
            v / v_max,
            s / POSITION_SCALE,
            kappa,
            signed_zone_distance(tracks[agent]) / POSITION_SCALE,
            float(wp is not None),
            x2 / WAYPOINT_SCALE,
            y2 / WAYPOINT_SCALE,
            x3 / WAYPOINT_SCALE,
            y3 / WAYPOINT_SCALE,
        ]
    values.append(scene.time / cfg.time.episode_duration)
    out = np.array(values, dtype=np.float32)
    return np.clip(out, STATE_LOW, STATE_HIGH, out=out)
