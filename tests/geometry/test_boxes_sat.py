"""Tests of box corners and the Gap To Collision (eqs. 7-8); shapely is the oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from gtp_env.geometry import box_corners, gap_to_collision, gap_to_collision_poses

SETTINGS = settings(max_examples=300, deadline=None)

coord = st.floats(-6.0, 6.0, allow_nan=False, allow_infinity=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False, allow_infinity=False)
length = st.floats(0.5, 6.0, allow_nan=False, allow_infinity=False)
width = st.floats(0.3, 3.0, allow_nan=False, allow_infinity=False)
boxes = st.tuples(coord, coord, angle, length, width)


def _poly(corners: np.ndarray) -> Polygon:
    return Polygon([tuple(p) for p in corners])


def _signed_area(corners: np.ndarray) -> np.ndarray:
    x, y = corners[..., 0], corners[..., 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=-1) - np.roll(x, -1, axis=-1) * y, axis=-1)


def _poses_gtc(a: tuple, b: tuple, **kw) -> np.ndarray:
    xa, ya, ta, la, wa = a
    xb, yb, tb, lb, wb = b
    return gap_to_collision_poses(
        xa, ya, np.cos(ta), np.sin(ta), la, wa, xb, yb, np.cos(tb), np.sin(tb), lb, wb, **kw
    )


# --- box_corners -------------------------------------------------------------


def test_box_corners_hand_case() -> None:
    # Heading north (pi/2) at (1, 2), length 4, width 2.
    c = box_corners(1.0, 2.0, math.pi / 2, 4.0, 2.0)
    expected = [[2.0, 4.0], [0.0, 4.0], [0.0, 0.0], [2.0, 0.0]]  # FR, FL, RL, RR
    np.testing.assert_allclose(c, expected, atol=1e-12)
    # Heading east at the origin.
    c = box_corners(0.0, 0.0, 0.0, 4.0, 2.0)
    np.testing.assert_allclose(c, [[2, -1], [2, 1], [-2, 1], [-2, -1]], atol=1e-12)


@SETTINGS
@given(boxes)
def test_box_corners_ccw_and_area(box: tuple) -> None:
    c = box_corners(*box)
    assert c.shape == (4, 2)
    assert _signed_area(c) == pytest.approx(box[3] * box[4], rel=1e-9)
    # The centre is the mean of the corners; the front is ahead of the rear.
    np.testing.assert_allclose(c.mean(axis=0), box[:2], atol=1e-9)
    heading = np.array([math.cos(box[2]), math.sin(box[2])])
    assert (c[0] - c[3]) @ heading == pytest.approx(box[3], rel=1e-9)


def test_box_corners_broadcasts() -> None:
    x = np.zeros((3, 1))
    theta = np.linspace(0.0, 1.0, 5)
    c = box_corners(x, 1.0, theta, 4.0, np.full((1, 5), 2.0))
    assert c.shape == (3, 5, 4, 2)
    assert np.all(_signed_area(c) > 0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"x": math.nan}, "x must be finite"),
        ({"y": math.inf}, "y must be finite"),
        ({"theta": [0.0, math.nan]}, "theta must be finite"),
        ({"length": 0.0}, "length must be > 0"),
        ({"width": -1.0}, "width must be > 0"),
        ({"length": math.nan}, "length must be finite"),
        ({"x": np.zeros(3), "y": np.zeros(4)}, "do not broadcast"),
        ({"x": "a"}, "x must be numeric"),
    ],
)
def test_box_corners_bad_input(kwargs: dict, match: str) -> None:
    args = {"x": 0.0, "y": 0.0, "theta": 0.0, "length": 4.0, "width": 2.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        box_corners(**args)


# --- gap_to_collision vs shapely ---------------------------------------------


@SETTINGS
@given(boxes, boxes)
def test_gtc_positive_iff_disjoint(a: tuple, b: tuple) -> None:
    ca, cb = box_corners(*a), box_corners(*b)
    pa, pb = _poly(ca), _poly(cb)
    dist = pa.distance(pb)
    # Knife-edge cases are skipped: at exact contact (distance ~0) or with a
    # sliver of overlap (area ~0) the sign of the gap is decided by rounding
    # (~1e-15 m) in either implementation, so neither answer is wrong.
    assume(dist > 1e-6 or pa.intersection(pb).area > 1e-6)
    gtc = float(gap_to_collision(ca, cb))
    assert (gtc > 0.0) == pa.disjoint(pb)
    if dist == 0.0:
        assert gtc == 0.0


@SETTINGS
@given(boxes, boxes)
def test_gtc_never_exceeds_distance(a: tuple, b: tuple) -> None:
    ca, cb = box_corners(*a), box_corners(*b)
    gtc = float(gap_to_collision(ca, cb))
    assert gtc >= 0.0
    assert gtc <= _poly(ca).distance(_poly(cb)) + 1e-9


def test_gtc_hand_cases() -> None:
    a = box_corners(0.0, 0.0, 0.0, 4.0, 2.0)
    # Side by side along x with overlapping y ranges: GTC = distance = 6 - 4.
    assert float(gap_to_collision(a, box_corners(6.0, 0.5, 0.0, 4.0, 2.0))) == pytest.approx(2.0)
    # Diagonal (corner to corner): x gap 5 - 2 = 3, y gap 5 - 1 = 4; GTC = 4 is
    # below the Euclidean distance 5.
    g = float(gap_to_collision(a, box_corners(7.0, 6.0, 0.0, 4.0, 2.0)))
    assert g == pytest.approx(4.0)
    # Overlap and touching give 0.
    assert float(gap_to_collision(a, box_corners(1.0, 0.5, 0.3, 4.0, 2.0))) == 0.0
    assert float(gap_to_collision(a, box_corners(4.0, 0.0, 0.0, 4.0, 2.0))) == 0.0


@SETTINGS
@given(boxes, boxes, angle, coord, coord)
def test_gtc_symmetric_and_rigid_invariant(
    a: tuple, b: tuple, phi: float, tx: float, ty: float
) -> None:
    ca, cb = box_corners(*a), box_corners(*b)
    gab = float(gap_to_collision(ca, cb))
    assert float(gap_to_collision(cb, ca)) == pytest.approx(gab, abs=1e-12)
    rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    shift = np.array([tx, ty]) * 10.0
    moved = float(gap_to_collision(ca @ rot.T + shift, cb @ rot.T + shift))
    assert moved == pytest.approx(gab, abs=1e-7)
    assert float(gap_to_collision(ca, ca)) == 0.0


def test_gtc_clockwise_corners_same_value() -> None:
    ca = box_corners(0.0, 0.0, 0.2, 4.0, 2.0)
    cb = box_corners(5.0, 3.0, 1.1, 4.5, 1.8)
    assert float(gap_to_collision(ca[::-1], cb)) == pytest.approx(float(gap_to_collision(ca, cb)))


def test_gtc_general_convex_quadrilateral() -> None:
    # A kite-like convex quadrilateral (not a rectangle) vs a square.
    quad = np.array([[0.0, 0.0], [3.0, 1.0], [2.0, 3.0], [-1.0, 2.0]])
    square = box_corners(6.0, 1.0, 0.0, 2.0, 2.0)
    g = float(gap_to_collision(quad, square))
    assert 0.0 < g <= _poly(quad).distance(_poly(square)) + 1e-12
    assert g == pytest.approx(2.0)  # along x: 5 - 3


# --- gap_to_collision_poses --------------------------------------------------


@SETTINGS
@given(boxes, boxes)
def test_poses_equal_corners(a: tuple, b: tuple) -> None:
    ref = float(gap_to_collision(box_corners(*a), box_corners(*b)))
    assert float(_poses_gtc(a, b)) == pytest.approx(ref, abs=1e-9)
    # Equal sizes (the vehicles of a scenario) against the corner version.
    b_same = (*b[:3], a[3], a[4])
    ref_same = float(gap_to_collision(box_corners(*a), box_corners(*b_same)))
    assert float(_poses_gtc(a, b_same)) == pytest.approx(ref_same, abs=1e-9)


def _random_poses(rng: np.random.Generator, shape: tuple[int, ...], spread: float = 8.0):
    x = rng.uniform(-spread, spread, shape)
    y = rng.uniform(-spread, spread, shape)
    th = rng.uniform(-math.pi, math.pi, shape)
    return x, y, th


@pytest.mark.parametrize("same_size", [True, False])
def test_poses_broadcast_matches_corners(same_size: bool) -> None:
    rng = np.random.default_rng(7)
    n, m, t = 6, 5, 9
    xa, ya, ta = _random_poses(rng, (n, 1, t))
    xb, yb, tb = _random_poses(rng, (1, m, t))
    if same_size:
        la, wa, lb, wb = 3.9, 1.9, 3.9, 1.9
    else:
        la, wa = rng.uniform(1, 5, (n, 1, 1)), 1.9
        lb, wb = 4.5, rng.uniform(1, 3, (1, m, t))
    ref = gap_to_collision(box_corners(xa, ya, ta, la, wa), box_corners(xb, yb, tb, lb, wb))
    assert ref.shape == (n, m, t)
    assert 0.0 < (ref > 0).mean() < 1.0  # both overlapping and separated pairs
    out = np.full((n, m, t), np.nan)
    got = gap_to_collision_poses(
        xa, ya, np.cos(ta), np.sin(ta), la, wa, xb, yb, np.cos(tb), np.sin(tb), lb, wb, out=out
    )
    assert got is out
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    again = gap_to_collision_poses(
        xa, ya, np.cos(ta), np.sin(ta), la, wa, xb, yb, np.cos(tb), np.sin(tb), lb, wb
    )
    np.testing.assert_array_equal(again, got)


def test_poses_scalars_and_shapes() -> None:
    g = gap_to_collision_poses(0, 0, 1, 0, 4, 2, 10, 0, 1, 0, 4, 2)
    assert g.shape == () and float(g) == pytest.approx(6.0)
    g = gap_to_collision_poses(np.zeros((2, 1)), 0, 1, 0, 4, 2, np.arange(3.0) * 5, 0, 1, 0, 4, 2)
    assert g.shape == (2, 3)
    np.testing.assert_allclose(g[0], [0.0, 1.0, 6.0])


def test_poses_bad_out() -> None:
    with pytest.raises(ValueError, match="out must be a float64 ndarray of shape"):
        gap_to_collision_poses(0, 0, 1, 0, 4, 2, np.zeros(3), 0, 1, 0, 4, 2, out=np.empty(2))


def test_gtc_corner_broadcasting() -> None:
    rng = np.random.default_rng(1)
    ca = box_corners(*_random_poses(rng, (4, 1, 3)), 3.9, 1.9)
    cb = box_corners(*_random_poses(rng, (1, 5, 3)), 3.9, 1.9)
    g = gap_to_collision(ca, cb)
    assert g.shape == (4, 5, 3)
    assert float(g[2, 3, 1]) == float(gap_to_collision(ca[2, 0, 1], cb[0, 3, 1]))
    assert gap_to_collision(ca[0, 0, 0], cb).shape == (1, 5, 3)


@pytest.mark.parametrize(
    "ca, cb, match",
    [
        (np.zeros((4, 3)), np.zeros((4, 2)), r"corners_a must have shape \(\.\.\., 4, 2\)"),
        (box_corners(0, 0, 0, 4, 2), np.zeros((3, 2)), r"corners_b must have shape"),
        (np.zeros(8), box_corners(0, 0, 0, 4, 2), "got \\(8,\\)"),
        (np.full((4, 2), np.nan), box_corners(0, 0, 0, 4, 2), "corners_a must be finite"),
        (box_corners(0, 0, 0, 4, 2), np.full((4, 2), np.inf), "corners_b must be finite"),
        (np.zeros((4, 2)), box_corners(0, 0, 0, 4, 2), "zero-length edge"),
        (np.zeros((2, 4, 2)) + box_corners(0, 0, 0, 4, 2), np.zeros((3, 4, 2)) + box_corners(9, 0, 0, 4, 2), "do not broadcast"),
    ],
)  # fmt: skip
def test_gtc_bad_input(ca: np.ndarray, cb: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gap_to_collision(ca, cb)
