"""Scenario configuration: loading, defaults, validation messages."""

from __future__ import annotations

import dataclasses

import pytest

from gtp_env.config import (
    ConfigError,
    ScenarioConfig,
    available_scenarios,
    load_scenario,
    scenario_from_dict,
)


def test_shipped_scenarios_load():
    assert {"default", "nominal", "case1", "case2"} <= set(available_scenarios())
    for name in available_scenarios():
        cfg = load_scenario(name)
        assert cfg.name == name


def test_default_yaml_equals_dataclass_defaults():
    """default.yaml documents the defaults: it must not drift from the dataclasses."""
    cfg = load_scenario("default")
    assert dataclasses.replace(cfg, description="") == ScenarioConfig()


def test_partial_player_section_keeps_other_defaults():
    """A scenario giving only the opponent's distance keeps its north approach (regression)."""
    cfg = load_scenario("case2")
    assert cfg.opponent.approach == "north" and cfg.opponent.route == "straight"
    assert cfg.opponent.distance.fixed


def test_round_trip_dict():
    cfg = load_scenario("case2")
    assert scenario_from_dict(cfg.to_dict()) == cfg


def test_pickle_round_trip_is_equal_and_shared():
    """A configuration and a scene pickle to equal values (SubprocVecEnv infos, tournament
    workers); in one process, repeated loads give one shared (immutable) object."""
    import pickle

    from gtp_env.model.scene import initial_scene

    for name in ("default", "case2"):
        cfg = load_scenario(name, time={"dt": 0.1})
        blob = pickle.dumps(cfg)
        a, b = pickle.loads(blob), pickle.loads(pickle.dumps(cfg))
        assert a == cfg and a is b
        assert a.time.n_steps == 120
        scene = initial_scene(cfg, 3)
        back = pickle.loads(pickle.dumps(scene))
        assert back == scene and back.config is a


def test_overrides_nested_and_dotted():
    cfg = load_scenario("default", time={"dt": 0.1})
    assert cfg.time.dt == 0.1 and cfg.time.n_steps == 120
    cfg = load_scenario("default", **{"ego.speed": [7.0, 8.0]})
    assert (cfg.ego.speed.low, cfg.ego.speed.high) == (7.0, 8.0)


def test_yaml_path(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text("ego: {distance: 50.0, speed: 9.0}\n")
    cfg = load_scenario(p)
    assert cfg.name == "mine" and cfg.ego.distance.low == 50.0


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"time": {"dt": -1}}, "scenario.time.dt must be a positive number [s], got -1"),
        ({"road": {"lane_wdth": 3.0}}, "scenario.road.lane_wdth is not a known key"),
        ({"ego": {"route": "up"}}, "scenario.ego.route must be one of"),
        ({"ego": {"speed": [5, 20]}}, "exceeds safety.v_max"),
        ({"ego": {"speed": [9, 5]}}, "low <= high"),
        ({"road": "wide"}, "scenario.road must be a mapping, got str"),
        ({"safety": {"ttc": float("nan")}}, "scenario.safety.ttc must be a positive number"),
        ({"safety": {"ttc": True}}, "scenario.safety.ttc must be a positive number"),
        ({"time": {"horizon": 12.01}}, "must be a multiple of dt"),
        ({"strategy_boxes": {"left": {"x2": [1.0, 1.5]}}}, "nominal[0] = 0.4 lies outside"),
        ({"strategy_boxes": {"loop": {}}}, "strategy_boxes.loop is not a known route"),
        ({"opponent": {"approach": "south"}}, "cannot share the approach"),
        ({"ego": {"distance": 500.0}}, "must be at most 200"),
    ],
)
def test_bad_values_name_their_path(overrides, message):
    with pytest.raises(ConfigError) as err:
        load_scenario("default", **overrides)
    assert message in str(err.value)


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError, match="unknown scenario 'nope'.*case1"):
        load_scenario("nope")


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


def test_configs_and_scenes_are_immutable_values_under_copy():
    """Copies of a configuration or a scene are the object itself (they are immutable
    values): stable-baselines3's DummyVecEnv deep-copies every info, which holds the scene."""
    import copy

    from gtp_env.model.scene import initial_scene

    cfg = load_scenario("default")
    scene = initial_scene(cfg, 0)
    assert copy.deepcopy(cfg) is cfg and copy.copy(cfg) is cfg
    assert copy.deepcopy(scene) is scene
    info = {"scene": scene, "gtc": 1.0}
    clone = copy.deepcopy(info)
    assert clone == info and clone is not info and clone["scene"] is scene
