"""Drive the ego of highway-env's ``intersection-v0`` / ``-v1`` with a GTP-UDrive agent.

highway-env's intersection task (``highway_env/envs/intersection_env.py``) puts
the ego on the south arm of a four-way crossing, with a random stream of
IDM-driven cars on all arms. :class:`HighwayAdapter` lets any agent with the
shared interface (:mod:`agents.base`; by default :class:`agents.GTPAgent`)
drive that ego. At every highway-env decision (1 Hz by default) it

1. reads the road (``env.unwrapped.road.vehicles``, the ego
   ``controlled_vehicles[0]``) and each car's route (arm and destination);
2. lists the cars whose route crosses or merges into the ego's route
   (:func:`find_threats`), ranked by their predicted time to the conflict,
   and whether highway-env gives them the right of way
   (:func:`has_right_of_way`);
3. builds one of *our* two-player :class:`~gtp_env.model.scene.Scene` per leading
   threat (``n_threats`` of them; :func:`threat_scene`): the ego as our
   ``"ego"`` (south arm), the threat as our ``"opponent"`` on its arm and
   route, arc lengths shifted so both models agree on each vehicle's distance
   to the conflict (:class:`Conflict`);
4. asks the agent for its strategy in each game, rolls it out
   (:func:`gtp_env.model.scene.rollout_agent`) and checks every plan against every
   threat in highway-env's own geometry (the *shield*, below), then drives
   the safe plan with the best worst-case payoff;
5. turns the planned speed of the next 0.5-1 s into highway-env's action
   (:class:`Actuator`): the meta action ``SLOWER``/``IDLE``/``FASTER`` whose
   speed response tracks it best (``-v0``), or the acceleration that reaches
   it at the end of the window (``-v1``, steering by a route-following
   controller). A car ahead on the ego's route caps the plan with
   highway-env's own IDM.

What is mapped
--------------
=========================  ==========================================================
highway-env                our model (:func:`highway_scenario`)
=========================  ==========================================================
lane width 4 m             ``road.lane_width = 4`` (strategy boxes scaled by 4/3.5)
access lanes 100 m         ``road.R = 100`` (frame origin 100 m before the stop line)
speed limit 10 m/s         ``safety.v_max = 10``, cruise-speed boxes ``[0, 10]``
cars 5 m x 2 m             ``vehicle.length = 5``, ``vehicle.width = 2``
arms o0..o3 (S, W, N, E)   ego ``south``; the threat's arm -> ``west``/``north``/``east``
destination o(a+1/2/3)     route ``left`` / ``straight`` / ``right``
position on its lanes      arc length ``s`` from the stop line, shifted per pair
                           (:class:`Conflict`)
speed                      speed, clipped into ``[0, v_max]``
right of way (priorities)  a threat with priority over the ego gets a one-point
                           strategy box: cruise at its speed limit, no wait
=========================  ==========================================================

What is approximated **[choice]**
---------------------------------
- Geometry. highway-env's stop lines are 11 m from the centre and its turns
  are circular arcs (left radius 13 m, right 9 m); ours are clothoids in a
  box of half-width ``l`` = 4 m. Each vehicle is placed so that its distance
  to where its body enters the other's lane strip is the same in both models;
  the stretch it then spends in that strip is shorter in our compact box
  (7.8 m instead of 10.2 m for the left turn against the oncoming car), which
  the other car's length makes up for (:attr:`Conflict.extra_length`). "Stop
  at the line" (``tau > 0``) stops the ego at a pair-dependent point of
  highway-env's road (about 2 m past its stop line against the oncoming car).
- Waypoints. highway-env's cars follow their lanes, so both vehicles'
  waypoints are committed to the route's nominal ones: the game is played over
  the speed plan ``(v_c, tau)`` only.
- Turning speed. highway-env has no lateral-comfort limit (its cars take every
  turn at up to 10 m/s) and our clothoids are tighter than its arcs: the cap
  is lifted (``a_lat_max = 100`` m/s^2) and ``kappa_max = 1`` 1/m (our right
  turn peaks at 0.86 1/m).
- Limits. ``a_max = 3`` m/s^2, ``b_max = 5`` m/s^2 (the continuous action's
  range is +-5 m/s^2; the meta actions track a target speed with a 0.6 s time
  constant).
- The other drivers. Our game assumes a rational opponent; highway-env's cars
  follow IDM and stop only when its priority rule makes them yield. A car with
  the right of way therefore does not negotiate in the game (``right_of_way=True``,
  default). On ``intersection-v0``'s default task (left turn from the minor
  road) every conflicting car has the right of way, so each game reduces to
  the ego's best response; ``right_of_way=False`` plays the paper's symmetric
  game with every car.
- Two players. The game has two; with several threats the ego solves one
  game per leading threat and the shield checks all of them.
- Shield. A gap in our geometry does not guarantee one in highway-env's, so
  each plan is checked there: the ego's occupancy of each threat's strip must
  be ``margin`` seconds (0.5 s) apart from the threat's occupancy of the
  ego's strip. When no plan of the agent passes, the adapter yields (brake to
  rest before a strip, wait, go) or goes at ``v_max``, whichever passes.

Interface: every policy here (:class:`HighwayAdapter`, :class:`IDMPolicy`,
:class:`ConstantSpeedPolicy`, :class:`RandomPolicy`) has ``reset(seed=None)``
and ``act(env) -> action``, where ``env`` is the (wrapped) highway-env
environment and ``action`` what its ``step`` takes::

    from agents.highway import HighwayAdapter, make_highway_env

    env = make_highway_env("intersection-v0")
    policy = HighwayAdapter()            # or HighwayAdapter(agent=any_shared_interface_agent)
    obs, info = env.reset(seed=0)
    policy.reset(seed=0)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.act(env))
        done = terminated or truncated
"""

