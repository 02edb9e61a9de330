"""Drive the ego of highway-env's ``intersection-v0`` / ``-v1`` with a GTP-UDrive agent.

highway-env's intersection task (``highway_env/envs/intersection_env.py``) puts
the ego on the south arm of a four-way crossing, with a random stream of
IDM-driven cars on all arms. :class:`HighwayAdapter` lets any agent with the
shared interface (:mod:`agents.base`; by default :class:`agents.GTPAgent`)
drive that ego. At every highway-env decision it

1. reads the road (``env.unwrapped.road.vehicles``, the ego in
   ``controlled_vehicles[0]``) and each car's route (arm, destination);
2. ranks the cars whose route crosses or merges into the ego's route by their
   predicted time to the conflict point (:func:`find_threats`) and keeps the
   ``n_threats`` most threatening;
3. builds one of *our* two-player :class:`~gtp_env.scene.Scene` per threat
   (:func:`threat_scene`), the ego as our ``"ego"`` (south arm), the threat as
   our ``"opponent"`` on its arm and route, arc lengths mapped so both models
   agree on the distance to the conflict point;
4. asks the agent for its strategy, rolls that strategy out
   (:func:`gtp_env.scene.rollout_agent`) and takes the planned speed over the
   next ``window`` seconds; with several threats the slowest plan wins; a car
   ahead on the ego's own route caps it with highway-env's IDM;
5. turns the planned speed into highway-env's action (:class:`Actuator`): the
   meta action ``SLOWER``/``IDLE``/``FASTER`` whose speed response tracks it
   best (``-v0``), or the acceleration that reaches it at the end of the window
   (``-v1``; steering by a route-following controller).

What is mapped, what is approximated
------------------------------------
=========================  ==========================================================
highway-env                our model (:func:`highway_scenario`)
=========================  ==========================================================
lane width 4 m             ``road.lane_width = 4`` (strategy boxes scaled by 4/3.5)
access lanes 100 m         ``road.R = 100`` (frame origin 100 m before the stop line)
speed limit 10 m/s         ``safety.v_max = 10``, cruise-speed boxes ``[0, 10]``
cars 5 m x 2 m             ``vehicle.length = 5``, ``vehicle.width = 2``
arms o0..o3 (S, W, N, E)   ego ``south``; the threat's arm -> ``west/north/east``
destination o(a+1/2/3)     route ``left`` / ``straight`` / ``right``
position on its lanes      arc length ``s``, shifted per vehicle pair so the
                           distance to the conflict point is the same in both
                           models (:class:`Conflict`)
speed                      speed, clipped into ``[0, v_max]``
=========================  ==========================================================

Approximations **[choice]**:

- Geometry. highway-env's stop lines are 11 m from the centre and its turns
  are circular arcs (left radius 13 m, right 9 m); ours are clothoids in a
  box of half-width ``l`` (4 m). Only the distance to the *conflict point*
  (the first point where the two centre lines come within one car width,
  2 m) is kept; the paths in between are ours. Our stop line therefore lies
  a pair-dependent distance from highway-env's (for the left turn against the
  oncoming car, 2 m further on; against the car from the west, 7.4 m), which
  is where "stop at the line" (``tau > 0``) stops the ego in highway-env.
- Waypoints. highway-env's ego follows its lanes, so both vehicles' waypoints
  are committed to the route's nominal ones: the game is played over the
  speed plan ``(v_c, tau)`` only.
- Turning speed. highway-env has no lateral-comfort limit (its cars take every
  turn at up to 10 m/s); our clothoids are tighter, so the lateral cap is
  lifted (``a_lat_max = 100`` m/s^2) and ``kappa_max = 1`` 1/m (our right turn
  peaks at 0.86 1/m).
- Limits. ``a_max = 3`` m/s^2, ``b_max = 5`` m/s^2 (highway-env's continuous
  action range is +-5 m/s^2; its meta actions track the target speed with a
  0.6 s time constant).
- The other car. Our game assumes a rational opponent; highway-env's cars
  follow IDM and yield only by its priority rules. The game is re-solved at
  every decision (1 Hz by default) from the observed state.
- One game per threat. The game has two players; with ``n_threats > 1``
  the ego solves one game per threat and drives the most cautious plan.
  A car ahead on the ego's own route is not a player: it caps the plan with
  highway-env's IDM (``IDMVehicle`` parameters as the environment sets them).

Interface: every policy here (:class:`HighwayAdapter`, :class:`IDMPolicy`,
:class:`ConstantSpeedPolicy`, :class:`RandomPolicy`) has ``reset(seed=None)``
and ``act(env) -> action``, where ``env`` is the (wrapped) highway-env
environment and ``action`` what its ``step`` takes.
"""

from __future__ import annotations

import copy
import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from highway_env import utils as hw_utils
from highway_env.envs.common.action import ContinuousAction, DiscreteMetaAction
from highway_env.road.lane import AbstractLane
from highway_env.road.regulation import RegulatedRoad
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import ControlledVehicle
from highway_env.vehicle.kinematics import Vehicle

from gtp_env.config import MAX_DISTANCE, ScenarioConfig, load_scenario
from gtp_env.envs.observation import VehicleView, build_observation, zone_distance
from gtp_env.frames import to_world
from gtp_env.geometry import box_corners
from gtp_env.paths import build_paths
from gtp_env.scene import Scene, VehicleState, rollout_agent
from gtp_env.strategy import action_to_strategy, agent_bounds

