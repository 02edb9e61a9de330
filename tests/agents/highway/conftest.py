"""Shared fixtures of the highway-env bridge tests: a short intersection and staged scenes."""

from __future__ import annotations

import pytest

SHORT = {"duration": 3}
"""A short highway-env episode: three decisions [s]."""


def stage_scene(env, ego_before: float, ego_speed: float, cars=()):
    """Reset, keep only the ego ``ego_before`` metres before its stop line, add ``cars``.

    Each car is ``(arm, destination, metres before its stop line, speed)``. Returns the
    unwrapped env.
    """
    from highway_env.vehicle.behavior import IDMVehicle

    env.reset(seed=0)
    u = env.unwrapped
    ego = u.vehicle
    u.road.vehicles = [ego]
    lane = u.road.network.get_lane(("o0", "ir0", 0))
    lon = lane.length - ego_before
    ego.position = lane.position(lon, 0.0)
    ego.heading = lane.heading_at(lon)
    ego.speed = ego_speed
    ego.speed_index = ego.speed_to_index(ego_speed)
    ego.target_speed = ego.index_to_speed(ego.speed_index)
    ego.on_state_update()
    for arm, dest, before, speed in cars:
        index = (f"o{arm}", f"ir{arm}", 0)
        car_lane = u.road.network.get_lane(index)
        car = IDMVehicle.make_on_lane(u.road, index, car_lane.length - before, speed=speed)
        car.plan_route_to(f"o{dest}")
        u.road.vehicles.append(car)
    return u


def play_seeded(env, policy, seed: int) -> list[tuple]:
    """One seeded episode: per step the action, the reward and the ego's position and speed."""
    env.reset(seed=seed)
    policy.reset(seed=seed)
    trace, done = [], False
    while not done:
        action = policy.act(env)
        assert action in env.action_space
        _, reward, terminated, truncated, _ = env.step(action)
        ego = env.unwrapped.vehicle
        trace.append((int(action), float(reward), *map(float, ego.position), float(ego.speed)))
        done = terminated or truncated
    return trace


@pytest.fixture
def stage():
    """:func:`stage_scene`: put the ego and chosen cars on highway-env's intersection."""
    return stage_scene


@pytest.fixture
def play():
    """:func:`play_seeded`: one seeded episode of a policy, as a comparable trace."""
    return play_seeded


@pytest.fixture(scope="module")
def env_v0():
    """A short ``intersection-v0`` (meta actions), shared by a module's tests."""
    pytest.importorskip("highway_env")
    from agents.highway import make_highway_env

    env = make_highway_env("intersection-v0", config=SHORT)
    yield env
    env.close()


@pytest.fixture(scope="module")
def adapter():
    """A default :class:`agents.highway.HighwayAdapter`, shared by a module's tests."""
    pytest.importorskip("highway_env")
    from agents.highway import HighwayAdapter

    return HighwayAdapter()