from __future__ import annotations

import copy
import functools
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import field as dataclass_field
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
from gtp_env.geometry import box_corners
from gtp_env.geometry.frames import to_world
from gtp_env.model.paths import build_paths
from gtp_env.model.rollout import rollout_strategies
from gtp_env.model.scene import Scene, VehicleState, evaluate, rollout_agent
from gtp_env.model.strategy import action_to_strategy, agent_bounds

__all__ = [
    "ARM_APPROACH",
    "DESTINATION",
    "POLICIES",
    "Actuator",
    "Candidate",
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
    "has_right_of_way",
    "highway_scenario",
    "leader_acceleration",
    "make_highway_env",
    "make_policy",
    "scene_observation",
    "threat_scene",
    "vehicle_route",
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
"""Width of a vehicle's lane strip (one car width, centred on its centre line) [m]."""
CHEAP_OBSERVATION = {"type": "AttributesObservation", "attributes": ["time"]}
"""A highway-env observation that costs nothing (the Kinematics one builds pandas tables)."""
FAR_AWAY = -MAX_DISTANCE
"""Arc length of the stand-in opponent when no car is in conflict [m]."""
PASSED_MARGIN = 0.5
"""A car more than this past where it clears the other's lane strip no longer conflicts [m]."""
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
    cfg: dict[str, Any] = {"destination": None if route is None else DESTINATION[route]}
    if cheap_observation:
        cfg["observation"] = dict(CHEAP_OBSERVATION)
    cfg.update(config or {})
    if cheap_observation:
        # the attribute observation has no Box space: gymnasium's checker would warn
        make_kwargs.setdefault("disable_env_checker", True)
    with warnings.catch_warnings():
        # gymnasium flags intersection-v0/-v1 as superseded by -v2; they are asked for by name
        warnings.filterwarnings("ignore", message=".*is out of date.*")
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

    Mapping **[choice]**: the ego is placed at ``s + shift_ego``, so both models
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
    wp[0, 1] += R
    wp[0, 3] += R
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
        """Conflict of two routes (:class:`Conflict`), None when neither body enters the other's strip."""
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
        return Conflict(hw_ego=hw_e[0], hw_other=hw_o[0], model_ego=m_e[0], model_other=m_o[0],
                        hw_ego_clear=hw_e[1], hw_other_clear=hw_o[1], model_ego_clear=m_e[1],
                        model_other_clear=m_o[1])  # fmt: skip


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
    """Its predicted time to enter the ego's strip at constant speed [s] (0 once in it)."""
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
    """Cars whose route conflicts with the ego's (:class:`Conflict`), most threatening first.

    Cars from the ego's own arm are left out (the car ahead is followed, see
    :func:`leader_acceleration`). A car counts until it or the ego is more
    than :data:`PASSED_MARGIN` past clearing the other's lane strip; cars are
    ranked by their predicted time to enter the ego's strip at constant speed
    (speed floored at 0.1 m/s).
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
        if c is None or s_ego > c.hw_ego_clear + PASSED_MARGIN:
            continue
        s, _, _ = path.locate(veh.position, getattr(veh, "lane_index", None))
        if s > c.hw_other_clear + PASSED_MARGIN:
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
    base: ScenarioConfig,
    ego_route: str,
    approach: str,
    route: str,
    fixed_speed: float | None,
    extra_length: float = 0.0,
) -> ScenarioConfig:
    """``base`` with the ego's route and the opponent's approach and route set (cached).

    With ``fixed_speed`` [m/s] the opponent's route box is cut to that cruise
    speed and no wait: a car that does not negotiate. ``extra_length`` [m] is
    added to the opponent's body.
    """
    entry = _PAIR_CONFIGS.get(id(base))
    if entry is None or entry[0] is not base:
        if len(_PAIR_CONFIGS) > 16:
            _PAIR_CONFIGS.clear()
        entry = _PAIR_CONFIGS[id(base)] = (base, {})  # holding base keeps its id unique
    fixed = None if fixed_speed is None else round(float(fixed_speed), 1)
    extra = round(float(extra_length), 1)
    key = (ego_route, approach, route, fixed, extra)
    if key not in entry[1]:
        over: dict[str, Any] = {
            "ego": {"route": ego_route},
            "opponent": {"approach": approach, "route": route},
        }
        if extra > 0:
            over["opponent"]["vehicle"] = {"length": base.opponent.vehicle.length + extra}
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
    """Our :class:`~gtp_env.model.scene.Scene` of the ego against one threat (or nobody).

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
        pair = _pair_config(
            cfg, ego_route, threat.approach, threat.path.route, fixed,
            threat.conflict.extra_length,
        )  # fmt: skip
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

    Args:
        n_steering, refine: steering values tried by :meth:`steering` (coarse grid,
            then a finer one around the best).

    - :class:`~highway_env.envs.common.action.DiscreteMetaAction`: each meta
      action sets a target speed (``SLOWER``: one level below the current
      speed, ``IDLE``: keep the target, ``FASTER``: one level above), tracked
      with ``dv/dt = (target - v) / TAU_ACC``; the one whose response is
      closest (least squares) to the plan over the window wins, ties to the
      slower one (:meth:`meta_action`; the adapter may restrict the choice to
      the actions its shield accepts).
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

    @staticmethod
    def meta_responses(env: Any, t: np.ndarray) -> dict[int, np.ndarray]:
        """Speed response [m/s] on ``t`` of each longitudinal meta action, by action index.

        ``v(t) = T + (v0 - T) exp(-t / TAU_ACC)``, highway-env's speed controller
        towards the target ``T`` the action sets.
        """
        v0 = float(env.vehicle.speed)
        decay = np.exp(-np.asarray(t, dtype=np.float64) / ControlledVehicle.TAU_ACC)
        return {i: T + (v0 - T) * decay for i, T in Actuator.meta_targets(env).items()}

    def meta_action(
        self, env: Any, t: np.ndarray, v_plan: np.ndarray, allowed: set[int] | None = None
    ) -> int:
        """The meta action whose speed response best tracks ``v_plan`` (least squares on ``t``).

        Ties go to the slower action; ``allowed`` restricts the choice (when empty
        or None, every action may be chosen).
        """
        rows = []
        order = {"SLOWER": 0, "IDLE": 1, "FASTER": 2}
        names = {i: n for n, i in env.action_type.actions_indexes.items()}
        for i, v in self.meta_responses(env, t).items():
            if allowed and i not in allowed:
                continue
            rows.append((round(float(np.sum((v - v_plan) ** 2)), 9), order.get(names[i], 3), i))
        return int(min(rows)[2])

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
        allowed: set[int] | None = None,
    ) -> Any:
        """highway-env's action for a speed profile ``(t, v)``, a meta action name or an acceleration.

        Exactly one of ``profile``, ``meta`` and ``accel`` is given. ``meta`` on
        a continuous env means: IDLE = zero acceleration. ``allowed``: the meta
        actions that may track ``profile`` (see :meth:`meta_action`).
        """
        at = env.action_type
        v0 = float(env.vehicle.speed)
        if isinstance(at, DiscreteMetaAction):
            if meta is not None:
                return int(at.actions_indexes[meta])
            if accel is not None:
                t = _window_grid(env)
                profile = (t, np.maximum(v0 + accel * t, 0.0))
            return self.meta_action(env, *profile, allowed=allowed)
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


