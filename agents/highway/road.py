"""Road geometry of the bridge: highway-env's routes and their conflict points in both models.

A :class:`RoutePath` is a highway-env route (approach, turn and exit lanes)
with its arc length, 0 at the stop line; :class:`HighwayGeometry` caches the
routes of one road network and the :class:`Conflict` of each pair of routes:
where each vehicle's body enters and clears the other's lane strip, in
highway-env's geometry and in ours. :func:`vehicle_route` reads a car's route
from its lanes, and :class:`EgoRoute` finds the ego's at its first decision.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from highway_env.road.lane import AbstractLane
from highway_env.vehicle.kinematics import Vehicle

from agents.highway.scenario import ARM_APPROACH, TURN_ROUTE
from gtp_env.config import ScenarioConfig
from gtp_env.geometry.frames import to_world
from gtp_env.model.paths import build_paths
from gtp_env.model.strategy import Y2, Y3

CONFLICT_GAP = float(Vehicle.WIDTH)
"""Width of a vehicle's lane strip (one car width, centred on its centre line) [m]."""


def _arm(node: str) -> int | None:
    """Arm index of a node name ("o2", "ir2", "il2" -> 2)."""
    digits = node.lstrip("oilr")
    return int(digits) if digits.isdigit() else None


@dataclass(frozen=True)
class RoutePath:
    """A highway-env route from arm ``arm`` to exit ``dest``: approach, turn and exit lanes.

    ``s`` along it is the centre's arc length, 0 at the stop line (the end of
    the approach lane ``o{arm} -> ir{arm}``), negative before.
    """

    arm: int
    dest: int
    lane_indices: tuple[tuple[str, str, int], ...]
    lanes: tuple[AbstractLane, ...]
    offsets: tuple[float, ...]
    """Arc length where each lane starts [m]."""

    @classmethod
    def build(cls, network: Any, arm: int, dest: int) -> RoutePath:
        idx = (
            (f"o{arm}", f"ir{arm}", 0),
            (f"ir{arm}", f"il{dest}", 0),
            (f"il{dest}", f"o{dest}", 0),
        )
        lanes = tuple(network.get_lane(i) for i in idx)
        offsets = (-lanes[0].length, 0.0, lanes[1].length)
        return cls(arm, dest, idx, lanes, offsets)

    @property
    def route(self) -> str:
        """Our route name (left, straight, right)."""
        return TURN_ROUTE[(self.dest - self.arm) % 4]

    def locate(self, position: np.ndarray, hint: tuple | None = None) -> tuple[float, float, int]:
        """``(s [m], lateral offset [m], lane number)`` of a point projected on the route.

        The lane is the one the point projects inside with the smallest lateral
        offset; ``hint`` (a highway-env lane index) wins when it is on the route
        and the point lies on it.
        """
        best = None
        for k, lane in enumerate(self.lanes):
            lon, lat = lane.local_coordinates(position)
            inside = (-0.5 if k else -np.inf) <= lon <= (lane.length + 0.5 if k < 2 else np.inf)
            if not inside:
                continue
            score = abs(lat) - (
                0.5 if hint is not None and hint[:2] == self.lane_indices[k][:2] else 0.0
            )
            if best is None or score < best[0]:
                best = (score, self.offsets[k] + lon, lat, k)
        if best is None:  # behind the approach lane's start
            lon, lat = self.lanes[0].local_coordinates(position)
            return self.offsets[0] + lon, lat, 0
        return best[1], best[2], best[3]

    def lane_number(self, s: float) -> int:
        """Which of the three lanes holds arc length ``s`` (0 approach, 1 turn, 2 exit)."""
        k = int(np.searchsorted(np.asarray(self.offsets), s, side="right") - 1)
        return min(max(k, 0), 2)

    def position_heading(self, s: float) -> tuple[np.ndarray, float]:
        """Centre-line point [m] and heading [rad] (highway-env frame) at arc length ``s``."""
        k = self.lane_number(s)
        lon = s - self.offsets[k]
        lane = self.lanes[k]
        return lane.position(lon, 0.0), float(lane.heading_at(lon))

    def polyline(
        self, s_from: float, s_to: float, ds: float = 0.2
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc lengths (K,), centre-line points (K, 2) [m] and headings (K,) [rad], every ``ds``."""
        s = np.arange(s_from, s_to, ds)
        pts, heads = zip(*(self.position_heading(float(v)) for v in s), strict=True)
        return s, np.array(pts), np.array(heads)


@dataclass(frozen=True)
class Conflict:
    """Where each of two vehicles' bodies is in the other's lane strip, in both models.

    A vehicle *enters* the other's lane strip when its body (a highway-env
    box, :data:`Vehicle.LENGTH` x :data:`Vehicle.WIDTH`, on its route's centre
    line) comes within half a strip width (:data:`CONFLICT_GAP`) of the
    other's centre line, and *clears* it at the end of that stretch. ``hw_*``
    are arc lengths from the vehicle's highway-env stop line, ``model_*`` from
    its stop line in our model (0 at p1).

    Mapping **[choice: highway-mapping]**: the ego is placed at ``s + shift_ego``, so both models
    agree on its distance to its entry. Our compact box makes the stretches
    shorter than highway-env's (for the left turn against the oncoming car,
    7.8 m instead of 10.2 m for the ego and 8.0 m instead of 10.8 m for the
    other); the time windows are kept conservative by lengthening the *other*
    car by ``extra_length`` = both shortfalls and placing it at ``s +
    shift_other``: it then clears the ego's strip when it does in highway-env,
    and enters it earlier by the ego's shortfall (the ego's own stretch is
    too short in our model by that much).
    """

    hw_ego: float
    hw_other: float
    model_ego: float
    model_other: float
    hw_ego_clear: float
    """The ego's highway-env arc length when it clears the other's strip [m]."""
    hw_other_clear: float
    """The other's highway-env arc length when it clears the ego's strip [m]."""
    model_ego_clear: float
    """The ego's arc length in our model when it clears the other's strip [m]."""
    model_other_clear: float
    """The other's arc length in our model when it clears the ego's strip [m]."""

    @property
    def ego_shortfall(self) -> float:
        """How much shorter the ego's stretch is in our model than in highway-env's [m] (>= 0)."""
        return max((self.hw_ego_clear - self.hw_ego) - (self.model_ego_clear - self.model_ego), 0.0)

    @property
    def other_shortfall(self) -> float:
        """How much shorter the other's stretch is in our model [m] (>= 0)."""
        hw = self.hw_other_clear - self.hw_other
        return max(hw - (self.model_other_clear - self.model_other), 0.0)

    @property
    def extra_length(self) -> float:
        """Length added to the other car in our model [m]."""
        return self.ego_shortfall + self.other_shortfall

    @property
    def shift_ego(self) -> float:
        """Ego shift from highway-env's arc length to ours [m]."""
        return self.model_ego - self.hw_ego

    @property
    def shift_other(self) -> float:
        """Other car's shift from highway-env's arc length to ours [m] (with ``extra_length``)."""
        return self.model_other - self.hw_other + 0.5 * (self.ego_shortfall - self.other_shortfall)


