"""The shield's body check (agents/highway/footprint.py, issue 21, fourth round)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("highway_env")

from highway_env import utils as hw_utils  # noqa: E402

from agents.highway import highway_scenario, make_highway_env  # noqa: E402
from agents.highway.footprint import _time_gaps, boxes_overlap, footprints  # noqa: E402
from agents.highway.road import HighwayGeometry  # noqa: E402
from agents.highway.shield import strip_separation  # noqa: E402
from gtp_env.geometry import box_corners  # noqa: E402


@pytest.fixture(scope="module")
def geometry():
    env = make_highway_env("intersection-v0", config={"duration": 3})
    env.reset(seed=0)
    yield HighwayGeometry(env.unwrapped.road.network, highway_scenario())
    env.close()


def _still(pos, heading, n=31):
    """Rollout states of a car standing at ``pos`` with ``heading`` for ``n`` steps."""
    return [(None, 0.0, np.asarray(pos, dtype=float), 0.0, float(heading))] * n


def _polygon(p, h, length, width):
    c = box_corners(p[0], p[1], h, length, width)
    return np.vstack([c, c[:1]])


def test_boxes_overlap_agrees_with_highway_env_s_crash_test():
    """The vectorised separating-axis test gives the answer of highway-env's crash test
    (``are_polygons_intersecting``, at rest) on random boxes."""
    rng = np.random.default_rng(3)
    p1, p2 = rng.uniform(-4, 4, (400, 2)), rng.uniform(-4, 4, (400, 2))
    h1, h2 = rng.uniform(-np.pi, np.pi, 400), rng.uniform(-np.pi, np.pi, 400)
    ours = boxes_overlap(p1, h1, (5.0, 2.0), p2, h2, (5.5, 2.5))
    zero = np.zeros(2)
    theirs = [
        bool(
            hw_utils.are_polygons_intersecting(
                _polygon(p1[i], h1[i], 5.0, 2.0), _polygon(p2[i], h2[i], 5.5, 2.5), zero, zero
            )[0]
        )
        for i in range(400)
    ]
    assert ours.tolist() == theirs
    assert 50 < ours.sum() < 350  # both answers occur


def test_time_gaps_are_the_time_to_the_nearest_occupied_step():
    occ = np.zeros((5, 2), dtype=bool)
    occ[3, 0] = True
    gaps = _time_gaps(occ, np.arange(5) * 0.5)
    assert gaps[:, 0].tolist() == [1.5, 1.0, 0.5, 0.0, 0.5]
    assert np.isinf(gaps[:, 1]).all()


def test_a_body_at_an_angle_outside_the_strips_is_caught(geometry):
    """The geometry of held-out seed 5069, built here: a car at the end of its left turn
    from the east into the south exit lane, its body still 0.5 rad behind its lane's
    heading, and the ego standing 1.8 m past its stop line. The ego is not in that car's
    strip (it enters it at 2.4 m), so the strips see no conflict; the bodies touch."""
    ego, car = geometry.route(0, 1), geometry.route(3, 0)
    cf = geometry.conflict(ego, car)
    s_ego = 1.8
    assert s_ego < cf.hw_ego
    t = np.linspace(0.0, 2.0, 41)
    standing = np.full_like(t, s_ego)
    strip = ((0.0, np.inf), cf.hw_ego, cf.hw_ego_clear)
    assert strip_separation(strip, t, standing) == np.inf
    pos, heading = car.position_heading(17.25)
    times = np.arange(31) / 15.0
    angled = footprints(ego, s_ego, times, {1: _still(pos, heading + 0.5)})
    assert angled[1].separation(t, standing) == 0.0
    along = footprints(ego, s_ego, times, {1: _still(pos, heading)})
    assert along[1].separation(t, standing) == np.inf  # the car along its lane misses it


def test_the_car_ahead_counts_a_car_behind_does_not(geometry):
    """A car standing 8 m ahead on the ego's approach lane blocks a plan that drives on;
    one standing 8 m behind (which highway-env's IDM keeps behind the ego) does not; one
    beside the ego and 2 m behind it (a car merging alongside, dev seed 1106) does."""
    ego = geometry.route(0, 1)
    s_ego = -30.0
    times = np.arange(46) / 15.0
    t = np.linspace(0.0, 3.0, 61)
    drive = s_ego + 5.0 * t
    ahead = ego.position_heading(s_ego + 8.0)
    behind = ego.position_heading(s_ego - 8.0)
    (x, y), h = ego.position_heading(s_ego - 2.0)
    beside = (np.array([x - 1.8 * np.sin(h), y + 1.8 * np.cos(h)]), h)
    states = {1: _still(*ahead, 46), 2: _still(*behind, 46), 3: _still(*beside, 46)}
    fps = footprints(ego, s_ego, times, states)
    assert fps[1].separation(t, drive) == 0.0
    assert fps[1].separation(t, np.full_like(t, s_ego)) == np.inf  # waiting behind it
    assert 2 not in fps
    assert fps[3].separation(t, np.full_like(t, s_ego)) == 0.0
