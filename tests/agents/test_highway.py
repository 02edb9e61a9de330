"""The highway-env adapter (agents/highway.py) and its evaluation driver (baselines/highway_eval.py)."""

from __future__ import annotations

import csv
import math
from types import SimpleNamespace

import gymnasium as gym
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
from baselines.highway_eval import main, play_episode, run_highway_eval, summarize  # noqa: E402
from gtp_env.model.strategy import agent_bounds, strategy_to_action  # noqa: E402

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


def _play(env, policy, seed: int) -> list[tuple]:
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


def test_adapter_replays_a_seeded_episode(env_v0, adapter):
    runs = {}
    for key, seed in (("first", 0), ("again", 0), ("other", 1)):
        trace = _play(env_v0, adapter, seed)
        plans = [d.v_plan.tolist() for d in adapter.decisions]
        assert len(plans) == len(trace)  # one decision per step, this episode only
        runs[key] = (trace, plans, [[t.approach for t in d.threats] for d in adapter.decisions])
    assert runs["again"] == runs["first"]
    assert runs["other"][0] != runs["first"][0]


def test_random_policy_is_seeded(env_v0):
    policy = RandomPolicy()
    assert _play(env_v0, policy, 4) == _play(env_v0, policy, 4)

    def draws(seed):
        env_v0.reset(seed=0)
        policy.reset(seed=seed)
        return [policy.act(env_v0) for _ in range(30)]

    assert draws(1) == draws(1) and draws(1) != draws(2)
    assert set(draws(1)) == set(range(env_v0.action_space.n))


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


class RecklessAgent:
    """Always asks for full speed without a stop, whatever the other car does."""

    def reset(self, seed=None):
        pass

    def act(self, observation, info):
        scene = info["state"]
        low, high = agent_bounds(scene.config, "ego")
        go = scene.nominal("ego")
        go[4] = high[4]
        return strategy_to_action(go, low, high)


def _reckless_decision(env, shield: bool | None, cars) -> tuple:
    _scene(env, 25.0, 9.0, cars=cars)
    kwargs = {} if shield is None else {"shield": shield}
    adapter = HighwayAdapter(agent=RecklessAgent(), **kwargs)
    adapter.reset(seed=0)
    action = adapter.act(env)
    return adapter, action


def test_shield_overrules_a_plan_that_runs_into_the_oncoming_car(env_v0):
    """The oncoming car reaches the conflict when a full-speed ego would (docs/highway.md)."""
    idx = env_v0.unwrapped.action_type.actions_indexes
    oncoming = [(2, 0, 22.0, 9.0)]
    adapter, action = _reckless_decision(env_v0, None, oncoming)  # the shield is on by default
    d = adapter.last
    agent_plan = next(c for c in d.candidates if c.source == "agent")
    assert min(agent_plan.separation) < adapter.margin  # the agent's plan overlaps the car
    plan = d.candidates[d.chosen]
    assert d.shielded and plan.source == "yield" and plan.safe(adapter.margin)
    assert plan.v.min() < 0.5 and action == idx["SLOWER"]
    # unshielded, the same decision drives the agent's plan: on at full speed
    adapter, action = _reckless_decision(env_v0, False, oncoming)
    d = adapter.last
    plan = d.candidates[d.chosen]
    assert not d.shielded and plan.source == "agent" and min(plan.separation) < adapter.margin
    assert plan.v.min() > 8.5 and action in (idx["IDLE"], idx["FASTER"])


def test_shield_lets_a_safe_plan_through(env_v0):
    adapter, action = _reckless_decision(env_v0, True, [])
    d = adapter.last
    assert not d.shielded and d.candidates[d.chosen].source == "agent"
    assert action != env_v0.unwrapped.action_type.actions_indexes["SLOWER"]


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


