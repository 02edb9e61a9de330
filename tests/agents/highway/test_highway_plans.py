"""The plans highway-env's actions drive exactly (agents/highway/plans.py) and the diagnosis
of the ego's waits (agents/highway/adapter.py, issue 21)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("highway_env")

from agents.highway import action_sequences, make_highway_env  # noqa: E402

T = np.arange(0, 241) * 0.05


@pytest.mark.parametrize("speed", [9.0, 4.0, 0.0])
def test_meta_sequences_predict_highway_env_s_own_speed_response(env_v0, stage, speed):
    """Each sequence's profile is what highway-env does with its actions, to rounding."""
    u = stage(env_v0, 40.0, speed)
    cands = action_sequences(u, T, 0.0, 3.0, 10.0)
    assert len(cands) == 81 and {c.source for c in cands} == {"sequence"}
    names = {i: n for n, i in u.action_type.actions_indexes.items()}
    seen = set()
    for c in cands:
        if c.first in seen:
            continue
        seen.add(c.first)
        u = stage(env_v0, 40.0, speed)
        x0 = u.vehicle.position.copy()
        env_v0.step(int(c.first))
        ego = env_v0.unwrapped.vehicle
        assert ego.speed == pytest.approx(float(np.interp(1.0, c.t, c.v)), abs=1e-9), names[c.first]
        moved = float(np.linalg.norm(ego.position - x0))
        assert moved == pytest.approx(float(np.interp(1.0, c.t, c.s_hw)), abs=0.05)
    assert len(seen) == 3


def test_accel_sequences_stop_at_rest_instead_of_reversing():
    env = make_highway_env("intersection-v1", config={"duration": 3})
    try:
        env.reset(seed=0)
        u = env.unwrapped
        u.vehicle.speed = 2.0
        cands = action_sequences(u, T, -10.0, 3.0, 10.0)
        assert len(cands) == 36
        assert min(c.first for c in cands) == pytest.approx(-2.0)  # -5 clipped: stops in 1 s
        assert all(c.v.min() >= -1e-12 for c in cands)
        assert all(np.all(np.diff(c.s_hw) >= -1e-12) for c in cands)
    finally:
        env.close()


def test_accel_sequences_keep_to_the_speed_limit():
    """Issue 21: held accelerations took the -v1 ego to 22 m/s through the turn."""
    env = make_highway_env("intersection-v1", config={"duration": 3})
    try:
        env.reset(seed=0)
        u = env.unwrapped
        u.vehicle.speed = 8.5
        cands = action_sequences(u, T, -10.0, 3.0, 10.0)
        assert max(c.v.max() for c in cands) == pytest.approx(10.0)
        assert max(c.first for c in cands) == pytest.approx(1.5)  # 3 m/s^2 clipped to the limit
    finally:
        env.close()


def test_the_diagnosis_names_the_car_the_ego_waited_for(env_v0, adapter, stage):
    """An oncoming car that reaches the conflict when the ego would: the ego waits for it."""
    stage(env_v0, 25.0, 9.0, cars=[(2, 0, 22.0, 9.0)])
    adapter.reset(seed=0)
    for _ in range(3):
        env_v0.step(adapter.act(env_v0))
    waits = [d for d in adapter.decisions if d.waiting]
    assert waits and all(d.held_by is not None for d in waits)
    assert {d.held_by.approach for d in waits} == {"north"}
    diag = adapter.diagnosis()
    assert diag["wait_s"] >= 1.0
    assert diag["wait_for"].startswith("north-straight#")
    assert diag["wait_priority"] == 1 and diag["wait_by"] in ("game", "shield")
    assert 0.0 <= diag["wait_ttc"] < 5.0


def test_no_wait_on_an_empty_road(env_v0, adapter, stage):
    stage(env_v0, 25.0, 9.0)
    adapter.reset(seed=0)
    env_v0.step(adapter.act(env_v0))
    diag = adapter.diagnosis()
    assert diag["wait_s"] == 0.0 and diag["wait_for"] == "" and math.isnan(diag["wait_ttc"])


@pytest.mark.parametrize("mode", ["free", "now"])
def test_idm_prediction_follows_highway_env_s_own_car(env_v0, stage, mode):
    """The threat model's IDM prediction (agents/highway/predict.py) against highway-env
    itself: a lone car keeps its target speed; a car behind a slower one closes up by IDM."""
    from agents.highway.predict import idm_arc_lengths

    u = stage(env_v0, 90.0, 0.0, cars=[(1, 3, 60.0, 6.0), (1, 3, 45.0, 3.0)])
    car, front = u.road.vehicles[1], u.road.vehicles[2]
    car.target_speed = 9.0
    t = np.arange(0, 41) * 0.05
    lane = car.lane
    x0 = lane.local_coordinates(car.position)[0]
    pred = idm_arc_lengths(u.road, car, 0.0, t, mode)
    for _ in range(2):
        env_v0.step(u.action_type.actions_indexes["IDLE"])
    moved = lane.local_coordinates(car.position)[0] - x0
    if mode == "now":  # behind the slower car, as highway-env drives it
        assert moved == pytest.approx(float(pred[-1]), abs=0.3)
        assert moved < 9.0 * 2.0 - 2.0
    else:  # the road ahead clear: the earliest it can be there, so never behind the car
        assert float(pred[-1]) >= moved - 1e-6
    assert front.speed < car.target_speed