__all__ = [
    "ARM_APPROACH",
    "DESTINATION",
    "Actuator",
    "Conflict",
    "ConstantSpeedPolicy",
    "Decision",
    "HighwayAdapter",
    "HighwayGeometry",
    "IDMPolicy",
    "RandomPolicy",
    "RoutePath",
    "Threat",
    "default_gtp_agent",
    "find_threats",
    "highway_scenario",
    "make_highway_env",
    "threat_scene",
]

# --------------------------------------------------------------------------- #
# Constants
# --------------------------------------------------------------------------- #

ARM_APPROACH = {0: "south", 1: "west", 2: "north", 3: "east"}
"""Our approach name of a highway-env arm, counted from the ego's arm (o0 is south).

highway-env draws with y pointing down; seen on screen its arms o0, o1, o2, o3
are south, west, north and east, with right-hand traffic, as in our world."""
TURN_ROUTE = {1: "left", 2: "straight", 3: "right"}
"""Route of a car from arm a to exit b, by ``(b - a) % 4``."""
DESTINATION = {"left": "o1", "straight": "o2", "right": "o3"}
"""highway-env ``destination`` of the ego (arm o0) for each of our routes."""
HW_LANE_WIDTH = float(AbstractLane.DEFAULT_WIDTH)
"""highway-env's lane width (``AbstractLane.DEFAULT_WIDTH``) [m]."""
CONFLICT_GAP = float(Vehicle.WIDTH)
"""Two centre lines closer than this are in conflict (one car width) [m]."""
CHEAP_OBSERVATION = {"type": "AttributesObservation", "attributes": ["time"]}
"""A highway-env observation that costs nothing (the Kinematics one builds pandas tables)."""
FAR_AWAY = -MAX_DISTANCE
"""Arc length of the stand-in opponent when no car is in conflict [m]."""
PASSED_MARGIN = float(Vehicle.LENGTH)
"""A car more than this past the conflict point no longer conflicts [m]."""
LEADER_RANGE = 60.0
"""Look-ahead for a car ahead on the ego's own route [m]."""


# --------------------------------------------------------------------------- #
# Scenario and environment
# --------------------------------------------------------------------------- #


def highway_scenario(**overrides: Any) -> ScenarioConfig:
    """Our scenario with highway-env's intersection dimensions (module docstring table).

    Args:
        **overrides: nested overrides applied last (as :func:`gtp_env.config.load_scenario`).

    Returns:
        The validated :class:`~gtp_env.config.ScenarioConfig`.
    """
    base = load_scenario("default")
    k = HW_LANE_WIDTH / base.road.lane_width
    v_max = 10.0
    boxes = {}
    for route, box in base.strategy_boxes.items():
        spec: dict[str, Any] = {
            key: [getattr(box, key).low * k, getattr(box, key).high * k]
            for key in ("x2", "y2", "x3", "y3")
        }
        spec["v_c"] = [0.0, v_max]
        spec["tau"] = [box.tau.low, box.tau.high]
        spec["nominal"] = [c * k for c in box.nominal]
        boxes[route] = spec
    vehicle = {"length": float(Vehicle.LENGTH), "width": float(Vehicle.WIDTH), "kappa_max": 1.0,
               "a_max": 3.0, "b_max": 5.0, "a_lat_max": 100.0}  # fmt: skip
    cfg = load_scenario(
        "default",
        name="highway",
        description="highway-env intersection dimensions (agents/highway.py)",
        road={"lane_width": HW_LANE_WIDTH, "R": 100.0},
        safety={"v_max": v_max},
        ego={"speed": [0.0, v_max], "distance": [30.0, 60.0], "vehicle": vehicle},
        opponent={"speed": [0.0, v_max], "distance": [30.0, 90.0], "vehicle": vehicle},
        strategy_boxes=boxes,
    )
    return cfg.replace(**overrides) if overrides else cfg


def make_highway_env(
    env_id: str = "intersection-v0",
    *,
    route: str | None = "left",
    cheap_observation: bool = True,
    config: dict[str, Any] | None = None,
    **make_kwargs: Any,
) -> gym.Env:
    """``gymnasium.make`` a highway-env intersection with the ego's route set.

    Args:
        env_id: ``"intersection-v0"`` (meta actions) or ``"intersection-v1"``
            (continuous), or another highway-env intersection id.
        route: the ego's route, ``"left"`` (highway-env's default ``o1``),
            ``"straight"`` or ``"right"``; None keeps a random destination.
        cheap_observation: replace the Kinematics observation (pandas, about
            3.5 ms per car and step) by :data:`CHEAP_OBSERVATION`; the policies
            here read the road, not the observation.
        config: further highway-env config entries.
        **make_kwargs: passed to ``gymnasium.make`` (e.g. ``render_mode``).
    """
    import highway_env  # noqa: F401  (registers the ids)

    cfg: dict[str, Any] = {"destination": None if route is None else DESTINATION[route]}
    if cheap_observation:
        cfg["observation"] = dict(CHEAP_OBSERVATION)
    cfg.update(config or {})
    if cheap_observation:
        # the attribute observation has no Box space: gymnasium's checker would warn
        make_kwargs.setdefault("disable_env_checker", True)
    return gym.make(env_id, config=cfg, **make_kwargs)