def _integral(v: np.ndarray, t: np.ndarray) -> float:
    """Trapezoidal integral of ``v`` over ``t`` (distance [m] from speeds [m/s])."""
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))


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


@functools.lru_cache(maxsize=32)
def _route_samples(path: RoutePath) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The route's centre line every 0.5 m: ``s`` (K,), points (K, 2), headings (K,)."""
    return path.polyline(-path.lanes[0].length, path.offsets[2] + path.lanes[2].length, 0.5)


def _blocking_distance(path: RoutePath, s_ego: float, veh: Vehicle) -> float | None:
    """Centre-to-centre distance [m] along the route at which the ego's body would touch ``veh``.

    The ego's box (inflated by 0.25 m) is swept along the route over
    :data:`LEADER_RANGE` ahead; the first position at which a corner of the
    other car's current box lies inside it counts, plus one car length (the
    distance IDM measures between centres). None when the car is not in the way.
    """
    s, pts, heads = _route_samples(path)
    ahead = (s > s_ego) & (s <= s_ego + LEADER_RANGE)
    if not ahead.any():
        return None
    corners = box_corners(veh.position[0], veh.position[1], veh.heading, veh.LENGTH, veh.WIDTH)
    d = corners[None, :, :] - pts[ahead][:, None, :]
    c, sn = np.cos(heads[ahead])[:, None], np.sin(heads[ahead])[:, None]
    lon = np.abs(d[..., 0] * c + d[..., 1] * sn)
    lat = np.abs(-d[..., 0] * sn + d[..., 1] * c)
    hit = ((lon < 0.5 * Vehicle.LENGTH + 0.25) & (lat < 0.5 * Vehicle.WIDTH + 0.25)).any(axis=1)
    idx = np.flatnonzero(hit)
    if idx.size == 0:
        return None
    return float(s[ahead][idx[0]] - s_ego) + float(Vehicle.LENGTH)


