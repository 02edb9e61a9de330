"""The shield's threat model by highway-env itself: the road rolled forward without the ego.

highway-env's other cars are deterministic: each follows its route with its IDM behind the
car ahead, and its :class:`~highway_env.road.regulation.RegulatedRoad` stops a car for
half a second (``target_speed = 0``) whenever its constant-speed prediction meets a car
with priority over it, then sends it on towards its lane's speed limit. A car can
therefore stop and start again several times for a *third* car, which neither a
constant-speed nor a free-IDM prediction of the car alone foresees (issue 21: two of the
development crashes were such cars, and the union of both predictions made the ego wait
for cars 4-8 s away). :func:`road_rollout` predicts every car at once by the road's own
``act`` / ``step`` on a copy of it:

- the copy shares the road network (lanes are never changed) and copies the cars, the
  regulation's step counter (its half-second phase) and the road's random generator, so
  that the environment itself is left exactly as it was;
- the ego is left out **[choice: highway-rollout-without-ego]**: the cars that would yield
  to it or slow down behind it are predicted not to, so their predicted occupancy of the
  ego's strip is the earliest one (the ego never yields in highway-env, the shield makes
  it);
- no car is spawned (highway-env spawns at the far end of its 100 m approach lanes, more
  than the shield's margin away from any conflict within the first seconds); after
  ``horizon`` each car goes on at its speed limit (the earliest it can arrive).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from highway_env import utils as hw_utils
from highway_env.road.lane import CircularLane, StraightLane
from highway_env.road.road import RoadNetwork

from agents.highway.road import RoutePath

SIM_HORIZON = 8.0
"""How far the road is rolled forward [s] (after it: each car at its speed limit)."""


TIE = 1e-9
"""Two lanes closer than this in highway-env's lane distance are settled by its own search."""


class _LaneTable(RoadNetwork):
    """A road network whose closest-lane search is one vectorised pass over its lanes.

    Same lanes (the graph is shared) and the same answer as
    :meth:`RoadNetwork.get_closest_lane_index` (``distance_with_heading``, first minimum in
    the graph's order): near-ties (within :data:`TIE`) are handed to highway-env's own
    search. Only straight and circular lanes (every lane of the intersection).
    """

    def __init__(self, network: RoadNetwork) -> None:
        super().__init__()
        self.graph = network.graph
        self.reversed_lane_indices = getattr(network, "reversed_lane_indices", set())
        self.indexes: list[tuple[str, str, int]] = []
        rows = []
        for _from, to_dict in network.graph.items():
            for _to, lanes in to_dict.items():
                for _id, lane in enumerate(lanes):
                    self.indexes.append((_from, _to, _id))
                    if type(lane) is StraightLane:
                        rows.append((0, *lane.start, *lane.direction, lane.heading, lane.length, 1))
                    elif type(lane) is CircularLane:
                        rows.append(
                            (
                                1,
                                *lane.center,
                                lane.radius,
                                lane.start_phase,
                                0.0,
                                lane.length,
                                lane.direction,
                            )
                        )
                    else:
                        raise TypeError(f"no vectorised distance for {type(lane).__name__}")
        a = np.array(rows, dtype=np.float64)
        self._circ = a[:, 0] == 1.0
        self._a = a

    @staticmethod
    def supports(network: RoadNetwork) -> bool:
        """Whether every lane of ``network`` is straight or circular."""
        return all(
            type(lane) in (StraightLane, CircularLane)
            for to_dict in network.graph.values()
            for lanes in to_dict.values()
            for lane in lanes
        )

    def get_closest_lane_index(self, position: np.ndarray, heading: float | None = None):
        if heading is None:
            return super().get_closest_lane_index(position, heading)
        a, circ = self._a, self._circ
        px, py = float(position[0]), float(position[1])
        # straight lanes: start (1, 2), direction (3, 4), heading 5, length 6
        dx, dy = px - a[:, 1], py - a[:, 2]
        lon = dx * a[:, 3] + dy * a[:, 4]
        lat = dx * -a[:, 4] + dy * a[:, 3]
        lane_heading = a[:, 5].copy()
        # circular lanes: centre (1, 2), radius 3, start phase 4, length 6, direction 7
        cd, rad, ph0 = a[circ, 7], a[circ, 3], a[circ, 4]
        phi = np.arctan2(dy[circ], dx[circ])
        phi = ph0 + (((phi - ph0) + np.pi) % (2 * np.pi) - np.pi)
        r = np.hypot(dx[circ], dy[circ])
        lon[circ] = cd * (phi - ph0) * rad
        lat[circ] = cd * (rad - r)
        lane_heading[circ] = (cd * lon[circ] / rad + ph0) + np.pi / 2 * cd
        length = a[:, 6]
        angle = np.abs(((heading - lane_heading) + np.pi) % (2 * np.pi) - np.pi)
        dist = np.abs(lat) + np.maximum(lon - length, 0) + np.maximum(0 - lon, 0) + angle
        order = np.argsort(dist, kind="stable")
        if dist[order[1]] - dist[order[0]] < TIE:
            return super().get_closest_lane_index(position, heading)
        return self.indexes[int(order[0])]


_TABLES: dict[int, tuple[RoadNetwork, _LaneTable | None]] = {}


