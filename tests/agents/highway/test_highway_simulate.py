"""The shield's threat model by highway-env's own road, rolled forward without the ego
(agents/highway/simulate.py, issue 21)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("highway_env")

from agents.highway import make_highway_env  # noqa: E402
from agents.highway.road import RoutePath, vehicle_route  # noqa: E402
from agents.highway.simulate import lane_table, road_rollout, rollout_arc_lengths  # noqa: E402


def _others(u):
    return [v for v in u.road.vehicles if v is not u.vehicle]


def test_rollout_is_what_highway_env_does_when_the_ego_is_out_of_the_way(env_v0, stage):
    """A car that must stop for a car with priority (north straight vs west straight) and
    start again: the rollout is highway-env's own future, to the bit, and the env is left
    as it was."""
    u = stage(env_v0, 95.0, 0.0, cars=[(2, 0, 25.0, 8.0), (1, 3, 22.0, 8.0)])
    u.config["spawn_probability"] = 0.0
    cars = _others(u)
    before = [(v.position.copy(), v.speed) for v in u.road.vehicles]
    rng = u.road.np_random.bit_generator.state
    times, states = road_rollout(u.road, u.vehicle, cars, horizon=4.0, dt=1 / 15)
    assert [(v.position.tolist(), v.speed) for v in u.road.vehicles] == [
        (p.tolist(), s) for p, s in before
    ]
    assert u.road.np_random.bit_generator.state == rng
    assert len(times) == 61 and times[-1] == pytest.approx(4.0)
    speeds = [st[3] for st in states[id(cars[0])]]
    # the regulation stops the north car for the west one, then sends it on to its limit
    assert min(speeds[:40]) < 6.5 and max(speeds[40:]) > 8.5
    slower = u.action_type.actions_indexes["SLOWER"]
    for k in range(4):
        env_v0.step(slower)
        for car in cars:
            lane, lon, pos, v, _ = states[id(car)][15 * (k + 1)]
            assert np.array_equal(pos, car.position) and v == car.speed and lane == car.lane_index


def test_the_vectorised_rollout_equals_highway_env_s_own_code():
    """fast=True (vectorised closest-lane search, one prediction per car and regulation
    pass) gives the same states as highway-env's code, on seeded traffic."""
    env = make_highway_env("intersection-v0")
    try:
        for seed in range(3):
            env.reset(seed=seed)
            u = env.unwrapped
            for _ in range(seed):
                env.step(1)
            cars = _others(u)
            _, fast = road_rollout(u.road, u.vehicle, cars, 4.0, fast=True)
            _, slow = road_rollout(u.road, u.vehicle, cars, 4.0, fast=False)
            assert fast.keys() == slow.keys() and fast
            for key in fast:
                for a, b in zip(fast[key], slow[key], strict=True):
                    assert a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2])
    finally:
        env.close()


def test_lane_table_finds_highway_env_s_closest_lane(env_v0):
    env_v0.reset(seed=0)
    net = env_v0.unwrapped.road.network
    table = lane_table(net)
    assert table is not net and lane_table(net) is table
    rng = np.random.default_rng(0)
    points, headings = rng.uniform(-110, 110, (2000, 2)), rng.uniform(-4, 4, 2000)
    for p, h in zip(points, headings, strict=True):
        assert table.get_closest_lane_index(p, h) == net.get_closest_lane_index(p, h)
    path = RoutePath.build(net, 0, 1)
    for s in np.arange(-60.0, 60.0, 0.5):
        p, h = path.position_heading(float(s))
        assert table.get_closest_lane_index(p, h) == net.get_closest_lane_index(p, h)


def test_rollout_arc_lengths_follow_the_route_then_the_speed_limit(env_v0, stage):
    u = stage(env_v0, 95.0, 0.0, cars=[(1, 3, 30.0, 8.0)])
    car = _others(u)[0]
    path = RoutePath.build(u.road.network, *vehicle_route(car))
    times, states = road_rollout(u.road, u.vehicle, [car], horizon=2.0)
    t = np.arange(0.0, 4.01, 0.05)
    s = rollout_arc_lengths(path, times, states[id(car)], t, 10.0)
    assert s[0] == pytest.approx(-30.0, abs=0.05)
    assert np.all(np.diff(s) >= 0)
    assert s[-1] - s[40] == pytest.approx(20.0)  # after the rollout: 10 m/s
    assert s[40] - s[0] == pytest.approx(
        sum(0.0 + st[3] for st in states[id(car)][:-1]) / 15, abs=0.3
    )


def test_rollout_refuses_a_bad_horizon(env_v0):
    env_v0.reset(seed=0)
    u = env_v0.unwrapped
    with pytest.raises(ValueError, match="horizon and dt must be positive, got horizon=0"):
        road_rollout(u.road, u.vehicle, [], horizon=0.0)