# --------------------------------------------------------------------------- #
# Geometry: routes and conflict points in both models
# --------------------------------------------------------------------------- #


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
    ) -> tuple[np.ndarray, np.ndarray]:
        """Arc lengths (K,) and centre-line points (K, 2) sampled every ``ds`` [m]."""
        s = np.arange(s_from, s_to, ds)
        return s, np.array([self.position_heading(float(v))[0] for v in s])


@dataclass(frozen=True)
class Conflict:
    """Where two routes first come within :data:`CONFLICT_GAP`, in both models.

    ``hw_*`` are arc lengths from each vehicle's highway-env stop line,
    ``model_*`` from its stop line in our model (0 at p1). A vehicle at
    highway-env arc length ``s`` is placed at ``s + shift_*`` in our model.
    """

    hw_ego: float
    hw_other: float
    model_ego: float
    model_other: float

    @property
    def shift_ego(self) -> float:
        """Ego shift from highway-env's arc length to ours [m]."""
        return self.model_ego - self.hw_ego

    @property
    def shift_other(self) -> float:
        """Other vehicle's shift from highway-env's arc length to ours [m]."""
        return self.model_other - self.hw_other


def _first_conflict(
    s_a: np.ndarray, p_a: np.ndarray, s_b: np.ndarray, p_b: np.ndarray, gap: float
) -> tuple[float, float] | None:
    """First point of polyline a within ``gap`` of polyline b, and b's nearest point there."""
    d = np.linalg.norm(p_a[:, None, :] - p_b[None, :, :], axis=2)
    close = np.flatnonzero(d.min(axis=1) < gap)
    if close.size == 0:
        return None
    i = int(close[0])
    return float(s_a[i]), float(s_b[int(np.argmin(d[i]))])


@functools.lru_cache(maxsize=64)
def _model_polyline(
    route: str, approach: str, nominal: tuple[float, ...], lane_width: float, R: float
) -> tuple[np.ndarray, np.ndarray]:
    wp = np.array(nominal, dtype=np.float64)[None, :]
    wp[0, 1] += R
    wp[0, 3] += R
    path = build_paths(route, wp, lane_width, R)
    s = np.arange(-30.0, float(path.curve_end[0]) + 30.0, 0.2)
    xc, yc, thc, _ = path.sample(s)
    x, y, _ = to_world(xc[0], yc[0], thc[0], approach, lane_width, R)
    return s, np.stack([x, y], axis=1)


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

    def _model_path(self, approach: str, route: str) -> tuple[np.ndarray, np.ndarray]:
        road = self.cfg.road
        nominal = tuple(self.cfg.strategy_boxes[route].nominal)
        return _model_polyline(route, approach, nominal, road.lane_width, road.R)

    def conflict(self, ego: RoutePath, other: RoutePath) -> Conflict | None:
        """Conflict point of two routes, None when they never come within one car width."""
        key = (ego.arm, ego.dest, other.arm, other.dest)
        if key not in self._conflicts:
            self._conflicts[key] = self._compute(ego, other)
        return self._conflicts[key]

    def _compute(self, ego: RoutePath, other: RoutePath) -> Conflict | None:
        if other.arm == ego.arm:
            return None
        hw = _first_conflict(*ego.polyline(-30.0, 45.0), *other.polyline(-30.0, 45.0), CONFLICT_GAP)
        if hw is None:
            return None
        approach = ARM_APPROACH[(other.arm - ego.arm) % 4]
        model = _first_conflict(
            *self._model_path("south", ego.route), *self._model_path(approach, other.route),
            CONFLICT_GAP,
        )  # fmt: skip
        if model is None:  # no conflict in our geometry: align the stop lines instead
            model = hw
        return Conflict(hw_ego=hw[0], hw_other=hw[1], model_ego=model[0], model_other=model[1])


# --------------------------------------------------------------------------- #
# Reading the highway-env scene
# --------------------------------------------------------------------------- #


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


@dataclass(frozen=True)
class Threat:
    """A car whose route conflicts with the ego's, and where both stand."""

    vehicle: Vehicle
    path: RoutePath
    conflict: Conflict
    s: float
    """Its arc length from its highway-env stop line [m]."""
    v: float
    """Its speed [m/s]."""
    time_to_conflict: float
    """Its predicted time to the conflict point at constant speed [s] (0 once there)."""
    approach: str
    """Our approach name of its arm, counted from the ego's arm (west, north, east)."""
    has_priority: bool = False
    """highway-env gives it the right of way over the ego (see :func:`has_right_of_way`)."""
    speed_limit: float = 10.0
    """Speed its IDM tracks: its lane's speed limit [m/s]."""


def has_right_of_way(
    ego: Vehicle, ego_path: RoutePath, car: Vehicle, car_path: RoutePath, conflict: Conflict
) -> bool:
    """Whether highway-env's rule makes the ego yield to ``car`` at their conflict point.

    :meth:`RegulatedRoad.respect_priorities <highway_env.road.regulation.RegulatedRoad.respect_priorities>`
    on the lanes where the two routes meet: the higher lane priority goes first
    (horizontal straight and right 3, horizontal left 2, vertical straight and
    right 1, vertical left 0); at equal priority the car behind yields. Only the
    environment's IDM cars ever yield (its regulation never stops the ego).
    """
    p_ego = ego_path.lanes[ego_path.lane_number(conflict.hw_ego)].priority
    p_car = car_path.lanes[car_path.lane_number(conflict.hw_other)].priority
    if p_car != p_ego:
        return p_car > p_ego
    return ego.front_distance_to(car) > car.front_distance_to(ego)


