"""The GTP-UDrive adapter (agents/highway/adapter.py) and its shield (shield.py)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("highway_env")

from agents.highway import HighwayAdapter  # noqa: E402
from gtp_env.model.strategy import TAU, V_C, agent_bounds, strategy_to_action  # noqa: E402


def test_adapter_replays_a_seeded_episode(env_v0, adapter, play):
    runs = {}
    for key, seed in (("first", 0), ("again", 0), ("other", 1)):
        trace = play(env_v0, adapter, seed)
        plans = [d.v_plan.tolist() for d in adapter.decisions]
        assert len(plans) == len(trace)  # one decision per step, this episode only
        runs[key] = (trace, plans, [[t.approach for t in d.threats] for d in adapter.decisions])
    assert runs["again"] == runs["first"]
    assert runs["other"][0] != runs["first"][0]


def test_adapter_yields_to_an_oncoming_car(env_v0, adapter, stage):
    """The oncoming car reaches the conflict when the ego would: the ego plans to let it pass."""
    stage(env_v0, 25.0, 9.0)
    adapter.reset(seed=0)
    adapter.act(env_v0)
    free = adapter.last.candidates[adapter.last.chosen]
    stage(env_v0, 25.0, 9.0, cars=[(2, 0, 22.0, 9.0)])
    adapter.reset(seed=0)
    adapter.act(env_v0)
    d = adapter.last
    plan = d.candidates[d.chosen]
    assert [t.approach for t in d.threats] == ["north"]
    assert plan.v[:61].mean() < free.v[:61].mean() - 1.0  # slower over the next 3 s
    # and comes to a stop, or slows to highway-env's middle speed (4.5 m/s) when a plan of
    # its actions then keeps the margin (0.25 s since issue 21) behind the car
    assert plan.v.min() < 5.0 and plan.safe(adapter.margin)
    # the agent's own equilibrium strategy: a lower cruise speed or a wait at the line
    assert d.strategies[0][TAU] > 0.0 or d.strategies[0][V_C] < 9.0


def test_adapter_lets_the_car_about_to_cross_pass_first(env_v0, adapter, stage):
    """The car crosses in front of the ego within a second: the ego does not speed up and
    keeps the margin behind it (since issue 21 it may roll on at 4.5 m/s instead of stopping,
    when that plan of highway-env actions keeps the margin)."""
    stage(env_v0, 8.0, 5.0, cars=[(2, 0, 5.0, 10.0)])
    adapter.reset(seed=0)
    action = adapter.act(env_v0)
    plan = adapter.last.candidates[adapter.last.chosen]
    assert plan.safe(adapter.margin)
    assert plan.v[:21].max() <= 5.0 + 1e-9  # no faster over the next second
    assert action != env_v0.unwrapped.action_type.actions_indexes["FASTER"]


class RecklessAgent:
    """Always asks for full speed without a stop, whatever the other car does."""

    def reset(self, seed=None):
        pass

    def act(self, observation, info):
        scene = info["scene"]
        low, high = agent_bounds(scene.config, "ego")
        go = scene.nominal("ego")
        go[V_C] = high[V_C]
        return strategy_to_action(go, low, high)


def _reckless_decision(env, stage, shield: bool | None, cars) -> tuple:
    stage(env, 25.0, 9.0, cars=cars)
    kwargs = {} if shield is None else {"shield": shield}
    adapter = HighwayAdapter(agent=RecklessAgent(), **kwargs)
    adapter.reset(seed=0)
    action = adapter.act(env)
    return adapter, action


def test_shield_overrules_a_plan_that_runs_into_the_oncoming_car(env_v0, stage):
    """The oncoming car reaches the conflict when a full-speed ego would (docs/highway.md)."""
    idx = env_v0.unwrapped.action_type.actions_indexes
    oncoming = [(2, 0, 22.0, 9.0)]
    adapter, action = _reckless_decision(env_v0, stage, None, oncoming)  # shield on by default
    d = adapter.last
    agent_plan = next(c for c in d.candidates if c.source == "agent")
    assert min(agent_plan.separation) < adapter.margin  # the agent's plan overlaps the car
    plan = d.candidates[d.chosen]
    assert d.shielded and plan.source in ("yield", "sequence") and plan.safe(adapter.margin)
    assert action != idx["FASTER"]
    # unshielded, the same decision drives the agent's plan: on at full speed
    adapter, action = _reckless_decision(env_v0, stage, False, oncoming)
    d = adapter.last
    plan = d.candidates[d.chosen]
    assert not d.shielded and plan.source == "agent" and min(plan.separation) < adapter.margin
    assert plan.v.min() > 8.5 and action in (idx["IDLE"], idx["FASTER"])


def test_shield_lets_a_safe_plan_through(env_v0, stage):
    adapter, action = _reckless_decision(env_v0, stage, True, [])
    d = adapter.last
    assert not d.shielded and d.candidates[d.chosen].source == "agent"
    assert action != env_v0.unwrapped.action_type.actions_indexes["SLOWER"]


def test_a_merging_car_gets_the_merge_margin(env_v0, stage):
    """A car turning right from the north into the ego's exit lane (issue 21): its predicted
    occupancy of the ego's strip is widened by ``merge_margin - margin`` on both sides; a
    crossing car's is not."""
    windows = {}
    for merge_margin in (0.25, 1.25):
        stage(env_v0, 25.0, 9.0, cars=[(2, 1, 30.0, 8.0), (1, 3, 40.0, 8.0)])
        adapter = HighwayAdapter(margin=0.25, merge_margin=merge_margin, bodies=None)
        adapter.reset(seed=0)
        adapter.act(env_v0)
        routes = [th.path.route for th in adapter.last.checked]
        windows[merge_margin] = dict(zip(routes, (st[0] for st in adapter._strips), strict=True))
    assert set(windows[0.25]) == {"right", "straight"}
    narrow, wide = windows[0.25]["right"], windows[1.25]["right"]
    assert wide[0] == pytest.approx(narrow[0] - 1.0) and wide[1] == pytest.approx(narrow[1] + 1.0)
    assert windows[1.25]["straight"] == windows[0.25]["straight"]