def _entry(
    s: np.ndarray, points: np.ndarray, heading: np.ndarray, other: np.ndarray
) -> tuple[float, float] | None:
    """``(enter, clear)`` arc lengths of a body in the lane strip of ``other``, or None.

    The body is a highway-env-sized box centred on ``points`` (K, 2) with
    ``heading`` (K,); it is in the strip while a point of the other's centre
    line ``other`` (M, 2) lies within half a strip width (:data:`CONFLICT_GAP`)
    of it (box inflated by that much, square corners). ``clear`` ends the first
    such stretch.
    """
    d = other[None, :, :] - points[:, None, :]
    c, sn = np.cos(heading)[:, None], np.sin(heading)[:, None]
    lon = np.abs(d[..., 0] * c + d[..., 1] * sn)
    lat = np.abs(-d[..., 0] * sn + d[..., 1] * c)
    half = 0.5 * CONFLICT_GAP
    inside = ((lon < 0.5 * Vehicle.LENGTH + half) & (lat < 0.5 * Vehicle.WIDTH + half)).any(axis=1)
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        return None
    first = int(idx[0])
    out = np.flatnonzero(~inside[first:])
    last = first + int(out[0]) - 1 if out.size else len(s) - 1
    return float(s[first]), float(s[last])


@functools.lru_cache(maxsize=64)
def _model_polyline(
    route: str, approach: str, nominal: tuple[float, ...], lane_width: float, R: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Our nominal path of a route in the world frame: ``s`` (K,), points (K, 2), headings (K,)."""
    wp = np.array(nominal, dtype=np.float64)[None, :]
    wp[0, Y2] += R  # the waypoints' y are absolute in strategy units
    wp[0, Y3] += R
    path = build_paths(route, wp, lane_width, R)
    s = np.arange(-30.0, float(path.curve_end[0]) + 30.0, 0.2)
    xc, yc, thc, _ = path.sample(s)
    x, y, th = to_world(xc[0], yc[0], thc[0], approach, lane_width, R)
    return s, np.stack([x, y], axis=1), np.asarray(th)


class HighwayGeometry:
    """Routes of one highway-env road network and their conflict points in both models."""

    def __init__(self, network: Any, cfg: ScenarioConfig) -> None:
        self.network = network
        self.cfg = cfg
        self._routes: dict[tuple[int, int], RoutePath] = {}
        self._conflicts: dict[tuple[int, int, int, int], Conflict | None] = {}

    def route(self, arm: int, dest: int) -> RoutePath:
        """The :class:`RoutePath` from arm ``arm`` to exit ``dest`` (cached)."""
        key = (arm, dest)
        if key not in self._routes:
            self._routes[key] = RoutePath.build(self.network, arm, dest)
        return self._routes[key]

    def _model_path(self, approach: str, route: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        road = self.cfg.road
        nominal = tuple(self.cfg.strategy_boxes[route].nominal)
        return _model_polyline(route, approach, nominal, road.lane_width, road.R)

    def conflict(self, ego: RoutePath, other: RoutePath) -> Conflict | None:
        """Conflict of two routes (:class:`Conflict`); None when no body enters another's strip."""
        key = (ego.arm, ego.dest, other.arm, other.dest)
        if key not in self._conflicts:
            self._conflicts[key] = self._compute(ego, other)
        return self._conflicts[key]

    def _compute(self, ego: RoutePath, other: RoutePath) -> Conflict | None:
        if other.arm == ego.arm:
            return None
        he, ho = ego.polyline(-30.0, 45.0), other.polyline(-30.0, 45.0)
        hw_e, hw_o = _entry(*he, ho[1]), _entry(*ho, he[1])
        if hw_e is None or hw_o is None:
            return None
        approach = ARM_APPROACH[(other.arm - ego.arm) % 4]
        me, mo = self._model_path("south", ego.route), self._model_path(approach, other.route)
        m_e, m_o = _entry(*me, mo[1]), _entry(*mo, me[1])
        if m_e is None or m_o is None:  # no conflict in our geometry: align the stop lines
            m_e, m_o = hw_e, hw_o
        return Conflict(
            hw_ego=hw_e[0],
            hw_other=hw_o[0],
            model_ego=m_e[0],
            model_other=m_o[0],
            hw_ego_clear=hw_e[1],
            hw_other_clear=hw_o[1],
            model_ego_clear=m_e[1],
            model_other_clear=m_o[1],
        )


def vehicle_route(vehicle: Vehicle) -> tuple[int, int] | None:
    """``(arm, destination)`` of a highway-env car from its lane and planned route, or None.

    None for a car already on an exit lane (``il* -> o*``) or without a route.
    """
    route = list(getattr(vehicle, "route", None) or [])
    nodes = [vehicle.lane_index] + route if vehicle.lane_index else route
    arm = None
    for frm, _to, _id in nodes:
        if frm.startswith(("o", "ir")):
            arm = _arm(frm)
            break
    if arm is None or not route:
        return None
    last = route[-1][1]
    if not last.startswith("o"):
        return None
    dest = _arm(last)
    return None if dest is None or dest == arm else (arm, dest)


class EgoRoute:
    """The ego's route in the current episode, found at its first decision."""

    def __init__(self, route: str | None) -> None:
        self.route = route
        self.geometry: HighwayGeometry | None = None
        self.path: RoutePath | None = None
        self._ego: Vehicle | None = None

    def update(self, env: Any, cfg: ScenarioConfig) -> tuple[RoutePath, float, float, int]:
        """``(route path, s [m], lateral offset [m], lane number)`` of the ego now."""
        ego = env.vehicle
        if self.geometry is None or self.geometry.network is not env.road.network:
            self.geometry = HighwayGeometry(env.road.network, cfg)
            self.path = None
        if self.path is None or self._ego is not ego:
            self._ego = ego
            self.path = self._find(env, ego)
        s, lat, k = self.path.locate(ego.position, getattr(ego, "lane_index", None))
        return self.path, s, lat, k

    def _find(self, env: Any, ego: Vehicle) -> RoutePath:
        ad = vehicle_route(ego)
        if ad is not None and self.route is None:
            return self.geometry.route(*ad)
        arm = ad[0] if ad is not None else _arm(ego.lane_index[0]) or 0
        if self.route is not None:
            return self.geometry.route(
                arm, (arm + {"left": 1, "straight": 2, "right": 3}[self.route]) % 4
            )
        if ad is not None:
            return self.geometry.route(*ad)
        dest = env.config.get("destination") or "o1"
        return self.geometry.route(arm, _arm(dest))