def find_threats(
    road: Any, ego: Vehicle, ego_path: RoutePath, geometry: HighwayGeometry, s_ego: float
) -> list[Threat]:
    """Cars whose route conflicts with the ego's, most threatening first.

    A car counts while neither it nor the ego is more than :data:`PASSED_MARGIN`
    past their conflict point; cars are ranked by their predicted time to the
    conflict point at constant speed (speed floored at 0.1 m/s).
    """
    out = []
    for veh in road.vehicles:
        if veh is ego:
            continue
        ad = vehicle_route(veh)
        if ad is None or ad[0] == ego_path.arm:
            continue
        path = geometry.route(*ad)
        c = geometry.conflict(ego_path, path)
        if c is None or s_ego > c.hw_ego + PASSED_MARGIN:
            continue
        s, _, _ = path.locate(veh.position, getattr(veh, "lane_index", None))
        if s > c.hw_other + PASSED_MARGIN:
            continue
        v = max(float(veh.speed), 0.0)
        ttc = max(c.hw_other - s, 0.0) / max(v, 0.1)
        limit = getattr(veh.lane, "speed_limit", None) or 10.0
        out.append(Threat(
            veh, path, c, s, v, ttc, ARM_APPROACH[(ad[0] - ego_path.arm) % 4],
            has_priority=has_right_of_way(ego, ego_path, veh, path, c), speed_limit=float(limit),
        ))  # fmt: skip
    out.sort(key=lambda t: (t.time_to_conflict, t.s))
    return out


def _committed(cfg: ScenarioConfig, route: str) -> tuple[float, float, float, float]:
    x2, y2, x3, y3 = cfg.strategy_boxes[route].nominal
    R = cfg.road.R
    return (x2, y2 + R, x3, y3 + R)


_PAIR_CONFIGS: dict[int, tuple[ScenarioConfig, dict[tuple, ScenarioConfig]]] = {}


def _pair_config(
    base: ScenarioConfig, ego_route: str, approach: str, route: str, fixed_speed: float | None
) -> ScenarioConfig:
    """``base`` with the ego's route and the opponent's approach and route set (cached).

    With ``fixed_speed`` [m/s] the opponent's route box is cut to that cruise
    speed and no wait: a car that does not negotiate.
    """
    entry = _PAIR_CONFIGS.get(id(base))
    if entry is None or entry[0] is not base:
        if len(_PAIR_CONFIGS) > 16:
            _PAIR_CONFIGS.clear()
        entry = _PAIR_CONFIGS[id(base)] = (base, {})  # holding base keeps its id unique
    fixed = None if fixed_speed is None else round(float(fixed_speed), 1)
    key = (ego_route, approach, route, fixed)
    if key not in entry[1]:
        over: dict[str, Any] = {
            "ego": {"route": ego_route},
            "opponent": {"approach": approach, "route": route},
        }
        if fixed is not None:
            if route == ego_route:
                raise ValueError(
                    "cannot fix the opponent's strategy box: both players drive the route "
                    f"{route!r} and share its box"
                )
            over["strategy_boxes"] = {route: {**base.to_dict()["strategy_boxes"][route],
                                              "v_c": fixed, "tau": 0.0}}  # fmt: skip
        entry[1][key] = base.replace(**over)
    return entry[1][key]


def threat_scene(
    cfg: ScenarioConfig,
    ego_route: str,
    s_ego: float,
    v_ego: float,
    threat: Threat | None,
    time_s: float = 0.0,
    right_of_way: bool = True,
) -> Scene:
    """Our :class:`~gtp_env.scene.Scene` of the ego against one threat (or nobody).

    Args:
        cfg: the base scenario (:func:`highway_scenario`).
        ego_route: the ego's route (left, straight, right).
        s_ego: the ego's highway-env arc length from its stop line [m].
        v_ego: the ego's speed [m/s].
        threat: the car it plays against; None gives a stand-in at rest
            :data:`FAR_AWAY` metres before the north stop line.
        time_s: highway-env's episode time [s].
        right_of_way: a threat with the right of way (``threat.has_priority``)
            does not negotiate: its strategy box is cut to cruising at its lane's
            speed limit without a wait, so the game reduces to the ego's best
            response to it **[choice]**. Not possible when it drives the ego's
            route (both share that route's box): it then stays a full player.
    """
    v_max = cfg.safety.v_max
    if threat is None:
        pair = _pair_config(cfg, ego_route, "north", "straight", None)
        s_e, s_o, v_o = s_ego, FAR_AWAY, 0.0
    else:
        fixed = None
        if right_of_way and threat.has_priority and threat.path.route != ego_route:
            fixed = min(threat.speed_limit, v_max)
        pair = _pair_config(cfg, ego_route, threat.approach, threat.path.route, fixed)
        s_e = s_ego + threat.conflict.shift_ego
        s_o = threat.s + threat.conflict.shift_other
        v_o = threat.v
    clip = functools.partial(np.clip, a_min=0.0, a_max=v_max)
    lo = -(MAX_DISTANCE + 40.0)
    ego = VehicleState(max(s_e, lo), float(clip(v_ego)), _committed(pair, pair.ego.route))
    opp = VehicleState(max(s_o, lo), float(clip(v_o)), _committed(pair, pair.opponent.route))
    return Scene(config=pair, ego=ego, opponent=opp, time=float(time_s))