def test_a_smooth_speed_up_is_driven_by_the_sequence_that_tracks_it(env_v0, stage):
    """Issue 21: from 3 m/s on an empty road the plan speeds up at 3 m/s^2; IDLE's response
    over the next second is closer to it than FASTER's, but over three seconds the sequences
    that start with FASTER track it, so FASTER is sent."""
    idx = env_v0.unwrapped.action_type.actions_indexes
    actions = {}
    for sequences in (False, True):
        stage(env_v0, 10.0, 3.0)
        adapter = HighwayAdapter(sequences=sequences)
        adapter.reset(seed=0)
        actions[sequences] = adapter.act(env_v0)
        assert adapter.last.candidates[adapter.last.chosen].source in ("agent", "go")
    assert actions == {False: idx["IDLE"], True: idx["FASTER"]}


def test_a_faster_car_ahead_does_not_cap_the_plan_with_the_body_check(env_v0, stage):
    """Issue 21, fourth round: a car 12 m ahead at 8 m/s, the ego at 4.5 m/s. Its IDM asks
    the ego to slow down (the time gap), but the gap opens: with the body check (the car
    ahead in the shield) the plan is driven as it is; the third round's cap brakes."""
    plans = {}
    for cap in ("idm", "closing"):
        stage(env_v0, 30.0, 4.5, cars=[(0, 2, 18.0, 8.0)])
        adapter = HighwayAdapter(leader_cap=cap)
        adapter.reset(seed=0)
        adapter.act(env_v0)
        d = adapter.last
        c = d.candidates[d.chosen]
        assert d.leader_accel is not None and d.leader_accel < 0.0
        plans[cap] = (d.v_plan, np.interp(d.t, c.t, c.v), d.v_ego + d.leader_accel * d.t)
    v_plan, v_chosen, v_idm = plans["idm"]
    assert np.all(v_plan <= np.maximum(v_idm, 0.0) + 1e-9) and v_plan[-1] < v_chosen[-1]
    v_plan, v_chosen, _ = plans["closing"]
    assert np.array_equal(v_plan, v_chosen)


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="bodies"):
        HighwayAdapter(bodies="all")
    with pytest.raises(ValueError, match="threat_model"):
        HighwayAdapter(threat_model="idm")  # the body check needs the rollout
    with pytest.raises(ValueError, match="leader_cap"):
        HighwayAdapter(leader_cap="never")
