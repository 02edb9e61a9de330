"""The highway-env adapter (agents/highway.py) and its evaluation driver (baselines/highway_eval.py)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

pytest.importorskip("highway_env")

from highway_env.vehicle.behavior import IDMVehicle  # noqa: E402

from agents.highway import (  # noqa: E402
    Actuator,
    ConstantSpeedPolicy,
    HighwayAdapter,
    HighwayGeometry,
    IDMPolicy,
    RandomPolicy,
    find_threats,
    highway_scenario,
    make_highway_env,
    threat_scene,
    vehicle_route,
)
from baselines.highway_eval import main, run_highway_eval  # noqa: E402

SHORT = {"duration": 3}
"""A short highway-env episode: three decisions [s]."""


@pytest.fixture(scope="module")
def env_v0():
    env = make_highway_env("intersection-v0", config=SHORT)
    yield env
    env.close()


@pytest.fixture(scope="module")
def adapter():
    return HighwayAdapter()


def _scene(env, ego_before: float, ego_speed: float, cars=()):
    """Reset, keep only the ego ``ego_before`` metres before its stop line, add ``cars``.

    Each car is ``(arm, destination, metres before its stop line, speed)``.
    """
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


# --------------------------------------------------------------------------- #
# Mapping
# --------------------------------------------------------------------------- #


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


def test_threat_scene_maps_the_oncoming_car(env_v0):
    u = _scene(env_v0, 30.0, 9.0, cars=[(2, 0, 30.0, 9.0), (1, 3, 40.0, 8.0)])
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


# --------------------------------------------------------------------------- #
# Acting
# --------------------------------------------------------------------------- #


def test_meta_action_tracks_the_plan(env_v0):
    _scene(env_v0, 40.0, 9.0)
    u = env_v0.unwrapped
    act, idx = Actuator(), u.action_type.actions_indexes
    t = np.arange(21) * 0.05
    assert act.meta_action(u, t, np.full_like(t, 9.0)) == idx["IDLE"]
    assert act.meta_action(u, t, np.maximum(9.0 - 6.0 * t, 0.0)) == idx["SLOWER"]
    _scene(env_v0, 40.0, 4.5)
    assert act.meta_action(u, t, 4.5 + 4.0 * t) == idx["FASTER"]


def test_adapter_drives_seeded_episodes(env_v0, adapter):
    for seed in (0, 1):
        env_v0.reset(seed=seed)
        adapter.reset(seed=seed)
        done = False
        while not done:
            action = adapter.act(env_v0)
            assert action in env_v0.action_space
            _, reward, terminated, truncated, info = env_v0.step(action)
            assert math.isfinite(reward)
            done = terminated or truncated
        assert adapter.decisions and all(d.wall_time > 0 for d in adapter.decisions)


def test_adapter_yields_to_an_oncoming_car(env_v0, adapter):
    """The oncoming car reaches the conflict when the ego would: the ego plans to stop."""
    _scene(env_v0, 25.0, 9.0)
    adapter.reset(seed=0)
    adapter.act(env_v0)
    free = adapter.last.candidates[adapter.last.chosen]
    _scene(env_v0, 25.0, 9.0, cars=[(2, 0, 22.0, 9.0)])
    adapter.reset(seed=0)
    adapter.act(env_v0)
    d = adapter.last
    plan = d.candidates[d.chosen]
    assert [t.approach for t in d.threats] == ["north"]
    assert plan.v[:61].mean() < free.v[:61].mean() - 1.0  # slower over the next 3 s
    assert plan.v.min() < 0.5  # and comes to a stop
    # the agent's own equilibrium strategy: a lower cruise speed or a wait at the line
    assert d.strategies[0][5] > 0.0 or d.strategies[0][4] < 9.0


def test_adapter_stops_when_the_car_is_about_to_cross(env_v0, adapter):
    _scene(env_v0, 8.0, 5.0, cars=[(2, 0, 5.0, 10.0)])
    adapter.reset(seed=0)
    action = adapter.act(env_v0)
    plan = adapter.last.candidates[adapter.last.chosen]
    assert plan.v.min() < 0.5
    assert action != env_v0.unwrapped.action_type.actions_indexes["FASTER"]


@pytest.mark.parametrize("policy_cls", [IDMPolicy, ConstantSpeedPolicy, RandomPolicy])
def test_reference_policies_run(env_v0, policy_cls):
    policy = policy_cls()
    env_v0.reset(seed=3)
    policy.reset(seed=3)
    done = False
    while not done:
        action = policy.act(env_v0)
        assert action in env_v0.action_space
        *_, terminated, truncated, _ = env_v0.step(action)
        done = terminated or truncated


def test_continuous_env_gets_acceleration_and_steering():
    env = make_highway_env("intersection-v1", config={"duration": 2})
    try:
        env.reset(seed=0)
        policy = ConstantSpeedPolicy()
        policy.reset(seed=0)
        action = policy.act(env)
        assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)
        assert action[0] == pytest.approx(0.0)  # zero acceleration
        adapter = HighwayAdapter(n_threats=1)
        adapter.reset(seed=0)
        action = adapter.act(env)
        assert action in env.action_space
    finally:
        env.close()


# --------------------------------------------------------------------------- #
# Evaluation driver
# --------------------------------------------------------------------------- #


def test_run_highway_eval_writes_the_table(tmp_path):
    res = run_highway_eval(episodes=2, seed=5, policies="constant,random", out=tmp_path,
                           progress=False, env_config=SHORT)  # fmt: skip
    assert [s["policy"] for s in res.summary] == ["constant", "random"]
    assert len(res.rows) == 4 and {r["seed"] for r in res.rows} == {5, 6}
    for s in res.summary:
        assert 0.0 <= s["success_rate"] <= 1.0
        assert s["success_rate"] + s["crash_rate"] + s["timeout_rate"] == pytest.approx(1.0)
    table = (tmp_path / "highway_eval.md").read_text()
    assert "| constant |" in table and "| random |" in table
    with (tmp_path / "highway_eval.csv").open() as fh:
        assert [r["policy"] for r in csv.DictReader(fh)] == ["constant", "random"]
    assert (tmp_path / "highway_eval_episodes.csv").exists() and (tmp_path / "run.json").exists()
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_main_prints_the_table(tmp_path, capsys):
    code = main(["--episodes", "1", "--policies", "constant", "--duration", "2", "--out",
                 str(tmp_path), "--no-progress"])  # fmt: skip
    assert code == 0
    assert "| constant | 1 |" in capsys.readouterr().out


def test_unknown_policy_is_refused():
    with pytest.raises(ValueError, match="unknown policies"):
        run_highway_eval(episodes=1, policies=["nope"], progress=False)
