"""An independent oracle for the speed plan: its constraints checked on property-drawn plans.

The compiled speed plan (:mod:`gtp_env.kernels.speed`) is elsewhere compared with the same
source run uncompiled; a bug in that source would pass. Here a constraint checker written
from DESIGN.md section 5, not from the kernel, holds every rolled-out trajectory
(:func:`gtp_env.model.rollout.rollout_strategies`) of hypothesis-drawn strategies and
starts to the plan's promises, at every sample:

- the arc length never decreases and advances by the trapezoid of the speeds;
- the speed stays in ``[0, max(v0, v_c)]``, and at most ``v_c`` once it got there;
- accelerations lie within ``[-b_max, a_max]``;
- the lateral acceleration ``v^2 |kappa(s)|`` stays within ``a_lat_max``, ``kappa``
  evaluated here from the path's clothoid segments, wherever the start allows it (the
  vehicle can brake for every curve ahead at the planned ``0.9 b_max``);
- a wait ``tau > 0`` that can be made (``v0^2 / (2 b_max)`` within reach of the line)
  stops the vehicle with its front bumper 0.5 m (``STOP_MARGIN``) to 1.5 m
  (``+ STOP_REACH``) before the line, never past it before the wait, at rest for ``tau``
  (to one step) and then on if ``v_c > 0``; one that cannot is flagged skipped;
- without a wait and with ``v_c > 0``, a moving vehicle never stops.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gtp_env.config import load_scenario
from gtp_env.model.rollout import (
    BRAKE_MARGIN,
    DS,
    STOP_MARGIN,
    STOP_REACH,
    plan_strategies,
    trajectory_of,
)
from gtp_env.model.strategy import TAU, V_C, agent_bounds

CFG = load_scenario("default")
DT = CFG.time.dt
EPS = 1e-9
"""Tolerance of lengths and times [m, s]."""
V_TOL = 1e-6
"""Tolerance of speed limits [m/s]: the plan works in squared speeds, whose rounding near
``2 b s`` (about 1e-13 m^2/s^2) moves a speed of 1e-6 m/s by about 1%."""


def curvature_at(paths, row: int, s: np.ndarray) -> np.ndarray:
    """Path curvature at arc lengths ``s`` [1/m], from the clothoid segments alone:
    ``kappa0 + dk * sigma`` on the last non-empty segment starting at or before ``s``
    (``sigma`` clamped onto it, so straight before the path and after its end)."""
    start, k0, dk, length = (a[row] for a in (paths.seg_start, paths.kappa0, paths.dk,
                                              paths.length))  # fmt: skip
    keep = np.flatnonzero(length > 0.0)
    s = np.asarray(s, dtype=float)
    seg = keep[np.clip(np.searchsorted(start[keep], s, side="right") - 1, 0, None)]
    sigma = np.clip(s - start[seg], 0.0, length[seg])
    return k0[seg] + dk[seg] * sigma


def curves_allow(paths, row: int, s0: float, v0: float, vehicle, b_plan: float) -> bool:
    """Whether a vehicle at ``(s0, v0)`` can brake at ``b_plan`` for every curve ahead:
    ``v0^2 <= a_lat / |kappa(s)| + 2 b_plan (s - s0)`` on a 0.05 m grid of the path."""
    s_end = paths.seg_start[row, -1] + paths.length[row, -1]
    s = np.arange(s0, max(s_end, s0 + 0.05), 0.05)
    kap = np.abs(curvature_at(paths, row, s))
    room = vehicle.a_lat_max / np.maximum(kap, 1e-300) + 2.0 * b_plan * (s - s0)
    return bool((v0 * v0 <= room + EPS).all())


STOP_OVERSHOOT = DS + 0.05
"""How far past its stop position a planned stop may come to rest [m]: the plan reads its
speed limit from the grid cell at or behind the vehicle (``DS`` = 0.25 m), plus the travel
of the last braking steps. Measured: 0.04-0.30 m past it, median 0.28 m (front bumper
0.20-0.46 m before the line), on 4,237 random plannable stops (benchmarks/stop_landing.py)."""


def check_plan(tr, paths, row: int, s0: float, v0: float, v_c: float, tau: float, vehicle):
    """Every constraint of the module docstring on row ``row``; raises AssertionError."""
    s, v = tr.s[row], tr.v[row]
    T = s.shape[0]
    where = f"row {row}, s0 {s0}, v0 {v0}, v_c {v_c}, tau {tau}"
    b_plan = BRAKE_MARGIN * vehicle.b_max
    # -- integration: arc length monotone, the trapezoid of the speeds
    ds = np.diff(s)
    assert (ds >= -EPS).all(), f"{where}: arc length decreases"
    np.testing.assert_allclose(ds, 0.5 * (v[1:] + v[:-1]) * DT, rtol=0, atol=1e-9, err_msg=where)
    # -- speed limits and accelerations
    assert (v >= 0.0).all(), where
    assert (v <= max(v0, v_c) + V_TOL).all(), f"{where}: above max(v0, v_c)"
    reached = np.flatnonzero(v <= v_c + V_TOL)
    if reached.size:
        assert (v[reached[0] :] <= v_c + V_TOL).all(), f"{where}: back above v_c"
    acc = np.diff(v) / DT
    assert (acc <= vehicle.a_max + 1e-6).all(), f"{where}: acceleration {acc.max()}"
    assert (acc >= -vehicle.b_max - 1e-6).all(), f"{where}: braking {acc.min()}"
    # -- lateral acceleration at every sample, where the start allows it
    if curves_allow(paths, row, s0, v0, vehicle, b_plan):
        lat = v**2 * np.abs(curvature_at(paths, row, s))
        k = int(np.argmax(lat))
        assert lat[k] <= vehicle.a_lat_max + 1e-6, f"{where}: v^2 kappa {lat[k]} at t = {k * DT}"
    # -- the stop at the line: front bumper STOP_MARGIN before it (s = 0 at the line)
    s_stop = -0.5 * vehicle.length - STOP_MARGIN
    if tau > 0:
        can = s0 <= s_stop + STOP_REACH and v0 * v0 / (2.0 * vehicle.b_max) <= (
            s_stop + STOP_REACH - s0
        )
        assert bool(tr.stop_skipped[row]) == (not can), f"{where}: stop_skipped"
    at_rest = np.flatnonzero(v[1:] == 0.0) + 1  # stopped (a start at rest is no stop)
    if v_c > 0:  # at rest only at the line (not before it)
        assert (s[at_rest] >= s_stop - STOP_REACH - EPS).all(), f"{where}: stopped before the line"
    if tau > 0 and can:
        rest = at_rest[s[at_rest] >= s_stop - STOP_REACH - EPS]
        if not rest.size:  # it does not reach the line within the horizon
            assert s[-1] < s_stop + STOP_REACH, f"{where}: never stops"
            return
        first = rest[0]
        # within STOP_REACH of the stop position; a stop plannable at b_plan within
        # STOP_OVERSHOOT past it
        plannable = v0 * v0 / (2.0 * b_plan) <= s_stop - s0
        past = STOP_OVERSHOOT if plannable else STOP_REACH
        assert s_stop - STOP_REACH - EPS <= s[first] <= s_stop + past + EPS, (
            f"{where}: stopped at s = {s[first]}, expected within [{s_stop - STOP_REACH}, "
            f"{s_stop + past}] (stop position {s_stop}: front bumper {STOP_MARGIN} m before "
            "the line)"
        )
        end = first
        while end + 1 < T and v[end + 1] == 0.0:
            end += 1
        held = (end - first) * DT
        if end + 1 < T:  # it moved on within the horizon
            assert v_c > 0, f"{where}: moved on with v_c = 0"
            assert tau - EPS <= held <= tau + DT + EPS, f"{where}: held {held} s"
        elif v_c > 0:
            assert held >= min(tau, (T - 1 - first) * DT) - EPS, f"{where}: held {held} s"
    elif tau == 0 and v_c > 0 and v0 > 0:
        assert (v > 0.0).all(), f"{where}: stopped without a wait"


@settings(max_examples=200, deadline=None)
@given(
    agent=st.sampled_from(["ego", "opponent"]),
    action=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
    distance=st.floats(0.0, 120.0) | st.floats(-2.0, 15.0),
    v0=st.floats(0.0, 13.0) | st.just(0.0),
    v_c=st.floats(0.0, 13.0).map(lambda x: round(x, 6)) | st.sampled_from([0.0, 0.3]),
    tau=st.just(0.0) | st.floats(0.05, 6.0),
)
def test_speed_plan_meets_its_constraints(agent, action, distance, v0, v_c, tau):
    """Drawn strategies (any waypoints in the box, feasible or not), starts from past the
    line to 120 m before it, cruise speeds (to 1e-6 m/s: a subnormal v_c squares to 0)
    and waits: every constraint holds."""
    lo, hi = agent_bounds(CFG, agent)
    strategy = lo + (np.asarray(action) + 1.0) / 2.0 * (hi - lo)
    strategy[V_C], strategy[TAU] = v_c, tau
    vehicle = CFG.player(agent).vehicle
    s0 = -distance
    plan = plan_strategies(CFG, agent, strategy[None], s0, v0)
    tr = trajectory_of(CFG, agent, plan)
    check_plan(tr, plan.paths, 0, s0, v0, v_c, tau, vehicle)
    # the rollout's curvature is the path's at the reached arc length
    np.testing.assert_allclose(tr.kappa[0], curvature_at(plan.paths, 0, tr.s[0]), atol=1e-9)


def _rolled(strategy, s0, v0, cfg=CFG):
    plan = plan_strategies(cfg, "ego", np.array([strategy]), s0, v0)
    return trajectory_of(cfg, "ego", plan), plan.paths


@pytest.mark.parametrize(
    ("what", "match"),
    [("acceleration", "acceleration"), ("lateral", "v\\^2 kappa"), ("stop place", "stopped at"),
     ("wait", "held"), ("no stop", "never stops"), ("cruise", "above")],
)  # fmt: skip
def test_checker_rejects_broken_plans(what, match):
    """The checker is not vacuous: each broken plan (consistent in itself, so only the
    constraint named fails) is rejected for its own reason."""
    nominal = [0.4, 83.8, -5.0, 85.25]
    veh = CFG.ego.vehicle
    tr, paths = _rolled([*nominal, 13.0, 2.0], -60.0, 6.0)
    check_plan(tr, paths, 0, -60.0, 6.0, 13.0, 2.0, veh)  # the plan itself passes
    args = (-60.0, 6.0, 13.0, 2.0)
    if what == "acceleration":  # 0.2 m/s more from step 5 on (4 m/s^2 in one step)
        v = tr.v.copy()
        v[0, 5:] = np.minimum(v[0, 5:] + 0.2, 13.0)
        s_ = np.concatenate(
            [[tr.s[0, 0]], tr.s[0, 0] + np.cumsum(0.5 * (v[0, 1:] + v[0, :-1]) * DT)]
        )
        tr = SimpleNamespace(s=s_[None], v=v, stop_skipped=tr.stop_skipped)
    elif what == "lateral":  # planned with twice the lateral-acceleration cap
        wide = load_scenario("default", ego={"vehicle": {"a_lat_max": 6.0}})
        tr, paths = _rolled([*nominal, 13.0, 0.0], -60.0, 6.0, wide)
        args = (-60.0, 6.0, 13.0, 0.0)
    elif what == "stop place":  # a 2 m shorter car stops with its centre 1 m further on
        short = load_scenario("default", ego={"vehicle": {"length": 1.9}})
        tr, paths = _rolled([*nominal, 13.0, 2.0], -60.0, 6.0, short)
    elif what == "wait":  # waits 3 s where 2 s were asked
        tr, paths = _rolled([*nominal, 13.0, 3.0], -60.0, 6.0)
    elif what == "no stop":  # asked to wait, drives on
        tr, paths = _rolled([*nominal, 13.0, 0.0], -60.0, 6.0)
    else:  # cruises at 13 m/s where 9 m/s were asked
        args = (-60.0, 6.0, 9.0, 2.0)
    with pytest.raises(AssertionError, match=match):
        check_plan(tr, paths, 0, *args, veh)