def leader_acceleration(env: Any, path: RoutePath, s_ego: float) -> float | None:
    """highway-env's IDM acceleration [m/s^2] behind the nearest car in the ego's way.

    A car is in the way when its current box lies in the strip the ego's body
    sweeps along its route over the next :data:`LEADER_RANGE` metres
    (:func:`_blocking_distance`) and it drives along the route (heading within
    60 degrees) or stands (below 1 m/s): a car ahead, or a stopped or crashed
    car across the route; crossing cars in motion are left to the shield. Its
    speed counts along the route's heading (at least 0). None when no car is
    in the way.
    """
    ego = env.vehicle
    best = None
    for veh in env.road.vehicles:
        if veh is ego:
            continue
        gap = _blocking_distance(path, s_ego, veh)
        if gap is None or (best is not None and gap >= best[0]):
            continue
        s_v, _, _ = path.locate(veh.position)
        _, heading = path.position_heading(s_v)
        along = abs(hw_utils.wrap_to_pi(veh.heading - heading)) <= math.radians(60)
        if along or abs(veh.speed) < 1.0:  # crossing cars in motion are the shield's
            best = (gap, veh)
    if best is None:
        return None
    gap, lead = best
    idm = _idm_class(env)
    v = max(float(ego.speed), 0.0)
    v0 = float(path.lanes[0].speed_limit or 10.0)
    s_lead, _, _ = path.locate(lead.position)
    _, heading = path.position_heading(s_lead)
    v_lead = max(float(lead.speed) * math.cos(hw_utils.wrap_to_pi(lead.heading - heading)), 0.0)
    dv = v - v_lead
    ab = -idm.COMFORT_ACC_MAX * idm.COMFORT_ACC_MIN
    d_star = idm.DISTANCE_WANTED + v * idm.TIME_WANTED + v * dv / (2.0 * math.sqrt(ab))
    acc = idm.COMFORT_ACC_MAX * (1.0 - (v / v0) ** idm.DELTA - (d_star / max(gap, 1e-2)) ** 2)
    return float(np.clip(acc, -idm.ACC_MAX, idm.ACC_MAX))


# --------------------------------------------------------------------------- #
# The GTP-UDrive adapter
# --------------------------------------------------------------------------- #


def default_gtp_agent() -> Any:
    """A fresh :class:`agents.GTPAgent` (fast mode)."""
    from agents.gtp.agent import GTPAgent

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
    candidates: list[Candidate]
    """Every plan considered (the agent's, then the fallbacks), checked against every game."""
    chosen: int
    """Index of the plan driven in ``candidates``."""
    t: np.ndarray
    """Time grid of the planned speed [s]."""
    v_plan: np.ndarray
    """The planned speed the action tracks (IDM-capped) [m/s]."""
    leader_accel: float | None
    """IDM acceleration behind a car ahead, when one caps the plan [m/s^2]."""
    action: Any
    """The highway-env action sent."""
    wall_time: float
    """Wall time of the whole decision [s]."""
    agent_time: float
    """Wall time spent in the agents' ``act`` [s]."""

    @property
    def shielded(self) -> bool:
        """Whether the check in highway-env's geometry overruled the agent's plans."""
        return self.candidates[self.chosen].source not in ("agent",)