def lane_table(network: RoadNetwork) -> RoadNetwork:
    """The network with the vectorised closest-lane search (cached; the network itself when
    a lane type is not supported)."""
    held = _TABLES.get(id(network))
    if held is None or held[0] is not network:
        if len(_TABLES) > 8:
            _TABLES.clear()
        held = _TABLES[id(network)] = (
            network,
            _LaneTable(network) if _LaneTable.supports(network) else None,
        )
    return held[1] if held[1] is not None else network


class _ConflictCheck:
    """highway-env's :meth:`RegulatedRoad.is_conflict_possible` with each car's constant-speed
    prediction computed once per regulation pass instead of once per pair (same answers)."""

    def __init__(self, road: Any) -> None:
        self.road = road
        self.cache: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}

    def _predict(self, v: Any, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        held = self.cache.get(id(v))
        if held is None or held[0] != self.road.steps:
            pos, head = v.predict_trajectory_constant_speed(times)
            held = self.cache[id(v)] = (self.road.steps, np.asarray(pos), np.asarray(head))
        return held[1], held[2]

    def __call__(self, v1: Any, v2: Any, horizon: int = 3, step: float = 0.25) -> bool:
        times = np.arange(step, horizon, step)
        p1, h1 = self._predict(v1, times)
        p2, h2 = self._predict(v2, times)
        near = np.flatnonzero(~(np.linalg.norm(p2 - p1, axis=1) > v1.LENGTH))
        return any(
            hw_utils.rotated_rectangles_intersect(
                (p1[k], 1.5 * v1.LENGTH, 0.9 * v1.WIDTH, h1[k]),
                (p2[k], 1.5 * v2.LENGTH, 0.9 * v2.WIDTH, h2[k]),
            )
            for k in near
        )


def road_rollout(
    road: Any,
    ego: Any,
    cars: list[Any],
    horizon: float = SIM_HORIZON,
    dt: float = 1.0 / 15.0,
    fast: bool = True,
) -> tuple[np.ndarray, dict[int, list[tuple[tuple, float, np.ndarray, float, float]]]]:
    """Roll highway-env's road forward without the ego; the states of ``cars`` on the way.

    Args:
        road: highway-env's road (a :class:`~highway_env.road.regulation.RegulatedRoad`); it
            is not changed.
        ego: the ego vehicle, left out of the rollout.
        cars: the cars whose states are kept (the originals on ``road``).
        horizon: rollout length [s].
        dt: simulation step (``1 / simulation_frequency``) [s].
        fast: the vectorised closest-lane search (:class:`_LaneTable`) and the regulation's
            predictions once per pass (:class:`_ConflictCheck`); False rolls highway-env's
            own code as it is (the same states, slower).

    Returns:
        ``(times (K,) [s], states)``: per car (by ``id`` of the original), one
        ``(lane_index, longitudinal [m] on that lane, position (2,) [m], speed [m/s],
        heading [rad])``
        per time, from now (time 0).
    """
    if horizon <= 0 or dt <= 0:
        raise ValueError(f"horizon and dt must be positive, got horizon={horizon}, dt={dt}")
    network = road.network
    memo: dict[int, Any] = {id(network): network, id(ego): None}
    for to_dict in network.graph.values():
        for lanes in to_dict.values():
            for lane in lanes:
                memo[id(lane)] = lane
    sim = copy.deepcopy(road, memo)
    if fast:
        sim.network = lane_table(network)
        if hasattr(sim, "is_conflict_possible"):  # a RegulatedRoad: same rule, cheaper
            sim.is_conflict_possible = _ConflictCheck(sim)
    sim.vehicles = [v for v in sim.vehicles if v is not None]
    sim.record_history = False
    tracked = [(id(c), memo[id(c)]) for c in cars if id(c) in memo and memo[id(c)] is not None]
    n = int(np.ceil(horizon / dt - 1e-9))
    states: dict[int, list[tuple[tuple, float, np.ndarray, float, float]]] = {
        k: [] for k, _ in tracked
    }

    def record() -> None:
        for key, v in tracked:
            lon = float(v.lane.local_coordinates(v.position)[0])
            states[key].append(
                (v.lane_index, lon, np.array(v.position), float(v.speed), float(v.heading))
            )

    record()
    for _ in range(n):
        sim.act()
        sim.step(dt)
        record()
    return np.arange(n + 1) * dt, states


def rollout_arc_lengths(
    path: RoutePath,
    times: np.ndarray,
    states: list[tuple[tuple, float, np.ndarray, float, float]],
    t: np.ndarray,
    speed_limit: float,
) -> np.ndarray:
    """A car's arc length on its route (T,) [m] at times ``t`` [s] from its rollout states.

    On a lane of its route the arc length is the lane's offset plus the longitudinal
    position; elsewhere (highway-env's closest lane may be another one where lanes
    overlap) the position is projected on the route. After the rollout's last time the
    car goes on at ``speed_limit`` [m/s].
    """
    lanes = {idx[:2]: k for k, idx in enumerate(path.lane_indices)}
    s = np.empty(len(states))
    for i, (lane_index, lon, pos, *_) in enumerate(states):
        k = lanes.get(tuple(lane_index[:2])) if lane_index else None
        s[i] = path.offsets[k] + lon if k is not None else path.locate(pos, lane_index)[0]
    s = np.maximum.accumulate(s)  # projection noise never runs a car backwards
    out = np.interp(t, times, s)
    late = t > times[-1]
    out[late] = s[-1] + speed_limit * (t[late] - times[-1])
    return out
