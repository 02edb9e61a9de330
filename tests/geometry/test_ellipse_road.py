"""Tests of the elliptic safety zone (eqs. 11-12) and the canonical-frame road geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, box

from gtp_env.geometry import (
    box_corners,
    closest_point_on_ray,
    closest_point_on_segment,
    corners_in_box,
    ellipse_value,
    in_approach_arm,
    in_box,
    in_exit_arm,
    lane_boundary_value,
    lane_edges,
    off_road_distance,
    safety_zone_axes,
    safety_zone_outline,
)

SETTINGS = settings(max_examples=300, deadline=None)
L_LANE = 3.5
R = 20.0
LENGTH, WIDTH, D_SAFE, TTC = 3.9, 1.9, 0.2, 2.0

# Rounded to 1e-6 m: shapely returns inf distances for subnormal-length segments.
finite = st.floats(-60.0, 60.0, allow_nan=False, allow_infinity=False).map(lambda v: round(v, 6))
points2 = st.tuples(finite, finite)


# --- ellipse_value (eq. 11) and safety_zone_axes (eq. 12) --------------------


def test_ellipse_value_hand_cases() -> None:
    # Axis-aligned ellipse at the origin, D = 2, d = 1.
    pts = np.array([[2.0, 0.0], [0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [4.0, 0.0], [0.0, -0.5]])
    val = ellipse_value(pts, 0.0, 0.0, 0.0, 2.0, 1.0)
    np.testing.assert_allclose(val, [0.0, 1.0, 0.0, 0.75, -3.0, 0.75], atol=1e-12)


def test_ellipse_value_rotated() -> None:
    # Heading north at (1, 1): the major axis is along +y.
    pts = np.array([[1.0, 3.0], [2.0, 1.0], [1.0, 2.0], [1.5, 1.0], [3.0, 1.0]])
    val = ellipse_value(pts, 1.0, 1.0, math.pi / 2, 2.0, 1.0)
    np.testing.assert_allclose(val, [0.0, 0.0, 0.75, 0.75, -3.0], atol=1e-12)
    # Heading pi/4 at the origin: (1, 1) is sqrt(2) along the major axis.
    val = ellipse_value([[1.0, 1.0], [-1.0, 1.0]], 0.0, 0.0, math.pi / 4, 2.0, 1.0)
    np.testing.assert_allclose(val, [1.0 - 2.0 / 4.0, 1.0 - 2.0 / 1.0], atol=1e-12)


def test_ellipse_value_broadcasts() -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(-5, 5, (3, 4, 6, 4, 2))  # (N, M, T, K, 2)
    x = rng.uniform(-1, 1, (3, 1, 6))
    th = rng.uniform(-3, 3, (3, 1, 6))
    major = rng.uniform(2, 8, (3, 1, 6))
    val = ellipse_value(pts, x, 0.5, th, major, 1.15)
    assert val.shape == (3, 4, 6, 4)
    i, j, t, k = 2, 3, 4, 1
    ref = ellipse_value(pts[i, j, t, k][None], x[i, 0, t], 0.5, th[i, 0, t], major[i, 0, t], 1.15)
    assert float(val[i, j, t, k]) == pytest.approx(float(ref[0]), abs=1e-12)
    unchecked = ellipse_value(pts, x, 0.5, th, major, 1.15, check=False)
    np.testing.assert_array_equal(unchecked, val)


def test_safety_zone_axes_hand_case() -> None:
    D, d = safety_zone_axes(LENGTH, WIDTH, 10.0, TTC, D_SAFE)
    assert float(D) == pytest.approx(1.95 + 20.0)
    assert float(d) == pytest.approx(1.15)
    D, d = safety_zone_axes(LENGTH, WIDTH, np.array([[0.0, 1.0, 13.0]]), TTC, D_SAFE)
    assert D.shape == (1, 3)
    np.testing.assert_allclose(D, [[1.95, 3.95, 27.95]])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"points": [[0.0, math.nan]]}, "points must be finite"),
        ({"points": [0.0, 1.0]}, r"points must have shape \(\.\.\., K, 2\)"),
        ({"points": np.zeros((4, 3))}, r"points must have shape"),
        ({"x": math.inf}, "x must be finite"),
        ({"theta": math.nan}, "theta must be finite"),
        ({"semi_major": 0.0}, "semi_major must be > 0"),
        ({"semi_minor": -1.0}, "semi_minor must be > 0"),
        ({"points": np.zeros((3, 4, 2)), "x": np.zeros(2)}, "do not broadcast"),
    ],
)
def test_ellipse_value_bad_input(kwargs: dict, match: str) -> None:
    args = {"points": [[1.0, 1.0]], "x": 0.0, "y": 0.0, "theta": 0.0, "semi_major": 2.0,
            "semi_minor": 1.0, **kwargs}  # fmt: skip
    with pytest.raises(ValueError, match=match):
        ellipse_value(**args)


@pytest.mark.parametrize(
    "args, match",
    [
        ((0.0, WIDTH, 1.0, TTC, D_SAFE), "length must be > 0"),
        ((LENGTH, WIDTH, -1.0, TTC, D_SAFE), "speed must be >= 0"),
        ((LENGTH, WIDTH, math.nan, TTC, D_SAFE), "speed must be finite"),
        ((LENGTH, WIDTH, 1.0, -2.0, D_SAFE), "ttc must be >= 0"),
        ((LENGTH, math.inf, 1.0, TTC, D_SAFE), "width must be finite"),
    ],
)
def test_safety_zone_axes_bad_input(args: tuple, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        safety_zone_axes(*args)


@SETTINGS
@given(
    x=finite, y=finite, theta=st.floats(-7.0, 7.0), D=st.floats(0.5, 40.0),
    d=st.floats(0.3, 3.0), rear=st.floats(0.3, 5.0), scale=st.floats(0.9, 0.99),
)  # fmt: skip
def test_safety_zone_outline_is_the_tested_boundary(x, y, theta, D, d, rear, scale) -> None:
    """The outline's vertices lie on the zone ellipse_value tests (value 0, the front half
    with D, the rear half with the rear semi-axis); moved towards the centre they are
    inside, moved away outside."""
    out = safety_zone_outline(x, y, theta, D, d, rear, n=40)
    assert out.shape == (40, 2)
    kw = {"semi_major_rear": rear}
    np.testing.assert_allclose(ellipse_value(out, x, y, theta, D, d, **kw), 0.0, atol=1e-8)
    centre = np.array([x, y])
    inner, outer = centre + scale * (out - centre), centre + (out - centre) / scale
    assert (ellipse_value(inner, x, y, theta, D, d, **kw) > 0).all()
    assert (ellipse_value(outer, x, y, theta, D, d, **kw) < 0).all()
    # the first vertex straight ahead at D, the middle one straight behind at the rear axis
    c, s = math.cos(theta), math.sin(theta)
    np.testing.assert_allclose(out[0], [x + D * c, y + D * s], atol=1e-9)
    np.testing.assert_allclose(out[20], [x - rear * c, y - rear * s], atol=1e-9)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"semi_major_rear": 0.0}, "semi_major_rear must be > 0"),
        ({"semi_minor": -1.0}, "semi_minor must be > 0"),
        ({"x": math.nan}, "x must be finite"),
        ({"theta": np.zeros(2)}, "theta must be a scalar"),
        ({"n": 4}, "n must be an integer >= 8"),
        ({"n": 8.5}, "n must be an integer >= 8"),
    ],
)
def test_safety_zone_outline_bad_input(kwargs: dict, match: str) -> None:
    args = {"x": 0.0, "y": 0.0, "theta": 0.0, "semi_major": 3.0, "semi_minor": 1.0,
            "semi_major_rear": 2.0, **kwargs}  # fmt: skip
    with pytest.raises(ValueError, match=match):
        safety_zone_outline(**args)


# --- closest points ----------------------------------------------------------


def test_closest_point_on_segment_hand_cases() -> None:
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    pts = np.array([[2.0, 3.0], [-1.0, 1.0], [9.0, -2.0]])
    np.testing.assert_allclose(closest_point_on_segment(pts, a, b), [[2, 0], [0, 0], [4, 0]])
    # Degenerate segment (a == b): the point itself.
    np.testing.assert_allclose(closest_point_on_segment(pts, a, a), np.zeros((3, 2)))


def test_closest_point_on_ray_hand_cases() -> None:
    o, d = np.array([0.0, 20.0]), np.array([0.0, -2.0])  # south from (0, 20), not unit
    pts = np.array([[1.0, 5.0], [-3.0, 25.0]])
    np.testing.assert_allclose(closest_point_on_ray(pts, o, d), [[0.0, 5.0], [0.0, 20.0]])
    with pytest.raises(ValueError, match="non-zero"):
        closest_point_on_ray(pts, o, np.zeros(2))
    with pytest.raises(ValueError, match=r"origin must have shape \(\.\.\., 2\)"):
        closest_point_on_ray(pts, np.zeros(3), d)


@SETTINGS
@given(points2, points2, points2)
def test_closest_point_on_segment_vs_shapely(p: tuple, a: tuple, b: tuple) -> None:
    q = closest_point_on_segment(np.array(p), np.array(a), np.array(b))
    seg = LineString([a, b]) if a != b else Point(a)
    assert math.dist(p, q) == pytest.approx(seg.distance(Point(p)), abs=1e-9)
    assert seg.distance(Point(q)) <= 1e-9


def test_closest_point_broadcasts() -> None:
    edges = lane_edges("left", L_LANE, R).approach
    pts = np.random.default_rng(0).uniform(-10, 10, (5, 7, 1, 2))
    q = closest_point_on_ray(pts, edges.origins, edges.directions)
    assert q.shape == (5, 7, 2, 2)
    q2 = closest_point_on_segment(pts, edges.origins, edges.origins + 100.0 * edges.directions)
    assert q2.shape == (5, 7, 2, 2)


# --- drivable area -----------------------------------------------------------


def test_off_road_distance_hand_cases() -> None:
    lw = L_LANE
    pts = np.array(
        [
            [[1.75, R - 10.0]],  # on the northbound lane
            [[lw + 2.0, R - 10.0]],  # 2 m east of the north-south road, south of the box
            [[lw + 3.0, R - 2.0]],  # corner region: 3 m from NS strip, 2 m from EW strip
            [[-lw - 4.0, R - 1.0]],  # corner region (south-west): 1 m from the EW strip
            [[-30.0, R + 1.5 * lw]],  # on the westbound lane
            [[0.0, R + lw]],  # box centre
        ]
    )
    np.testing.assert_allclose(off_road_distance(pts, lw, R), [0.0, 2.0, 2.0, 1.0, 0.0, 0.0])
    # Max over the K corners of a box.
    corners = box_corners(lw, R - 10.0, math.pi / 2, LENGTH, WIDTH)  # straddles the curb x = l
    assert float(off_road_distance(corners, lw, R)) == pytest.approx(WIDTH / 2)
    assert off_road_distance(np.zeros((3, 5, 4, 2)), lw, R).shape == (3, 5)


_ROAD = box(-L_LANE, -1e4, L_LANE, 1e4).union(box(-1e4, R, 1e4, R + 2 * L_LANE))


@SETTINGS
@given(st.lists(points2, min_size=1, max_size=4))
def test_off_road_distance_vs_shapely(pts: list) -> None:
    expected = max(_ROAD.distance(Point(p)) for p in pts)
    assert float(off_road_distance(np.array(pts), L_LANE, R)) == pytest.approx(expected, abs=1e-9)


def test_off_road_distance_bad_input() -> None:
    with pytest.raises(ValueError, match="lane_width must be finite and > 0"):
        off_road_distance(np.zeros((1, 2)), 0.0, R)
    with pytest.raises(ValueError, match="R .* must be finite"):
        off_road_distance(np.zeros((1, 2)), L_LANE, math.nan)
    with pytest.raises(ValueError, match=r"\(\.\.\., K, 2\)"):
        off_road_distance(np.zeros(2), L_LANE, R)
    with pytest.raises(ValueError, match="K >= 1"):
        off_road_distance(np.zeros((0, 2)), L_LANE, R)
    with pytest.raises(ValueError, match="points must be finite"):
        off_road_distance(np.array([[math.inf, 0.0]]), L_LANE, R)


# --- box, arms, lane edges ---------------------------------------------------


def test_in_box_and_corners_in_box() -> None:
    lw = L_LANE
    pts = np.array([[0.0, R + lw], [lw, R], [lw + 0.01, R], [0.0, R - 0.01], [-lw, R + 2 * lw]])
    np.testing.assert_array_equal(in_box(pts, lw, R), [True, True, False, False, True])
    # A box whose front bumper just crossed the stop line is in the conflict zone.
    c = box_corners(np.array([lw / 2, lw / 2, lw / 2]), np.array([R - 2.0, R - 1.9, R - 10.0]),
                    math.pi / 2, LENGTH, WIDTH)  # fmt: skip
    np.testing.assert_array_equal(corners_in_box(c, lw, R), [False, True, False])
    with pytest.raises(ValueError, match=r"corners must have shape \(\.\.\., 4, 2\)"):
        corners_in_box(np.zeros((3, 2)), lw, R)


def test_arms() -> None:
    lw = L_LANE
    x = np.array([1.75, -lw - 1.0, 1.75, lw + 1.0, 0.0])
    y = np.array([R - 5.0, R + 1.5 * lw, R + 2 * lw + 1.0, R + 0.5 * lw, R + lw])
    np.testing.assert_array_equal(in_approach_arm(y, R), [True, False, False, False, False])
    np.testing.assert_array_equal(
        in_exit_arm("left", x, y, lw, R), [False, True, False, False, False]
    )
    np.testing.assert_array_equal(
        in_exit_arm("straight", x, y, lw, R), [False, False, True, False, False]
    )
    np.testing.assert_array_equal(
        in_exit_arm("right", x, y, lw, R), [False, False, False, True, False]
    )
    assert in_exit_arm("left", -10.0, np.zeros(3), lw, R).shape == (3,)
    with pytest.raises(ValueError, match="route must be one of"):
        in_exit_arm("u-turn", x, y, lw, R)


def test_lane_edges() -> None:
    lw = L_LANE
    e = lane_edges("left", lw, R)
    np.testing.assert_allclose(e.approach.origins, [[0, R], [lw, R]])
    np.testing.assert_allclose(e.approach.directions, [[0, -1], [0, -1]])
    np.testing.assert_allclose(e.exit.origins, [[-lw, R + lw], [-lw, R + 2 * lw]])
    np.testing.assert_allclose(e.exit.directions, [[-1, 0], [-1, 0]])
    e = lane_edges("straight", lw, R)
    np.testing.assert_allclose(e.exit.origins, [[0, R + 2 * lw], [lw, R + 2 * lw]])
    np.testing.assert_allclose(e.exit.directions, [[0, 1], [0, 1]])
    e = lane_edges("right", lw, R)
    np.testing.assert_allclose(e.exit.origins, [[lw, R], [lw, R + lw]])
    np.testing.assert_allclose(e.exit.directions, [[1, 0], [1, 0]])
    with pytest.raises(ValueError):
        e.exit.origins[0, 0] = 1.0  # read-only
    with pytest.raises(ValueError, match="route must be one of"):
        lane_edges("back", lw, R)


# --- lane_boundary_value -----------------------------------------------------

D0, d0 = (float(v) for v in safety_zone_axes(LENGTH, WIDTH, 0.0, TTC, D_SAFE))  # 1.95, 1.15


def _lbv(x, y, theta, route="left", major=D0, minor=d0):
    return lane_boundary_value(x, y, theta, major, minor, route, L_LANE, R)


def test_lane_boundary_value_approach() -> None:
    assert d0 == pytest.approx(1.15)
    # Lane centre: both edges 1.75 m away > d = 1.15 m: satisfied.
    v = float(_lbv(L_LANE / 2, R - 20.0, math.pi / 2))
    assert v == pytest.approx(1.0 - (1.75 / 1.15) ** 2)
    assert v < 0
    # Shifted 0.7 m towards the curb: 1.05 m < 1.15 m, violated.
    v = float(_lbv(L_LANE / 2 + 0.7, R - 20.0, math.pi / 2))
    assert v == pytest.approx(1.0 - (1.05 / 1.15) ** 2)
    assert v > 0
    # At speed the ellipse grows ahead, not sideways: still satisfied.
    D_fast = float(safety_zone_axes(LENGTH, WIDTH, 13.0, TTC, D_SAFE)[0])
    assert float(_lbv(L_LANE / 2, R - 0.5, math.pi / 2, major=D_fast)) < 0
    # A yawed car on the lane centre: same value as the ellipse at the closest edge points.
    th = math.pi / 2 + 0.4
    ref = ellipse_value([[0.0, R - 20.0], [L_LANE, R - 20.0]], L_LANE / 2, R - 20.0, th, 5.0, d0)
    assert float(_lbv(L_LANE / 2, R - 20.0, th, major=5.0)) == pytest.approx(float(ref.max()))


def test_lane_boundary_value_box_and_exits() -> None:
    lw = L_LANE
    assert float(_lbv(0.0, R + lw, 2.0)) == -math.inf  # inside the box
    expected = 1.0 - (1.75 / 1.15) ** 2
    # Left exit lane centre, heading west.
    assert float(_lbv(-10.0, R + 1.5 * lw, math.pi)) == pytest.approx(expected)
    # Straight exit lane centre, heading north; right exit lane centre, heading east.
    assert float(_lbv(lw / 2, R + 2 * lw + 8.0, math.pi / 2, "straight")) == pytest.approx(expected)
    assert float(_lbv(lw + 8.0, R + 0.5 * lw, 0.0, "right")) == pytest.approx(expected)
    # Past the box on another route's exit arm: no lane edges (the off-road term applies).
    assert float(_lbv(lw / 2, R + 2 * lw + 8.0, math.pi / 2, "left")) == -math.inf
    # Drifting over the centre line y = R + l of the westbound lane: violated.
    assert float(_lbv(-10.0, R + lw + 0.5, math.pi)) > 0


def test_lane_boundary_value_broadcasts() -> None:
    n, t = 4, 50
    y = np.linspace(R - 30.0, R + 2 * L_LANE + 10.0, t)[None, :].repeat(n, axis=0)
    x = np.full((n, 1), L_LANE / 2) + np.array([0.0, 0.3, 0.7, -0.7])[:, None]
    D, d = safety_zone_axes(LENGTH, WIDTH, np.linspace(0, 13, t), TTC, D_SAFE)
    v = lane_boundary_value(x, y, math.pi / 2, D, d, "straight", L_LANE, R)
    assert v.shape == (n, t)
    inside = (y >= R) & (y <= R + 2 * L_LANE)
    assert np.all(np.isneginf(v[inside]))
    outside = ~inside[0]
    assert np.all(v[0, outside] < 0) and np.all(v[1, outside] < 0)  # centred, 0.3 m off
    assert np.all(v[2, outside] > 0) and np.all(v[3, outside] > 0)  # 0.7 m off either way


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"x": math.nan}, "x must be finite"),
        ({"theta": [0.0, math.inf]}, "theta must be finite"),
        ({"semi_minor": 0.0}, "semi_minor must be > 0"),
        ({"route": "u-turn"}, "route must be one of"),
        ({"lane_width": -3.5}, "lane_width must be finite and > 0"),
        ({"x": np.zeros(3), "y": np.zeros(4)}, "do not broadcast"),
    ],
)
def test_lane_boundary_value_bad_input(kwargs: dict, match: str) -> None:
    args = {"x": 1.75, "y": R - 5.0, "theta": math.pi / 2, "semi_major": D0, "semi_minor": d0,
            "route": "left", "lane_width": L_LANE, "R": R, **kwargs}  # fmt: skip
    with pytest.raises(ValueError, match=match):
        lane_boundary_value(**args)