class ScriptedEnv:
    """A stand-in for highway-env: 1 s steps; a crash and an arrival at chosen steps.

    Reward 0.5 a step, -5 on the crash step, +1 on the arrival step; truncated at
    ``duration``. The crash and the arrival both terminate, as in highway-env.
    """

    def __init__(self, duration=4, crash_at=None, arrive_at=None):
        self.duration, self.crash_at, self.arrive_at = duration, crash_at, arrive_at
        self.seeds, self.time, self.k = [], 0.0, 0
        self.action_space = None

    @property
    def unwrapped(self):
        return self

    def reset(self, seed=None, options=None):
        self.seeds.append(seed)
        self.time, self.k = 0.0, 0
        return None, {}

    def step(self, action):
        self.k += 1
        self.time = float(self.k)
        crashed = self.k == self.crash_at
        arrived = self.arrive_at is not None and self.k >= self.arrive_at
        reward = 0.5 - 5.5 * crashed + 0.5 * arrived
        info = {"crashed": crashed, "rewards": {"arrived_reward": float(arrived)}}
        return None, reward, crashed or arrived, self.time >= self.duration, info


class ScriptedPolicy:
    """Records its seeds; its decisions are shielded every other step."""

    def __init__(self):
        self.seeds, self.decisions = [], []

    def reset(self, seed=None):
        self.seeds.append(seed)
        self.decisions = []

    def act(self, env):
        self.decisions.append(SimpleNamespace(shielded=len(self.decisions) % 2 == 0))
        return 0


def _row(**env_kwargs):
    env, policy = ScriptedEnv(**env_kwargs), ScriptedPolicy()
    row = play_episode(env, policy, seed=7)
    assert env.seeds == [7] and policy.seeds == [7]
    assert len(row.pop("_decisions")) == row["steps"]
    return row


OUTCOME = ("success", "crashed", "arrived", "timeout")


def test_play_episode_counts_a_crash_as_a_crash():
    row = _row(crash_at=2)
    assert {k: row[k] for k in OUTCOME} == {
        "success": False, "crashed": True, "arrived": False, "timeout": False,
    }  # fmt: skip
    assert (row["steps"], row["time"], row["return"]) == (2, 2.0, -4.5)
    assert math.isnan(row["time_to_arrive"]) and row["shield_rate"] == 0.5


def test_play_episode_outcomes_of_an_arrival_and_a_timeout():
    arrived = _row(arrive_at=3)
    assert {k: arrived[k] for k in OUTCOME} == {
        "success": True, "crashed": False, "arrived": True, "timeout": False,
    }  # fmt: skip
    assert (arrived["steps"], arrived["time_to_arrive"], arrived["return"]) == (3, 3.0, 2.0)
    timeout = _row(duration=4)
    assert {k: timeout[k] for k in OUTCOME} == {
        "success": False, "crashed": False, "arrived": False, "timeout": True,
    }  # fmt: skip
    assert (timeout["steps"], timeout["time"], timeout["return"]) == (4, 4.0, 2.0)
    assert math.isnan(timeout["time_to_arrive"])
    # a crash on the step it arrives is no success, and has no time to arrive
    both = _row(crash_at=2, arrive_at=2)
    assert {k: both[k] for k in OUTCOME} == {
        "success": False, "crashed": True, "arrived": True, "timeout": False,
    }  # fmt: skip
    assert math.isnan(both["time_to_arrive"])


def test_summary_rates_of_known_outcomes():
    crashes = summarize("crashy", [_row(crash_at=2), _row(crash_at=1)], [0.001, 0.003])
    assert (crashes["crash_rate"], crashes["success_rate"], crashes["timeout_rate"]) == (1, 0, 0)
    assert crashes["crash_se"] == 0.0 and crashes["arrived"] == 0
    assert crashes["decision_ms_median"] == pytest.approx(2.0)
    rows = [_row(crash_at=2), _row(arrive_at=3), _row(duration=4), _row(duration=4)]
    s = summarize("mixed", rows, [0.001, 0.002, 0.004])
    rates = (s["success_rate"], s["crash_rate"], s["timeout_rate"])
    assert s["episodes"] == 4 and rates == (0.25, 0.25, 0.5)
    assert s["success_se"] == pytest.approx(math.sqrt(0.25 * 0.75 / 4))
    assert s["return_mean"] == pytest.approx(0.375)
    assert s["return_std"] == pytest.approx(np.std([-4.5, 2.0, 2.0, 2.0], ddof=1))
    assert (s["arrived"], s["arrive_time_mean"], s["arrive_time_std"]) == (1, 3.0, 0.0)
    assert s["decision_ms_median"] == pytest.approx(2.0)


