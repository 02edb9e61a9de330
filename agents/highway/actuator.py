"""Acting in highway-env: a planned speed becomes the ego's highway-env action.

:class:`Actuator` turns a speed profile (or a meta action name, or an
acceleration) into the action the environment's action type takes: the meta
action whose speed response tracks the plan best, or the acceleration (and
route-following steering) of the continuous action. :func:`leader_acceleration`
is highway-env's own IDM behind a car in the ego's way, which caps the plan.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from highway_env import utils as hw_utils
from highway_env.envs.common.action import ContinuousAction, DiscreteMetaAction
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.controller import ControlledVehicle
from highway_env.vehicle.kinematics import Vehicle

from agents.highway.road import RoutePath
from gtp_env.geometry import box_corners

LEADER_RANGE = 60.0
"""Look-ahead for a car ahead on the ego's own route [m]."""
SLOW_BLOCKER = 3.0
"""A car across the ego's route slower than this is followed like a car ahead [m/s]
(issue 21: one turning at 2 m/s into the ego's exit lane was left to the shield, which
had predicted it gone; 1 m/s before)."""


def idm_class(env: Any) -> type[IDMVehicle]:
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
        """highway-env's action for a speed profile ``(t, v)``, a meta action or an acceleration.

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
                t = window_grid(env)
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


def distance_travelled(v: np.ndarray, t: np.ndarray) -> float:
    """Trapezoidal integral of ``v`` over ``t`` (distance [m] from speeds [m/s])."""
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))


def window_grid(env: Any, window: float | None = None, dt: float = 0.05) -> np.ndarray:
    """Time grid of the tracking window [s] (default: the held period, clipped to [0.5, 1] s)."""
    w = float(np.clip(decision_period(env), 0.5, 1.0)) if window is None else float(window)
    return np.arange(int(round(w / dt)) + 1) * dt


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
    """highway-env's IDM acceleration [m/s^2] behind the nearest car in the ego's way
    (:func:`leader_state`); None when no car is in the way."""
    state = leader_state(env, path, s_ego)
    return None if state is None else state[0]


def leader_state(env: Any, path: RoutePath, s_ego: float) -> tuple[float, float] | None:
    """``(IDM acceleration [m/s^2], its speed along the route [m/s])`` behind the nearest
    car in the ego's way.

    A car is in the way when its current box lies in the strip the ego's body
    sweeps along its route over the next :data:`LEADER_RANGE` metres
    (:func:`_blocking_distance`) and it drives along the route (heading within
    60 degrees) or crawls (below :data:`SLOW_BLOCKER`): a car ahead, or a stopped, crashed
    or crawling car across the route; crossing cars in motion are left to the shield. Its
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
        if along or abs(veh.speed) < SLOW_BLOCKER:  # crossing cars in motion: the shield's
            best = (gap, veh)
    if best is None:
        return None
    gap, lead = best
    idm = idm_class(env)
    v = max(float(ego.speed), 0.0)
    v0 = float(path.lanes[0].speed_limit or 10.0)
    s_lead, _, _ = path.locate(lead.position)
    _, heading = path.position_heading(s_lead)
    v_lead = max(float(lead.speed) * math.cos(hw_utils.wrap_to_pi(lead.heading - heading)), 0.0)
    dv = v - v_lead
    ab = -idm.COMFORT_ACC_MAX * idm.COMFORT_ACC_MIN
    d_star = idm.DISTANCE_WANTED + v * idm.TIME_WANTED + v * dv / (2.0 * math.sqrt(ab))
    acc = idm.COMFORT_ACC_MAX * (1.0 - (v / v0) ** idm.DELTA - (d_star / max(gap, 1e-2)) ** 2)
    return float(np.clip(acc, -idm.ACC_MAX, idm.ACC_MAX)), v_lead


def launch_profile(env: Any, t: np.ndarray, a_max: float, v_max: float) -> np.ndarray:
    """Speed [m/s] on ``t`` [s] of the ego pulling away from rest as fast as its actions allow.

    Meta actions: ``FASTER`` at every decision, each target tracked with
    highway-env's 0.6 s time constant; continuous actions: ``a_max`` [m/s^2] up to
    ``v_max`` [m/s].
    """
    at = env.action_type
    if not isinstance(at, DiscreteMetaAction):
        return np.minimum(a_max * t, v_max)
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