def _view(scene: Scene, agent: str) -> VehicleView:
    """Pose of a vehicle of the scene on its (committed) path, for the observation."""
    cfg = scene.config
    st = scene.vehicle(agent)
    player = cfg.player(agent)
    road = cfg.road
    wp = np.asarray(st.waypoints, dtype=np.float64)[None, :]
    path = build_paths(player.route, wp, road.lane_width, road.R)
    xc, yc, thc, _ = (a[0, 0] for a in path.sample(np.array([st.s])))
    x, y, th = to_world(xc, yc, thc, player.approach, road.lane_width, road.R)
    corners = box_corners(xc, yc, thc, player.vehicle.length, player.vehicle.width)
    dist = zone_distance(corners, road.lane_width, road.R)
    if dist > 0 and st.s > 0:
        dist = -dist
    return VehicleView(xc=float(xc), yc=float(yc), thetac=float(thc), x=float(x), y=float(y),
                       theta=float(th), v=st.v, s=st.s, length=player.vehicle.length,
                       committed=True, zone_distance=dist)  # fmt: skip


def scene_observation(scene: Scene) -> np.ndarray:
    """The ego's observation (16,) of :mod:`gtp_env.envs.observation` in ``scene``."""
    return build_observation(
        _view(scene, "ego"), _view(scene, "opponent"), scene.config, scene.time
    )


# --------------------------------------------------------------------------- #
# Acting in highway-env
# --------------------------------------------------------------------------- #


def _idm_class(env: Any) -> type[IDMVehicle]:
    """The IDM class the environment's cars use, with the parameters it set on it."""
    return hw_utils.class_from_path(env.config["other_vehicles_type"])


def decision_period(env: Any) -> float:
    """Time an action is held, ``1 / policy_frequency`` [s]."""
    return 1.0 / float(env.config["policy_frequency"])


class Actuator:
    """Turns a planned speed profile into highway-env's action for the ego.

    - :class:`~highway_env.envs.common.action.DiscreteMetaAction`: each meta
      action sets a target speed (``SLOWER``: one level below the current
      speed, ``IDLE``: keep the target, ``FASTER``: one level above), tracked
      with ``dv/dt = (target - v) / TAU_ACC``; the one whose response is
      closest (least squares) to the plan over the window wins, ties to the
      slower one.
    - :class:`~highway_env.envs.common.action.ContinuousAction`: the
      acceleration ``(v_plan(window) - v) / window``, normalized into the
      action's range; with lateral control the steering comes from
      :meth:`steering` (the constant steering that best follows the route's
      centre line over the held period, found by simulating the ego's own
      model).
    """

    def __init__(self, n_steering: int = 13, refine: int = 7) -> None:
        self.n_steering = n_steering
        self.refine = refine

    # -- longitudinal ---------------------------------------------------------------

    @staticmethod
    def meta_targets(env: Any) -> dict[int, float]:
        """Target speed [m/s] each longitudinal meta action would set, by action index."""
        at = env.action_type
        ego = env.vehicle
        speeds = np.asarray(getattr(ego, "target_speeds", at.target_speeds), dtype=np.float64)
        i = int(ego.speed_to_index(ego.speed))
        out = {}
        for name, idx in at.actions_indexes.items():
            if name == "SLOWER":
                out[idx] = float(speeds[max(i - 1, 0)])
            elif name == "FASTER":
                out[idx] = float(speeds[min(i + 1, speeds.size - 1)])
            elif name == "IDLE":
                out[idx] = float(ego.target_speed)
        return out

    def meta_action(self, env: Any, t: np.ndarray, v_plan: np.ndarray) -> int:
        """The meta action whose speed response best tracks ``v_plan`` (at times ``t``)."""
        v0 = float(env.vehicle.speed)
        decay = np.exp(-np.asarray(t) / ControlledVehicle.TAU_ACC)
        order = ("SLOWER", "IDLE", "FASTER")
        targets = self.meta_targets(env)
        idx = env.action_type.actions_indexes
        best = None
        for name in order:
            if name not in idx or idx[name] not in targets:
                continue
            target = targets[idx[name]]
            err = float(np.sum((target + (v0 - target) * decay - v_plan) ** 2))
            if best is None or err < best[0] - 1e-9:
                best = (err, idx[name])
        return int(best[1])

    @staticmethod
    def normalized_acceleration(env: Any, accel: float) -> float:
        """An acceleration [m/s^2] as the continuous action's value in [-1, 1]."""
        lo, hi = env.action_type.acceleration_range
        return float(np.clip(hw_utils.lmap(accel, [lo, hi], [-1.0, 1.0]), -1.0, 1.0))

    # -- lateral ----------------------------------------------------------------------

    def steering(self, env: Any, path: RoutePath, accel: float) -> float:
        """Constant steering [rad] that best follows ``path`` over the held period."""
        at = env.action_type
        ego = env.vehicle
        lo, hi = at.steering_range
        dt = 1.0 / float(env.config["simulation_frequency"])
        n = max(int(round(decision_period(env) / dt)), 1)
        look = max(float(ego.speed), 3.0) * decision_period(env)

        def cost(delta: float) -> float:
            sim = type(ego)(None, ego.position.copy(), ego.heading, ego.speed)
            for attr in ("lateral_speed", "yaw_rate"):
                if hasattr(ego, attr):
                    setattr(sim, attr, getattr(ego, attr))
            sim.act({"acceleration": accel, "steering": delta})
            total = 0.0
            for _ in range(n):
                sim.step(dt)
                s, lat, _ = path.locate(sim.position)
                total += lat * lat
            _, heading = path.position_heading(s)
            err = hw_utils.wrap_to_pi(sim.heading - heading)
            return total / n + lat * lat + (look * math.sin(err)) ** 2

        grid = np.linspace(lo, hi, self.n_steering)
        costs = [cost(float(d)) for d in grid]
        k = int(np.argmin(costs))
        step = (hi - lo) / (self.n_steering - 1)
        fine = np.linspace(max(lo, grid[k] - step), min(hi, grid[k] + step), self.refine)
        fine_costs = [cost(float(d)) for d in fine]
        j = int(np.argmin(fine_costs))
        return float(fine[j]) if fine_costs[j] < costs[k] else float(grid[k])

    # -- whole action -----------------------------------------------------------------

    def action(
        self,
        env: Any,
        path: RoutePath,
        *,
        profile: tuple[np.ndarray, np.ndarray] | None = None,
        meta: str | None = None,
        accel: float | None = None,
    ) -> Any:
        """highway-env's action for a speed profile ``(t, v)``, a meta action name or an acceleration.

        Exactly one of ``profile``, ``meta`` and ``accel`` is given. ``meta`` on
        a continuous env means: IDLE = zero acceleration.
        """
        at = env.action_type
        v0 = float(env.vehicle.speed)
        if isinstance(at, DiscreteMetaAction):
            if meta is not None:
                return int(at.actions_indexes[meta])
            if accel is not None:
                t = _window_grid(env)
                profile = (t, np.maximum(v0 + accel * t, 0.0))
            return self.meta_action(env, *profile)
        if not isinstance(at, ContinuousAction):
            raise TypeError(
                f"unsupported highway-env action type {type(at).__name__}; "
                "expected DiscreteMetaAction or ContinuousAction"
            )
        if profile is not None:
            t, v = profile
            accel = (float(v[-1]) - v0) / max(float(t[-1]), 1e-6)
        elif accel is None:
            accel = 0.0
        out = []
        if at.longitudinal:
            out.append(self.normalized_acceleration(env, accel))
        if at.lateral:
            lo, hi = at.steering_range
            out.append(float(hw_utils.lmap(self.steering(env, path, accel), [lo, hi], [-1.0, 1.0])))
        return np.asarray(out, dtype=np.float32)