class _Staged(gym.Wrapper):
    """highway-env's intersection reset to a hand-made scene (see ``_scene``)."""

    def __init__(self, env, before, cars=()):
        super().__init__(env)
        self.before, self.cars = before, cars

    def reset(self, *, seed=None, options=None):
        _scene(self.env, self.before, 9.0, cars=self.cars)
        return None, {}


@pytest.mark.parametrize(
    "before, cars, duration, outcome",
    [
        (10.0, [(2, 0, 8.0, 9.0)], 6, "crashed"),  # the oncoming car hits the turning ego
        (5.0, [], 8, "success"),
        (10.0, [], 4, "timeout"),
    ],
)
def test_play_episode_reads_highway_envs_outcome(before, cars, duration, outcome):
    env = make_highway_env("intersection-v0", config={"duration": duration})
    try:
        row = play_episode(_Staged(env, before, cars), ConstantSpeedPolicy(), seed=0)
    finally:
        env.close()
    assert [k for k in ("success", "crashed", "timeout") if row[k]] == [outcome]
    if outcome == "crashed":
        assert row["steps"] < duration and row["return"] < 0
    if outcome == "success":
        assert row["time_to_arrive"] == row["time"] and row["steps"] < duration


def test_run_highway_eval_writes_the_table(tmp_path):
    res = run_highway_eval(episodes=2, seed=5, policies="constant,random", out=tmp_path,
                           progress=False, env_config=SHORT)  # fmt: skip
    assert [s["policy"] for s in res.summary] == ["constant", "random"]
    assert [(r["policy"], r["episode"], r["seed"]) for r in res.rows] == [
        ("constant", 0, 5), ("constant", 1, 6), ("random", 0, 5), ("random", 1, 6),
    ]  # fmt: skip
    # 3 s is too short to reach the exit, and nobody crashes on these seeds: timeouts
    assert all(r["timeout"] and r["steps"] == 3 for r in res.rows)
    for s in res.summary:  # each policy's summary is that of its own episodes
        mine = [r["return"] for r in res.rows if r["policy"] == s["policy"]]
        assert s["return_mean"] == pytest.approx(np.mean(mine))
        assert (s["timeout_rate"], s["arrived"]) == (1.0, 0)
    # IDLE holds the top target speed (9 m/s): highway-env's full speed reward, 1 a step
    assert res.summary[0]["return_mean"] == 3.0
    table = (tmp_path / "highway_eval.md").read_text()
    assert (
        "| constant | 2 | 0.00 +- 0.00 | 0.00 +- 0.00 | 1.00 | 3.00 +- 0.00 | n/a (n=0) |" in table
    )
    assert "| random | 2 |" in table
    with (tmp_path / "highway_eval.csv").open() as fh:
        written = list(csv.DictReader(fh))
    assert [r["policy"] for r in written] == ["constant", "random"]
    for w, s in zip(written, res.summary, strict=True):
        assert float(w["return_mean"]) == pytest.approx(s["return_mean"])
        assert float(w["timeout_rate"]) == s["timeout_rate"]
    with (tmp_path / "highway_eval_episodes.csv").open() as fh:
        episodes = list(csv.DictReader(fh))
    assert [(r["seed"], r["timeout"], float(r["return"])) for r in episodes] == [
        (str(r["seed"]), "1", r["return"]) for r in res.rows
    ]
    assert (tmp_path / "run.json").exists()
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_main_prints_the_table(tmp_path, capsys):
    code = main(["--episodes", "1", "--policies", "constant", "--duration", "2", "--out",
                 str(tmp_path), "--no-progress"])  # fmt: skip
    assert code == 0
    assert "| constant | 1 |" in capsys.readouterr().out


def test_unknown_policy_is_refused():
    with pytest.raises(ValueError, match="unknown policies"):
        run_highway_eval(episodes=1, policies=["nope"], progress=False)
