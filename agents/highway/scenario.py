"""highway-env's intersection as our scenario: the mapping constants, the scenario and the env.

:func:`highway_scenario` is our :class:`~gtp_env.config.ScenarioConfig` with
highway-env's dimensions (the table of :mod:`agents.highway`);
:func:`make_highway_env` builds the highway-env intersection with the ego's
route set. The constants name how highway-env's arms and destinations map onto
our approaches and routes.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
from highway_env.road.lane import AbstractLane
from highway_env.vehicle.kinematics import Vehicle

from gtp_env.config import ScenarioConfig, load_scenario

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
CHEAP_OBSERVATION = {"type": "AttributesObservation", "attributes": ["time"]}
"""A highway-env observation that costs nothing (the Kinematics one builds pandas tables)."""


def highway_scenario(**overrides: Any) -> ScenarioConfig:
    """Our scenario with highway-env's intersection dimensions (table in :mod:`agents.highway`).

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
    vehicle = {
        "length": float(Vehicle.LENGTH),
        "width": float(Vehicle.WIDTH),
        "kappa_max": 1.0,
        "a_max": 3.0,
        "b_max": 5.0,
        "a_lat_max": 100.0,
    }
    cfg = load_scenario(
        "default",
        name="highway",
        description="highway-env intersection dimensions (agents/highway/scenario.py)",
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
        cheap_observation: replace the Kinematics observation (it builds pandas
            tables for every car at every step) by :data:`CHEAP_OBSERVATION`; the
            policies here read the road, not the observation.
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
