"""Reading the highway-env scene as our games: the threats and one Scene per threat.

:func:`find_threats` lists the cars whose route conflicts with the ego's, most
threatening first, with highway-env's right of way (:func:`has_right_of_way`);
:func:`threat_scene` builds our two-player :class:`~gtp_env.model.scene.Scene`
of the ego against one of them, and :func:`scene_observation` the ego's
observation of that scene, as an agent of :mod:`gtp_env` expects it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from highway_env.vehicle.kinematics import Vehicle

from agents.highway.road import Conflict, HighwayGeometry, RoutePath, vehicle_route
from agents.highway.scenario import ARM_APPROACH
from gtp_env.config import MAX_DISTANCE, ScenarioConfig
from gtp_env.envs.observation import VehicleView, build_observation, zone_distance
from gtp_env.geometry import box_corners
from gtp_env.geometry.frames import to_world
from gtp_env.model.paths import build_paths
from gtp_env.model.scene import Scene, VehicleState

FAR_AWAY = -MAX_DISTANCE
"""Arc length of the stand-in opponent when no car is in conflict [m]."""
PASSED_MARGIN = 0.5
"""A car more than this past where it clears the other's lane strip no longer conflicts [m]."""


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
    """Its lane's speed limit [m/s]."""
    target_speed: float = 10.0
    """Speed its IDM tracks [m/s]: highway-env's cars keep the speed they were spawned with
    (about 8 m/s) until its priority rule stops them once; then they resume to the speed
    limit. While it yields (target 0): the speed limit it resumes to."""


def has_right_of_way(
    ego: Vehicle, ego_path: RoutePath, car: Vehicle, car_path: RoutePath, conflict: Conflict
) -> bool:
    """Whether highway-env's rule makes the ego yield to ``car`` at their conflict point.

    highway-env's :meth:`~highway_env.road.regulation.RegulatedRoad.respect_priorities`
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
    :func:`~agents.highway.actuator.leader_acceleration`). A car counts until it or the
    ego is more than :data:`PASSED_MARGIN` past clearing the other's lane strip; cars
    are ranked by their predicted time to enter the ego's strip at constant speed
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
        target = float(getattr(veh, "target_speed", limit) or 0.0)
        target = min(target, limit) if target > 0.0 else limit
        out.append(
            Threat(
                veh,
                path,
                c,
                s,
                v,
                ttc,
                ARM_APPROACH[(ad[0] - ego_path.arm) % 4],
                has_priority=has_right_of_way(ego, ego_path, veh, path, c),
                speed_limit=float(limit),
                target_speed=float(target),
            )
        )
    out.sort(key=lambda t: (t.time_to_conflict, t.s))
    return out


def _committed(cfg: ScenarioConfig, route: str) -> tuple[float, float, float, float]:
    """The route's nominal waypoints (x2, y2, x3, y3) in strategy units [m] (``y`` absolute):
    the waypoints a highway-env car, which follows its lanes, is committed to."""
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
            over["strategy_boxes"] = {
                route: {**base.to_dict()["strategy_boxes"][route], "v_c": fixed, "tau": 0.0}
            }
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
            does not negotiate: its strategy box is cut to cruising at the speed its
            IDM tracks (``threat.target_speed``; its lane's speed limit before issue 21)
            without a wait, so the game reduces to the ego's best
            response to it **[choice: highway-fixed-threat]**. Not possible when it drives the ego's
            route (both share that route's box): it then stays a full player.
    """
    v_max = cfg.safety.v_max
    if threat is None:
        pair = _pair_config(cfg, ego_route, "north", "straight", None)
        s_e, s_o, v_o = s_ego, FAR_AWAY, 0.0
    else:
        fixed = None
        if right_of_way and threat.has_priority and threat.path.route != ego_route:
            fixed = min(threat.target_speed, v_max)
        pair = _pair_config(
            cfg,
            ego_route,
            threat.approach,
            threat.path.route,
            fixed,
            threat.conflict.extra_length,
        )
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
    return VehicleView(
        xc=float(xc),
        yc=float(yc),
        thetac=float(thc),
        x=float(x),
        y=float(y),
        theta=float(th),
        v=st.v,
        s=st.s,
        length=player.vehicle.length,
        committed=True,
        zone_distance=dist,
    )


def scene_observation(scene: Scene) -> np.ndarray:
    """The ego's observation (16,) of :mod:`gtp_env.envs.observation` in ``scene``."""
    return build_observation(
        _view(scene, "ego"), _view(scene, "opponent"), scene.config, scene.time
    )