@dataclass
class Candidate:
    """One speed plan of the ego and how it fares in each game."""

    source: str
    """``"agent"`` (a game's equilibrium plan), ``"go"`` (cruise at v_max) or ``"yield"``
    (brake to rest before a conflict strip, wait, go)."""
    t: np.ndarray
    """Time grid of the rollout [s]."""
    v: np.ndarray
    """Planned speed [m/s] on ``t``."""
    s_hw: np.ndarray
    """Planned highway-env arc length [m] on ``t``."""
    strategy: np.ndarray | None = None
    """Its strategy (6,) in our model (None for the yield plans)."""
    Q: list[float] = dataclass_field(default_factory=list)
    """The ego's payoff Q in each game (eq. 15; nan for the yield plans)."""
    separation: list[float] = dataclass_field(default_factory=list)
    """Time between the ego's and the threat's occupancy of each other's strip in
    highway-env's geometry, per game [s] (negative: they overlap; inf: no overlap)."""

    def safe(self, margin: float) -> bool:
        """No predicted overlap within ``margin`` seconds in any game."""
        return all(sep >= margin for sep in self.separation)


def _start_time(c: Candidate) -> float:
    """When a yield plan starts again after its stop [s] (0 if it never stops)."""
    rest = np.flatnonzero(c.v <= 1e-9)
    if rest.size == 0:
        return 0.0
    moving = np.flatnonzero(c.v[rest[0] :] > 1e-9)
    return float(c.t[rest[0] + moving[0]]) if moving.size else np.inf


def _window(t: np.ndarray, s: np.ndarray, enter: float, clear: float) -> tuple[float, float] | None:
    """``[t_in, t_out]`` while ``s`` (T,) lies in ``[enter, clear]``; t_out = inf if it never leaves."""
    inside = (s >= enter) & (s <= clear)
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        return None
    t_in = float(t[idx[0]])
    after = np.flatnonzero(s[idx[0] :] > clear)
    t_out = float(t[idx[0] + after[0]]) if after.size else np.inf
    return t_in, t_out


def _union(a: tuple[float, float] | None, b: tuple[float, float] | None):
    """The smallest window holding both (None when both are empty)."""
    if a is None or b is None:
        return a if b is None else b
    return min(a[0], b[0]), max(a[1], b[1])


def separation(a: tuple[float, float] | None, b: tuple[float, float] | None) -> float:
    """Time between two occupancy windows [s]: negative when they overlap, inf when one is empty."""
    if a is None or b is None:
        return np.inf
    return max(b[0] - a[1], a[0] - b[1])


MAX_STRETCH = float(Vehicle.LENGTH) + CONFLICT_GAP + 5.0
"""Longest strip occupancy checked by the shield (merging routes share the exit lane
over tens of metres: after the merge, car following takes over) [m]."""