def _window_grid(env: Any, window: float | None = None, dt: float = 0.05) -> np.ndarray:
    """Time grid of the tracking window [s] (default: the held period, clipped to [0.5, 1] s)."""
    w = float(np.clip(decision_period(env), 0.5, 1.0)) if window is None else float(window)
    return np.arange(int(round(w / dt)) + 1) * dt


class _EgoRoute:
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


def leader_acceleration(env: Any, path: RoutePath, s_ego: float) -> float | None:
    """highway-env's IDM acceleration [m/s^2] behind the nearest car ahead on the ego's route.

    A car counts when its centre lies within 1.5 m of the route's centre line,
    its heading within 60 degrees of the route's, and at most
    :data:`LEADER_RANGE` ahead. None when there is none.
    """
    ego = env.vehicle
    best = None
    for veh in env.road.vehicles:
        if veh is ego:
            continue
        s, lat, _ = path.locate(veh.position)
        gap = s - s_ego
        if not 0.0 < gap <= LEADER_RANGE or abs(lat) > 1.5:
            continue
        _, heading = path.position_heading(s)
        if abs(hw_utils.wrap_to_pi(veh.heading - heading)) > math.radians(60):
            continue
        if best is None or gap < best[0]:
            best = (gap, veh)
    if best is None:
        return None
    gap, lead = best
    idm = _idm_class(env)
    v = max(float(ego.speed), 0.0)
    v0 = float(path.lanes[0].speed_limit or 10.0)
    dv = v - float(lead.speed)
    ab = -idm.COMFORT_ACC_MAX * idm.COMFORT_ACC_MIN
    d_star = idm.DISTANCE_WANTED + v * idm.TIME_WANTED + v * dv / (2.0 * math.sqrt(ab))
    acc = idm.COMFORT_ACC_MAX * (1.0 - (v / v0) ** idm.DELTA - (d_star / max(gap, 1e-2)) ** 2)
    return float(np.clip(acc, -idm.ACC_MAX, idm.ACC_MAX))


# --------------------------------------------------------------------------- #
# The GTP-UDrive adapter
# --------------------------------------------------------------------------- #


def default_gtp_agent() -> Any:
    """A fresh :class:`agents.GTPAgent` (fast mode)."""
    from agents.gtp_agent import GTPAgent

    return GTPAgent()


@dataclass
class Decision:
    """What the adapter saw and decided at one highway-env decision."""

    time: float
    """highway-env episode time [s]."""
    s_ego: float
    """The ego's arc length from its highway-env stop line [m]."""
    v_ego: float
    """The ego's speed [m/s]."""
    threats: list[Threat]
    """The cars played against (most threatening first; empty: nobody)."""
    scenes: list[Scene]
    """Our scene of each game."""
    strategies: list[np.ndarray]
    """The agent's strategy (6,) in each game."""
    t: np.ndarray
    """Time grid of the planned speed [s]."""
    v_plan: np.ndarray
    """The planned speed the action tracks (slowest of the games, IDM-capped) [m/s]."""
    leader_accel: float | None
    """IDM acceleration behind a car ahead, when one caps the plan [m/s^2]."""
    action: Any
    """The highway-env action sent."""
    wall_time: float
    """Wall time of the whole decision [s]."""
    agent_time: float
    """Wall time spent in the agents' ``act`` [s]."""


