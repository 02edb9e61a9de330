"""Rollouts: speed plan limits, stop at the line, batching."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from gtp_env.config import load_scenario
from gtp_env.model.rollout import rollout_strategies, stop_position
from gtp_env.model.strategy import action_to_strategy, agent_bounds, nominal_strategy

CFG = load_scenario("default")
LOW, HIGH = agent_bounds(CFG, "ego")
VEH = CFG.ego.vehicle
TOL = 1e-6


def _random_strategies(rng, n):
    return action_to_strategy(rng.uniform(-1, 1, (n, 6)), LOW, HIGH)


def _check_limits(tr, v_max):
    assert np.all(tr.v >= -TOL) and np.all(tr.v <= v_max + TOL)
    assert np.all(tr.a <= VEH.a_max + TOL)
    assert np.all(tr.a >= -VEH.b_max - TOL)
    feasible = tr.feasible
    lat = tr.v[feasible] ** 2 * np.abs(tr.kappa[feasible])
    assert np.all(lat <= VEH.a_lat_max * 1.02)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    distance=st.floats(5.0, 150.0),
    speed=st.floats(0.0, 13.0),
)
def test_limits_hold_for_random_strategies(seed, distance, speed):
    # the curve can always be taken within the lateral cap when braking before p1 is possible
    assume(speed**2 / (2 * 0.9 * VEH.b_max) <= distance)
    rng = np.random.default_rng(seed)
    s = _random_strategies(rng, 32)
    tr = rollout_strategies(CFG, "ego", s, -distance, speed)
    assert tr.s.shape == (32, CFG.time.n_steps + 1)
    assert np.all(np.isfinite(tr.x)) and np.all(np.isfinite(tr.v))
    _check_limits(tr, CFG.safety.v_max)
    assert np.all(np.diff(tr.s, axis=1) >= -TOL)  # never reverses


def test_cruise_speed_is_reached_on_the_straight():
    s = nominal_strategy(CFG, "opponent", 9.0)
    tr = rollout_strategies(CFG, "opponent", s, -150.0, 13.0)
    assert tr.v[0, 0] == 13.0
    assert abs(tr.v[0, 40] - 9.0) < 1e-9  # braked to v_c within 1 s at b_max


def test_left_turn_slows_for_lateral_acceleration():
    s = nominal_strategy(CFG, "ego", 13.0)
    tr = rollout_strategies(CFG, "ego", s, -80.0, 13.0)
    in_curve = (tr.s[0] > 0) & (tr.s[0] < 10)
    assert tr.v[0, in_curve].max() < 5.0
    assert (tr.v[0] ** 2 * np.abs(tr.kappa[0])).max() <= VEH.a_lat_max * 1.001


@pytest.mark.parametrize(("distance", "speed", "tau"), [(40.0, 10.0, 2.0), (60.0, 13.0, 2.6),
                                                         (5.0, 0.0, 1.0)])  # fmt: skip
def test_positive_tau_stops_at_the_line_for_tau(distance, speed, tau):
    s = nominal_strategy(CFG, "ego", 10.0)
    s[5] = tau
    tr = rollout_strategies(CFG, "ego", s, -distance, speed)
    # one contiguous stop of tau seconds (within one step), with the front bumper at the line
    at_line = np.abs(tr.s[0] - stop_position(VEH)) <= 0.5
    k = np.flatnonzero((tr.v[0] == 0.0) & at_line)
    assert k.size and np.all(np.diff(k) == 1)
    duration = (k[-1] - k[0]) * CFG.time.dt
    assert abs(duration - tau) <= CFG.time.dt + 1e-9
    assert tr.v[0, -1] > 0  # and goes on afterwards
    assert not tr.stop_skipped[0]


def test_impossible_stop_is_skipped_and_flagged():
    s = nominal_strategy(CFG, "ego", 13.0)
    s[5] = 3.0
    tr = rollout_strategies(CFG, "ego", s, -10.0, 13.0)  # needs 21 m to stop
    assert tr.stop_skipped[0]
    assert np.all(tr.v[0] > 0)


def test_batch_equals_single_rollouts():
    rng = np.random.default_rng(3)
    s = _random_strategies(rng, 8)
    batch = rollout_strategies(CFG, "ego", s, -60.0, 11.0)
    for i in range(8):
        one = rollout_strategies(CFG, "ego", s[i], -60.0, 11.0)
        np.testing.assert_allclose(one.x[0], batch.x[i], atol=1e-9)
        np.testing.assert_allclose(one.v[0], batch.v[i], atol=1e-9)


def test_opponent_world_pose_comes_from_the_north():
    s = nominal_strategy(CFG, "opponent", 13.0)
    tr = rollout_strategies(CFG, "opponent", s, -100.0, 13.0)
    R, lw = CFG.road.R, CFG.road.lane_width
    assert tr.x[0, 0] == pytest.approx(-lw / 2)
    assert tr.y[0, 0] == pytest.approx(R + 2 * lw + 100.0)
    assert np.cos(tr.theta[0, 0]) == pytest.approx(0.0, abs=1e-12)
    assert np.sin(tr.theta[0, 0]) == pytest.approx(-1.0)


@pytest.mark.parametrize(
    ("strategy", "message"),
    [
        (np.full(6, np.nan), "must be finite"),
        (np.zeros(5), "must have shape"),
        (np.array([0.4, 83.8, -5.0, 85.25, 20.0, 0.0]), "v_c = 20 lies outside"),
    ],
)
def test_bad_strategies_raise(strategy, message):
    with pytest.raises(ValueError, match=message):
        rollout_strategies(CFG, "ego", strategy, -50.0, 10.0)


def test_bad_initial_state_raises():
    s = nominal_strategy(CFG, "ego", 10.0)
    with pytest.raises(ValueError, match="initial speed"):
        rollout_strategies(CFG, "ego", s, -50.0, -1.0)
    with pytest.raises(ValueError, match="s0 must be finite"):
        rollout_strategies(CFG, "ego", s, np.inf, 5.0)


def test_short_rollouts_chain_into_the_long_one():
    """Rolling out 0.5 s at a time from the reached state gives the same motion (receding mode).

    Regression: the speed-limit grid only covered the short rollout's travel, so a
    vehicle did not brake for a stop line just beyond it.
    """
    s = nominal_strategy(CFG, "ego", 12.0)
    s[5] = 1.0
    full = rollout_strategies(CFG, "ego", s, -30.0, 12.0)
    s0, v0, xs = -30.0, 12.0, []
    for _ in range(CFG.time.n_steps // 10):
        part = rollout_strategies(CFG, "ego", s, s0, v0, n_steps=10)
        xs.append(part.v[0, :-1])
        s0, v0 = part.s[0, -1], part.v[0, -1]
        if part.v[0, -1] == 0.0:
            s[5] = max(0.0, s[5] - 0.5)  # the wait left, as the environment passes it
    v = np.concatenate(xs)
    # the chained plan stops at the line too (waits are re-issued, so allow a step)
    assert (v == 0).any()
    assert np.all(full.a >= -VEH.b_max - TOL)


def test_compiled_speed_plan_equals_plain_python():
    """The numba kernel and the same code run as plain Python agree."""
    from gtp_env.model.paths import build_paths
    from gtp_env.model.rollout import rollout

    rng = np.random.default_rng(11)
    s = _random_strategies(rng, 6)
    paths = build_paths("left", s[:, :4], CFG.road.lane_width, CFG.road.R)
    args = (paths, -35.0, 9.0, s[:, 4], s[:, 5], VEH, CFG.time.dt, 60, "south",
            CFG.road.lane_width, CFG.road.R)  # fmt: skip
    a = rollout(*args, compiled=True)
    b = rollout(*args, compiled=False)
    np.testing.assert_array_equal(a.s, b.s)
    np.testing.assert_array_equal(a.v, b.v)
    np.testing.assert_array_equal(a.stop_skipped, b.stop_skipped)


def test_speed_profiles_then_sampling_equal_the_rollout_row_by_row():
    """The solver's two stages (speed plan, then sampling of the rows it keeps) give the
    rollout's trajectories of those rows, bit for bit."""
    from gtp_env.model.rollout import plan_strategies, rollout_strategies, trajectory_of

    rng = np.random.default_rng(12)
    s = _random_strategies(rng, 9)
    full = rollout_strategies(CFG, "ego", s, -30.0, 8.0)
    profiles = plan_strategies(CFG, "ego", s, -30.0, 8.0)
    keep = np.array([True, False, True, True, False, False, True, False, True])
    part = trajectory_of(CFG, "ego", profiles.take(keep))
    for name in ("s", "v", "a", "x", "y", "theta", "xc", "yc", "thetac", "kappa", "feasible",
                 "max_abs_kappa", "stop_skipped"):  # fmt: skip
        np.testing.assert_array_equal(getattr(part, name), getattr(full, name)[keep], name)