class HighwayAdapter:
    """Lets an agent of the shared interface drive highway-env's intersection ego.

    At each decision: one game per leading threat (:func:`find_threats`,
    :func:`threat_scene`) and the agent's strategy in each; then every
    candidate plan (the agent's plans, "go" at ``v_max``, and "yield" plans:
    brake to rest before a strip or at once, wait, pull away) is checked
    against every threat in highway-env's own geometry **[choice: a safety
    shield; our compact intersection is not highway-env's, so a gap in our
    geometry does not guarantee one there]**: the plan's occupancy of each
    threat's lane strip (:class:`Conflict`) must be ``margin`` seconds apart
    from the threat's occupancy of the ego's strip, the threat predicted as in
    its game (a car with the right of way at its speed limit, a negotiating
    car as in the agent's ``last_equilibrium`` when the agent has one, else
    at constant speed) and, with ``steady_prediction``, also at its current
    speed. Of the plans that pass, the one with the best efficiency index of
    eq. 6 over the horizon is driven, the agent's own plan winning ties within
    :data:`AGENT_PREFERENCE` (the shield stands in for the safety terms of the
    payoff); when none passes, the one with the largest separation. Meta
    actions are then restricted to those whose held response still leaves a
    safe way on (:meth:`_safe_meta`).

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
        shield: check the plans in highway-env's geometry (above); False drives
            the agent's plan with the best worst-case payoff, unchecked.
        margin: time separation the shield asks for [s].
        stop_decel: hardest braking a yield plan may ask for [m/s^2].
        steady_prediction: the shield also predicts each threat at its current
            speed (the window it occupies is the union of both predictions).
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
        shield: bool = True,
        margin: float = 0.5,
        stop_decel: float = 5.0,
        steady_prediction: bool = True,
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
        self.shield = shield
        self.margin = float(margin)
        self.stop_decel = float(stop_decel)
        self.steady_prediction = steady_prediction
        self.actuator = actuator or Actuator()
        self._route = _EgoRoute(route)
        self._agents: dict[tuple, tuple[Any, Any]] = {}
        self._strips: list[tuple | None] = []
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

    @staticmethod
    def _game_key(threat: Threat | None, scene: Scene) -> tuple:
        """What makes two decisions the same game: the car, its route and both strategy boxes."""
        if threat is None:
            return ("nobody",)
        box = scene.config.box("opponent")
        return (id(threat.vehicle), threat.path.arm, threat.path.dest, box.v_c.low, box.v_c.high)

    def _agent_for(self, key: tuple, vehicle: Any) -> Any:
        """The agent copy that plays game ``key`` (a fresh one for a new game)."""
        held = self._agents.get(key)
        if held is None or held[0] is not vehicle:  # holding the car keeps its id() unique
            agent = copy.deepcopy(self.prototype)
            agent.reset(seed=self._seed)
            self._agents[key] = held = (vehicle, agent)
        return held[1]

    def _solve(self, scene: Scene, key: tuple, vehicle: Any) -> tuple[np.ndarray, np.ndarray]:
        """The agent's strategy (6,) in ``scene`` and its prediction of the opponent's (6,)."""
        agent = self._agent_for(key, vehicle)
        obs, info = scene_observation(scene), {"agent": "ego", "state": scene}
        try:
            action = agent.act(obs, info)
        except ValueError:  # a warm start that no longer fits the game: solve afresh
            agent.reset(seed=self._seed)
            action = agent.act(obs, info)
        low, high = agent_bounds(scene.config, "ego")
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        eq = getattr(agent, "last_equilibrium", None)
        opp = (
            np.asarray(eq.opponent, dtype=np.float64)
            if eq is not None
            else scene.nominal("opponent")
        )
        o_low, o_high = agent_bounds(scene.config, "opponent")
        return action_to_strategy(a, low, high), np.clip(opp, o_low, o_high)

    def _check(
        self, cands: list[Candidate], checks: list[tuple[Scene, Threat | None, np.ndarray]]
    ) -> None:
        """Fill each candidate's payoff and shield separation in every checked game.

        Also keeps, per game, the threat's predicted occupancy of the ego's strip
        and the ego's strip in highway-env arc length (``self._strips``).
        """
        model = [c for c in cands if c.strategy is not None]
        self._strips = []
        for scene, threat, opp in checks:
            if model:
                pay, _, opp_tr = evaluate(scene, np.stack([c.strategy for c in model]), opp[None])
                q = iter(pay.ego.Q[:, 0])
            else:
                opp_tr = rollout_agent(scene, "opponent", opp[None])
            strip = None
            if threat is not None:
                cf = threat.conflict
                o_clear = min(cf.hw_other_clear, cf.hw_other + MAX_STRETCH)
                # the threat as predicted in its game, and at its current speed **[choice]**:
                # a car with the right of way may still be slowed down by a third car
                o_win = _window(opp_tr.t, opp_tr.s[0] - cf.shift_other, cf.hw_other, o_clear)
                if self.steady_prediction:
                    steady = scene.nominal("opponent")
                    steady[4] = scene.opponent.v
                    st_tr = rollout_strategies(scene.config, "opponent", steady[None],
                                               scene.opponent.s, scene.opponent.v, check=False)  # fmt: skip
                    o_win = _union(
                        o_win, _window(st_tr.t, st_tr.s[0] - cf.shift_other, cf.hw_other, o_clear)
                    )
                strip = (o_win, cf.hw_ego, min(cf.hw_ego_clear, cf.hw_ego + MAX_STRETCH))
            self._strips.append(strip)
            for c in cands:
                c.Q.append(float(next(q)) if c.strategy is not None else np.nan)
                c.separation.append(self._separation(strip, c.t, c.s_hw))

    @staticmethod
    def _separation(strip: tuple | None, t: np.ndarray, s_hw: np.ndarray) -> float:
        if strip is None:
            return np.inf
        o_win, enter, clear = strip
        return separation(_window(t, s_hw, enter, clear), o_win)

    def _safe_meta(
        self, env: Any, c: Candidate, s_ego: float, t_win: np.ndarray, d_max: float | None
    ) -> set[int]:
        """Meta actions that keep the shield's margin, held over the window then continued.

        After the window (at the reached ``s1, v1``) the ego either goes on with
        the plan's speed changes (``v1 + v_plan(t) - v_plan(w)``) or brakes to
        rest at 0.8 ``stop_decel``; an action is kept when one of the two keeps
        the margin, so that the next decision still has a safe way out. With
        ``d_max`` [m] (a car ahead), actions that cover more than that over the
        window are dropped first. When no action keeps the margin: the one with
        the largest separation.
        """
        w = float(t_win[-1])
        v_max = self.cfg.safety.v_max
        after = c.t > w
        dv_plan = np.interp(c.t, c.t, c.v) - float(np.interp(w, c.t, c.v))
        b = 0.8 * self.stop_decel
        seps, dists = {}, {}
        for i, v in Actuator.meta_responses(env, t_win).items():
            d = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t_win))])
            s1, v1 = s_ego + float(d[-1]), float(v[-1])
            head = s_ego + np.interp(c.t, t_win, d)
            tau = np.maximum(c.t - w, 0.0)
            go_v = np.clip(v1 + dv_plan, 0.0, v_max)
            go_s = s1 + np.concatenate(
                [[0.0], np.cumsum(0.5 * (go_v[1:] + go_v[:-1]) * np.diff(c.t))]
            )
            go_s = go_s - float(np.interp(w, c.t, go_s)) + s1
            brake_s = s1 + np.where(
                v1 - b * tau > 0, v1 * tau - 0.5 * b * tau * tau, v1 * v1 / (2 * b)
            )
            best = -np.inf
            for tail in (go_s, brake_s):
                s_hw = np.where(after, tail, head)
                sep = min((self._separation(st, c.t, s_hw) for st in self._strips), default=np.inf)
                best = max(best, sep)
            seps[i], dists[i] = best, float(d[-1])
        pool = set(seps)
        if d_max is not None:
            pool = {i for i in pool if dists[i] <= d_max + 0.25} or {min(dists, key=dists.get)}
        ok = {i for i in pool if seps[i] >= self.margin}
        return ok or {max(pool, key=seps.get)}

    def _launch(self, env: Any, t: np.ndarray) -> np.ndarray:
        """Speed [m/s] on ``t`` of the ego pulling away from rest as fast as its actions allow.

        Meta actions: ``FASTER`` at every decision, each target tracked with
        highway-env's 0.6 s time constant; continuous actions: ``a_max`` of our
        model up to ``v_max``.
        """
        v_max = self.cfg.safety.v_max
        at = env.action_type
        if not isinstance(at, DiscreteMetaAction):
            return np.minimum(self.cfg.ego.vehicle.a_max * t, v_max)
        speeds = np.asarray(getattr(env.vehicle, "target_speeds", at.target_speeds), dtype=float)
        dt = float(t[1] - t[0])
        every = max(int(round(decision_period(env) / dt)), 1)
        v = np.zeros_like(t)
        target = 0.0
        for k in range(1, len(t)):
            if (k - 1) % every == 0:  # a decision: FASTER
                i = int(env.vehicle.speed_to_index(v[k - 1]))
                target = float(speeds[min(i + 1, speeds.size - 1)])
            v[k] = v[k - 1] + (target - v[k - 1]) / ControlledVehicle.TAU_ACC * dt
        return np.minimum(v, v_max)

    def _yield_plans(
        self, s_ego: float, v: float, t: np.ndarray, launch: np.ndarray
    ) -> list[Candidate]:
        """Yield plans: brake to rest, wait, then pull away (speed ``launch`` from rest).

        One plan per place to stop: 0.5 m before each strip entry ahead that the
        braking (at most ``stop_decel``) can still stop before, and as soon as
        possible (0.8 ``stop_decel``; where the ego stands when at rest). Each
        waits for the first start time (0.5 s grid) after which pulling away
        keeps the shield's margin with every threat; plans without one within
        the horizon are dropped.
        """
        entries = sorted(
            {st[1] - 0.5 for st in self._strips if st is not None and st[1] - 0.5 > s_ego}
        )
        b_soon = 0.8 * self.stop_decel
        stops = [s_ego + v * v / (2.0 * b_soon)] + entries
        d_launch = np.concatenate([[0.0], np.cumsum(0.5 * (launch[1:] + launch[:-1]) * np.diff(t))])
        out = []
        for stop in stops:
            gap = stop - s_ego
            b = v * v / (2.0 * gap) if gap > 1e-6 else np.inf
            if v > 1e-3 and b > self.stop_decel:
                continue
            t_rest = v / b if v > 1e-3 else 0.0
            brake = np.where(t < t_rest, v * t - 0.5 * b * t * t, gap) if v > 1e-3 else 0.0 * t
            v_brake = np.maximum(v - b * t, 0.0) if v > 1e-3 else 0.0 * t
            for t_go in np.arange(np.ceil(t_rest / 0.5) * 0.5, float(t[-1]), 0.5):
                tau = np.maximum(t - t_go, 0.0)
                s_t = s_ego + brake + np.interp(tau, t, d_launch)
                v_t = np.where(t < t_go, v_brake, np.interp(tau, t, launch))
                if all(self._separation(st, t, s_t) >= self.margin for st in self._strips):
                    out.append(Candidate("yield", t, v_t, s_t))
                    break
        return out

    def act(self, env: gym.Env) -> Any:
        """Decide the ego's highway-env action now (see the class docstring)."""
        t0 = time.perf_counter()
        u = env.unwrapped
        ego = u.vehicle
        v_ego = float(ego.speed)
        path, s_ego, _, _ = self._route.update(u, self.cfg)
        t_win = _window_grid(u, self.window, self.cfg.time.dt)
        threats = find_threats(u.road, ego, path, self._route.geometry, s_ego)
        leading: list[Threat | None] = list(threats[: self.n_threats]) or [None]
        # one game per leading threat: the agent's plan there and its prediction of the threat
        games, strategies, t_agent, live = [], [], 0.0, set()
        for threat in leading:
            scene = threat_scene(self.cfg, path.route, s_ego, v_ego, threat, float(u.time),
                                 right_of_way=self.right_of_way)  # fmt: skip
            key = self._game_key(threat, scene)
            live.add(key)
            ta = time.perf_counter()
            strategy, opp = self._solve(scene, key, None if threat is None else threat.vehicle)
            t_agent += time.perf_counter() - ta
            games.append((scene, threat, opp))
            strategies.append(strategy)
        self._agents = {k: a for k, a in self._agents.items() if k in live}
        # the shield also checks the threats without a game, predicted as the scene's nominal
        checks = list(games)
        if self.shield:
            for threat in threats[self.n_threats :]:
                scene = threat_scene(self.cfg, path.route, s_ego, v_ego, threat, float(u.time),
                                     right_of_way=self.right_of_way)  # fmt: skip
                checks.append((scene, threat, scene.nominal("opponent")))
        # candidate plans, each rolled out in its own game: its speed profile in time
        plans = [("agent", st, g) for st, g in zip(strategies, games, strict=True)]
        if self.shield:
            go = games[0][0].nominal("ego")
            go[4] = agent_bounds(games[0][0].config, "ego")[1][4]
            plans.append(("go", go, games[0]))
        cands = []
        for src, st, (scene, threat, _) in plans:
            tr = rollout_agent(scene, "ego", st[None, :])
            shift = threat.conflict.shift_ego if threat is not None else 0.0
            cands.append(Candidate(src, tr.t, tr.v[0], tr.s[0] - shift, st))
        self._check(cands, checks)
        if self.shield:
            launch = self._launch(u, cands[0].t)
            for plan in self._yield_plans(s_ego, v_ego, cands[0].t, launch):
                self._check([plan], checks)
                cands.append(plan)
        chosen = self._choose(cands)
        c = cands[chosen]
        v_plan = np.interp(t_win, c.t, c.v)
        lead = leader_acceleration(u, path, s_ego) if self.follow_leader else None
        if lead is not None:
            v_plan = np.minimum(v_plan, np.maximum(v_ego + lead * t_win, 0.0))
        allowed = None
        if self.shield and isinstance(u.action_type, DiscreteMetaAction):
            d_max = _integral(v_plan, t_win) if lead is not None and lead < 0 else None
            allowed = self._safe_meta(u, c, s_ego, t_win, d_max)
        action = self.actuator.action(u, path, profile=(t_win, v_plan), allowed=allowed)
        self.last = Decision(
            time=float(u.time), s_ego=s_ego, v_ego=v_ego, threats=threats,
            scenes=[g[0] for g in games], strategies=strategies, candidates=cands, chosen=chosen,
            t=t_win, v_plan=v_plan, leader_accel=lead, action=action,
            wall_time=time.perf_counter() - t0, agent_time=t_agent,
        )  # fmt: skip
        self.decisions.append(self.last)
        return action

    def _choose(self, cands: list[Candidate]) -> int:
        """Index of the plan to drive (see the class docstring).

        Without the shield: the agent's plan with the best worst-case payoff.
        With it, among the plans that pass: the one with the best efficiency
        index of eq. 6, ``|V_max - mean v| / V_max`` over the horizon (the
        shield stands in for the safety terms), an agent plan winning ties
        within :data:`AGENT_PREFERENCE`; if none passes, the plan with the
        largest separation.
        """
        agent = [i for i, c in enumerate(cands) if c.source == "agent"]
        if not self.shield:
            return min(agent, key=lambda i: max(cands[i].Q))
        v_max = self.cfg.safety.v_max
        safe = [i for i, c in enumerate(cands) if c.safe(self.margin)]
        if safe:

            def score(i: int) -> tuple[float, float]:
                c = cands[i]
                i_eff = abs(v_max - float(np.mean(c.v))) / v_max  # eq. 6
                bonus = AGENT_PREFERENCE if c.source == "agent" else 0.0
                return (i_eff - bonus, max(c.Q) if c.source == "agent" else np.inf)

            return min(safe, key=score)
        return max(range(len(cands)), key=lambda i: min(cands[i].separation))


AGENT_PREFERENCE = 0.05
"""Efficiency-index margin by which the agent's own plan is preferred to the shield's
fallbacks [-] (0.05 = 5 % of V_max in mean speed)."""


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