class HighwayAdapter:
    """Lets an agent of the shared interface drive highway-env's intersection ego.

    Args:
        agent: the agent (``reset(seed)``, ``act(observation, info)``), e.g.
            :class:`agents.GTPAgent`; it receives ``info = {"agent": "ego",
            "state": Scene}`` and the 16-entry observation of our environment
            for that scene, and returns its normalized strategy. Default: a
            fast-mode :class:`agents.GTPAgent`. One copy (``copy.deepcopy``) is
            kept per threat car, so each game is warm-started from its own
            previous equilibrium.
        scenario: our scenario (default :func:`highway_scenario`).
        route: the ego's route (``"left"``, ``"straight"``, ``"right"``); None:
            the route highway-env planned for the ego (or its ``destination``).
        n_threats: games solved per decision (one per car, most threatening first).
        window: tracking window of the planned speed [s] (None: the held period,
            clipped to [0.5, 1] s).
        follow_leader: cap the plan with highway-env's IDM behind a car ahead.
        right_of_way: a threat with highway-env's right of way keeps its speed
            limit in the game instead of negotiating (see :func:`threat_scene`);
            False plays the paper's symmetric game with every car.
        actuator: the :class:`Actuator` (default settings if None).

    Attributes:
        last: the last :class:`Decision`.
        decisions: every decision of the current episode.
    """

    def __init__(
        self,
        agent: Any | None = None,
        scenario: ScenarioConfig | None = None,
        route: str | None = None,
        n_threats: int = 2,
        window: float | None = None,
        follow_leader: bool = True,
        right_of_way: bool = True,
        actuator: Actuator | None = None,
    ) -> None:
        if n_threats < 1:
            raise ValueError(f"n_threats must be at least 1, got {n_threats}")
        if route is not None and route not in DESTINATION:
            raise ValueError(f"route must be one of {tuple(DESTINATION)} or None, got {route!r}")
        self.prototype = agent if agent is not None else default_gtp_agent()
        self.cfg = scenario if scenario is not None else highway_scenario()
        self.n_threats = int(n_threats)
        self.window = window
        self.follow_leader = follow_leader
        self.right_of_way = right_of_way
        self.actuator = actuator or Actuator()
        self._route = _EgoRoute(route)
        self._agents: dict[int, Any] = {}
        self._seed: int | None = None
        self.last: Decision | None = None
        self.decisions: list[Decision] = []

    def reset(self, seed: int | None = None) -> None:
        """Start an episode: forget the games and the ego's route."""
        self._seed = seed
        self._agents = {}
        self._route = _EgoRoute(self._route.route)
        self.last = None
        self.decisions = []

    def _agent_for(self, key: int) -> Any:
        if key not in self._agents:
            agent = copy.deepcopy(self.prototype)
            agent.reset(seed=self._seed)
            self._agents[key] = agent
        return self._agents[key]

    def plan(self, scene: Scene, key: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The agent's strategy (6,) in ``scene`` and its planned speed on ``t`` [m/s]."""
        agent = self._agent_for(key)
        action = agent.act(scene_observation(scene), {"agent": "ego", "state": scene})
        low, high = agent_bounds(scene.config, "ego")
        strategy = action_to_strategy(
            np.clip(np.asarray(action, dtype=np.float64), -1, 1), low, high
        )
        dt = scene.config.time.dt
        n = int(math.ceil(float(t[-1]) / dt - 1e-9))
        traj = rollout_agent(scene, "ego", strategy[None, :], n_steps=max(n, 1))
        return strategy, np.interp(t, traj.t, traj.v[0])

    def act(self, env: gym.Env) -> Any:
        """Decide the ego's highway-env action now (see the module docstring)."""
        t0 = time.perf_counter()
        u = env.unwrapped
        ego = u.vehicle
        path, s_ego, _, _ = self._route.update(u, self.cfg)
        t = _window_grid(u, self.window, self.cfg.time.dt)
        threats = find_threats(u.road, ego, path, self._route.geometry, s_ego)[: self.n_threats]
        games: list[tuple[int, Threat | None]] = [(id(th.vehicle), th) for th in threats] or [
            (0, None)
        ]
        live = {k for k, _ in games}
        self._agents = {k: a for k, a in self._agents.items() if k in live}
        scenes, strategies, plans = [], [], []
        t_agent = 0.0
        for key, threat in games:
            scene = threat_scene(
                self.cfg, path.route, s_ego, float(ego.speed), threat, float(u.time)
            )
            ta = time.perf_counter()
            strategy, v = self.plan(scene, key, t)
            t_agent += time.perf_counter() - ta
            scenes.append(scene)
            strategies.append(strategy)
            plans.append(v)
        # the most cautious plan: the lowest mean planned speed over the window
        v_plan = plans[int(np.argmin([p.mean() for p in plans]))].copy()
        lead = leader_acceleration(u, path, s_ego) if self.follow_leader else None
        if lead is not None:
            v_plan = np.minimum(v_plan, np.maximum(float(ego.speed) + lead * t, 0.0))
        action = self.actuator.action(u, path, profile=(t, v_plan))
        self.last = Decision(
            time=float(u.time), s_ego=s_ego, v_ego=float(ego.speed), threats=threats,
            scenes=scenes, strategies=strategies, t=t, v_plan=v_plan, leader_accel=lead,
            action=action, wall_time=time.perf_counter() - t0, agent_time=t_agent,
        )  # fmt: skip
        self.decisions.append(self.last)
        return action


# --------------------------------------------------------------------------- #
# Reference policies
# --------------------------------------------------------------------------- #


class IDMPolicy:
    """highway-env's own rule-based driver at the wheel of the ego.

    At each decision an :class:`~highway_env.vehicle.behavior.IDMVehicle` is put
    at the ego's state (same class and parameters as the environment's other
    cars, route = the ego's route) and decides as those cars do: it yields
    (target speed 0) when :class:`~highway_env.road.regulation.RegulatedRoad`
    finds a possible conflict with a car of higher priority (or, at equal
    priority, when it is the one behind), and otherwise drives IDM towards the
    lane's speed limit behind the car in front. Its acceleration is held over
    the decision period and turned into the action by the :class:`Actuator`.

    Args:
        route: the ego's route (None: highway-env's).
        actuator: the :class:`Actuator`.
    """

    def __init__(self, route: str | None = None, actuator: Actuator | None = None) -> None:
        self._route_name = route
        self._route = _EgoRoute(route)
        self.actuator = actuator or Actuator()
        self.cfg = highway_scenario()
        self.last_yielding = False

    def reset(self, seed: int | None = None) -> None:
        """Start an episode (the policy is deterministic)."""
        self._route = _EgoRoute(self._route_name)

    def acceleration(self, env: Any) -> float:
        """The IDM ego's acceleration [m/s^2] now."""
        ego = env.vehicle
        path, _, _, k = self._route.update(env, self.cfg)
        lane_index = path.lane_indices[k]
        lane = env.road.network.get_lane(lane_index)
        idm = _idm_class(env)
        shadow = idm(env.road, ego.position.copy(), heading=ego.heading, speed=ego.speed,
                     target_lane_index=lane_index, target_speed=lane.speed_limit,
                     route=list(path.lane_indices[k:]))  # fmt: skip
        shadow.lane_index, shadow.lane = lane_index, lane
        self.last_yielding = any(
            RegulatedRoad.is_conflict_possible(shadow, other)
            and RegulatedRoad.respect_priorities(shadow, other) is shadow
            for other in env.road.vehicles
            if other is not ego
        )
        if self.last_yielding:
            shadow.target_speed = 0.0
        front, _ = env.road.neighbour_vehicles(ego, lane_index)
        acc = shadow.acceleration(ego_vehicle=shadow, front_vehicle=front)
        return float(np.clip(acc, -idm.ACC_MAX, idm.ACC_MAX))

    def act(self, env: gym.Env) -> Any:
        u = env.unwrapped
        path, _, _, _ = self._route.update(u, self.cfg)
        return self.actuator.action(u, path, accel=self.acceleration(u))


class ConstantSpeedPolicy:
    """Keeps its speed: the ``IDLE`` meta action, or zero acceleration (route-following steering)."""

    def __init__(self, route: str | None = None, actuator: Actuator | None = None) -> None:
        self._route_name = route
        self._route = _EgoRoute(route)
        self.actuator = actuator or Actuator()
        self.cfg = highway_scenario()

    def reset(self, seed: int | None = None) -> None:
        """Start an episode (the policy is deterministic)."""
        self._route = _EgoRoute(self._route_name)

    def act(self, env: gym.Env) -> Any:
        u = env.unwrapped
        path, _, _, _ = self._route.update(u, self.cfg)
        return self.actuator.action(u, path, meta="IDLE")


class RandomPolicy:
    """A uniformly random longitudinal command: a random meta action, or a random
    acceleration in the action's range (with route-following steering on ``-v1``).

    Seeded by ``reset(seed)``.
    """

    def __init__(self, route: str | None = None, actuator: Actuator | None = None) -> None:
        self._route_name = route
        self._route = _EgoRoute(route)
        self.actuator = actuator or Actuator()
        self.cfg = highway_scenario()
        self.rng = np.random.default_rng()

    def reset(self, seed: int | None = None) -> None:
        """Start an episode and reseed."""
        self._route = _EgoRoute(self._route_name)
        self.rng = np.random.default_rng(seed)

    def act(self, env: gym.Env) -> Any:
        u = env.unwrapped
        path, _, _, _ = self._route.update(u, self.cfg)
        at = u.action_type
        if isinstance(at, DiscreteMetaAction):
            return int(self.rng.integers(at.space().n))
        lo, hi = at.acceleration_range
        return self.actuator.action(u, path, accel=float(self.rng.uniform(lo, hi)))


POLICIES: dict[str, Callable[..., Any]] = {
    "gtp": HighwayAdapter,
    "idm": IDMPolicy,
    "constant": ConstantSpeedPolicy,
    "random": RandomPolicy,
}
"""Policy factories by name (each takes ``route=`` and gives ``reset`` / ``act(env)``)."""


def make_policy(name: str, route: str | None = None, **kwargs: Any) -> Any:
    """A policy of :data:`POLICIES` by name."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; expected one of {sorted(POLICIES)}")
    return POLICIES[name](route=route, **kwargs)
