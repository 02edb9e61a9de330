"""The threat model of the shield: how a highway-env car will move, by its own driver model.

highway-env's other cars are :class:`~highway_env.vehicle.behavior.IDMVehicle`: they track
their target speed (their lane's speed limit, or 0 while the priority rule makes them
yield) with the Intelligent Driver Model behind the car ahead on their lane. The shield
used to predict a car with the right of way at its speed limit *and* at its current
speed, and to keep both windows; a car that is slower than its limit only because it is
still accelerating then held its strip for seconds longer than it does (issue 21's
diagnosis: the ego waited for cars 4-8 s away). :func:`idm_arc_lengths` predicts it by
IDM instead (its own parameters, Euler at highway-env's simulation step), two ways:

- ``free``: towards its target speed (the speed limit while it yields) with the road
  ahead clear (the earliest it can arrive, by its model);
- ``now``: towards its current target speed (0 while it yields) behind the car now ahead
  of it on its lane, that car at constant speed (how it drives if nothing changes).

The shield keeps the union of their occupancy windows with the game's prediction
(:meth:`agents.highway.adapter.HighwayAdapter._check`) **[choice: highway-prediction-union]**.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from highway_env import utils as hw_utils

SIM_DT = 1.0 / 15.0
"""Integration step of the prediction (highway-env's default simulation step) [s]."""


def _idm_params(car: Any) -> tuple[float, float, float, float, float, float]:
    """The car's IDM parameters: a_max, b_comfort (<0), delta, d0, T, acc clip."""
    return (
        float(car.COMFORT_ACC_MAX),
        float(car.COMFORT_ACC_MIN),
        float(car.DELTA),
        float(car.DISTANCE_WANTED),
        float(car.TIME_WANTED),
        float(getattr(car, "ACC_MAX", 6.0)),
    )


def idm_arc_lengths(
    road: Any, car: Any, s0: float, t: np.ndarray, mode: str = "free"
) -> np.ndarray:
    """The car's predicted arc length (T,) [m] on its route at times ``t`` [s] (from 0).

    Args:
        road: highway-env's road (for the car ahead, :meth:`Road.neighbour_vehicles`).
        car: the highway-env car (an IDM vehicle; its class parameters are used).
        s0: its arc length now [m].
        t: the time grid (T,) [s], increasing from 0.
        mode: ``"free"`` (its target speed, the speed limit while it yields; no car ahead) or ``"now"`` (its current
            target speed, behind the car now ahead of it at constant speed).
    """
    if mode not in ("free", "now"):
        raise ValueError(f"mode must be 'free' or 'now', got {mode!r}")
    a_max, b, delta, d0, tw, clip = _idm_params(car)
    limit = getattr(getattr(car, "lane", None), "speed_limit", None) or 10.0
    v = max(float(car.speed), 0.0)
    tracked = float(getattr(car, "target_speed", limit) or 0.0)
    if mode == "free":  # resuming to its speed limit when it yields now
        target = min(tracked, limit) if tracked > 0.0 else float(limit)
        gap, v_front = None, 0.0
    else:
        target = float(np.clip(tracked, 0.0, limit))
        front, _ = road.neighbour_vehicles(car, car.lane_index)
        gap = float(car.lane_distance_to(front)) if front is not None else None
        v_front = float(np.dot(front.velocity, car.direction)) if front is not None else 0.0
    n = int(np.ceil(float(t[-1]) / SIM_DT)) + 1
    s = np.empty(n)
    s[0], pos = s0, s0
    ab = np.sqrt(-a_max * b)
    for k in range(1, n):
        acc = a_max * (1.0 - (v / abs(hw_utils.not_zero(target))) ** delta)
        if gap is not None:
            d_star = d0 + v * tw + v * (v - v_front) / (2.0 * ab)
            acc -= a_max * (d_star / hw_utils.not_zero(gap)) ** 2
        acc = float(np.clip(acc, -clip, clip))
        pos += v * SIM_DT  # highway-env moves by the speed before its update
        if gap is not None:
            gap += (v_front - v) * SIM_DT
        v = max(v + acc * SIM_DT, 0.0)
        s[k] = pos
    return np.interp(t, np.arange(n) * SIM_DT, s)
