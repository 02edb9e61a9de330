"""Reference policies for highway-env's ego, and every policy of the bridge by name.

:class:`IDMPolicy` is highway-env's own rule-based driver at the ego's wheel,
:class:`ConstantSpeedPolicy` keeps its speed and :class:`RandomPolicy` gives
random longitudinal commands; :data:`POLICIES` names them with the GTP-UDrive
adapter (:class:`~agents.highway.adapter.HighwayAdapter`). Each has
``reset(seed=None)`` and ``act(env) -> action``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from highway_env.envs.common.action import DiscreteMetaAction
from highway_env.road.regulation import RegulatedRoad

from agents.highway.actuator import Actuator, idm_class
from agents.highway.adapter import HighwayAdapter
from agents.highway.road import EgoRoute
from agents.highway.scenario import highway_scenario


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
        self._route = EgoRoute(route)
        self.actuator = actuator or Actuator()
        self.cfg = highway_scenario()
        self.last_yielding = False

    def reset(self, seed: int | None = None) -> None:
        """Start an episode (the policy is deterministic)."""
        self._route = EgoRoute(self._route_name)

    def acceleration(self, env: Any) -> float:
        """The IDM ego's acceleration [m/s^2] now."""
        ego = env.vehicle
        path, _, _, k = self._route.update(env, self.cfg)
        lane_index = path.lane_indices[k]
        lane = env.road.network.get_lane(lane_index)
        idm = idm_class(env)
        shadow = idm(
            env.road,
            ego.position.copy(),
            heading=ego.heading,
            speed=ego.speed,
            target_lane_index=lane_index,
            target_speed=lane.speed_limit,
            route=list(path.lane_indices[k:]),
        )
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
    """Keeps its speed: the ``IDLE`` meta action, or zero acceleration (steering on the route)."""

    def __init__(self, route: str | None = None, actuator: Actuator | None = None) -> None:
        self._route_name = route
        self._route = EgoRoute(route)
        self.actuator = actuator or Actuator()
        self.cfg = highway_scenario()

    def reset(self, seed: int | None = None) -> None:
        """Start an episode (the policy is deterministic)."""
        self._route = EgoRoute(self._route_name)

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
        self._route = EgoRoute(route)
        self.actuator = actuator or Actuator()
        self.cfg = highway_scenario()
        self.rng = np.random.default_rng()

    def reset(self, seed: int | None = None) -> None:
        """Start an episode and reseed."""
        self._route = EgoRoute(self._route_name)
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
