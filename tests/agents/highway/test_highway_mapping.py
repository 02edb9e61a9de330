"""The bridge's mapping of highway-env onto our model: the scenario
(agents/highway/scenario.py), routes and conflicts (road.py), threats and their
scenes (threats.py)."""

from __future__ import annotations

import pytest

pytest.importorskip("highway_env")

from agents.highway import (  # noqa: E402
    HighwayGeometry,
    find_threats,
    highway_scenario,
    threat_scene,
    vehicle_route,
)


def test_scenario_matches_highway_dimensions():
    cfg = highway_scenario()
    assert cfg.road.lane_width == 4.0
    assert cfg.safety.v_max == 10.0
    assert (cfg.ego.vehicle.length, cfg.ego.vehicle.width) == (5.0, 2.0)
    assert cfg.strategy_boxes["left"].v_c.high == 10.0


def test_conflicts_of_the_left_turn(env_v0):
    env_v0.reset(seed=0)
    geo = HighwayGeometry(env_v0.unwrapped.road.network, highway_scenario())
    ego = geo.route(0, 1)
    assert ego.route == "left"
    oncoming = geo.conflict(ego, geo.route(2, 0))
    assert oncoming is not None
    # the ego enters the oncoming car's strip a few metres into its turn, in both models
    assert 3.0 < oncoming.hw_ego < 8.0 and 0.0 < oncoming.model_ego < oncoming.hw_ego
    assert oncoming.hw_ego < oncoming.hw_ego_clear and oncoming.extra_length >= 0.0
    # opposite left turns pass each other in highway-env; same-arm cars never conflict
    assert geo.conflict(ego, geo.route(2, 3)) is None
    assert geo.conflict(ego, geo.route(0, 2)) is None


def test_threat_scene_maps_the_oncoming_car(env_v0, stage):
    u = stage(env_v0, 30.0, 9.0, cars=[(2, 0, 30.0, 9.0), (1, 3, 40.0, 8.0)])
    geo = HighwayGeometry(u.road.network, highway_scenario())
    path = geo.route(0, 1)
    s_ego, _, _ = path.locate(u.vehicle.position)
    assert s_ego == pytest.approx(-30.0, abs=1e-6)
    assert [vehicle_route(v) for v in u.road.vehicles[1:]] == [(2, 0), (1, 3)]
    threats = find_threats(u.road, u.vehicle, path, geo, s_ego)
    assert {(t.approach, t.path.route) for t in threats} == {
        ("north", "straight"),
        ("west", "straight"),
    }
    assert all(t.has_priority for t in threats)  # the minor road's left turn yields to all
    north = next(t for t in threats if t.approach == "north")
    scene = threat_scene(highway_scenario(), "left", s_ego, 9.0, north)
    assert scene.config.opponent.approach == "north" and scene.config.opponent.route == "straight"
    assert scene.ego.s == pytest.approx(s_ego + north.conflict.shift_ego)
    # the car with the right of way does not negotiate: a one-point cruise box
    box = scene.config.box("opponent")
    assert box.v_c.fixed and box.tau.high == 0.0
    sym = threat_scene(highway_scenario(), "left", s_ego, 9.0, north, right_of_way=False)
    assert not sym.config.box("opponent").v_c.fixed
