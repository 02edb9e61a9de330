"""Tests of gtp_env.model.paths: clothoid paths L1 (+) S2 (+) L3 (paper eqs. 1-2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from pyclothoids import SolveG2

from gtp_env.model.paths import (
    KAPPA_SENTINEL,
    ROUTES,
    PathBatch,
    build_path,
    build_paths,
    menger_curvature,
    route_headings,
)

L = 3.5
R = 80.0
P1 = (L / 2, R)
TOL = 1e-6

NOMINAL = {
    "left": [0.4, 83.8, -5.0, 85.25],
    "straight": [1.75, 83.5, 1.75, 87.0],
    "right": [0.0, 0.0, 5.0, 81.75],
}

# Boxes around the nominal waypoints: [x2, y2, x3, y3] lower / upper bounds.
BOXES = {
    "left": ([-0.5, 82.5, -7.0, 84.5], [1.5, 85.0, -3.5, 86.5]),
    "straight": ([1.0, 82.0, 1.0, 86.0], [2.5, 85.0, 2.5, 90.0]),
    "right": ([0.0, 0.0, 3.5, 81.0], [0.0, 0.0, 8.0, 83.0]),
}

SETTINGS = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much]
)


def waypoints_in(route: str):
    lo, hi = BOXES[route]
    return st.tuples(*(st.floats(a, b) for a, b in zip(lo, hi, strict=True))).map(
        lambda t: np.array([t])
    )


def junction_s(batch: PathBatch, route: str) -> dict[str, float]:
    """Arc length of p1, p2 (two-G2 routes) and p3 on row 0."""
    out = {"p1": 0.0, "p3": float(batch.curve_end[0])}
    if route != "right":
        out["p2"] = float(batch.seg_start[0, 4])  # L1, three arcs of G2(p1 -> p2), then p2
    return out


def segment_ends(b: PathBatch):
    """End pose of every segment by a fine composite trapezoid rule (independent of the module)."""
    u = np.linspace(0.0, 1.0, 20001)
    sig = b.length[..., None] * u
    th = b.theta0[..., None] + b.kappa0[..., None] * sig + 0.5 * b.dk[..., None] * sig**2
    h = b.length / (u.size - 1)

    def trap(f):
        return h * (f.sum(axis=-1) - 0.5 * (f[..., 0] + f[..., -1]))

    x = b.x0 + trap(np.cos(th))
    y = b.y0 + trap(np.sin(th))
    return x, y, th[..., -1], b.kappa0 + b.dk * b.length


def check_junctions(b: PathBatch, route: str, wp: np.ndarray) -> None:
    th1, th2, th3 = route_headings(route)
    s = junction_s(b, route)
    targets = {"p1": (*P1, th1, 0.0), "p3": (wp[0, 2], wp[0, 3], th3, 0.0)}
    if route != "right":
        k2 = float(menger_curvature(P1, wp[0, :2], wp[0, 2:]))
        targets["p2"] = (wp[0, 0], wp[0, 1], th2, k2)
    for name, (tx, ty, tth, tk) in targets.items():
        x, y, th, k = b.sample(np.array([s[name]]))
        assert abs(x[0, 0] - tx) < TOL and abs(y[0, 0] - ty) < TOL, name
        assert abs(th[0, 0] - tth) < TOL, name
        assert abs(k[0, 0] - tk) < TOL, name


def check_continuity(b: PathBatch) -> None:
    # Segment end (closed form) equals the next segment's start.
    x, y, th, k = segment_ends(b)
    assert np.allclose(x[:, :-1], b.x0[:, 1:], rtol=0, atol=TOL)
    assert np.allclose(y[:, :-1], b.y0[:, 1:], rtol=0, atol=TOL)
    assert np.allclose(th[:, :-1], b.theta0[:, 1:], rtol=0, atol=TOL)
    assert np.allclose(k[:, :-1], b.kappa0[:, 1:], rtol=0, atol=TOL)
    assert np.allclose(b.seg_start[:, 1:], b.seg_start[:, :-1] + b.length[:, :-1], atol=1e-9)
    # And through `sample`, just before / after each junction.
    eps = 1e-9
    sj = b.seg_start[:, 1:]
    before = b.sample(sj - eps)
    after = b.sample(sj + eps)
    for a, c in zip(before, after, strict=True):
        assert np.allclose(a, c, rtol=0, atol=TOL)


# ------------------------------------------------------------------------- nominal


@pytest.mark.parametrize("route", ROUTES)
def test_nominal_fits(route):
    wp = np.array([NOMINAL[route]])
    b = build_paths(route, wp)
    assert b.feasible.all()
    check_junctions(b, route, wp)
    check_continuity(b)
    assert len(b) == 1 and b.n_segments == (5 if route == "right" else 8)
    assert b.seg_start[0, 0] == -250.0 and b.seg_start[0, 1] == 0.0
    assert b.s_end[0] == pytest.approx(b.curve_end[0] + 250.0)


def test_nominal_numbers():
    """The left turn's peak curvature is about 0.24 1/m for the reference waypoints (DESIGN.md)."""
    b = build_paths("left", np.array([NOMINAL["left"]]))
    assert 0.2 < b.max_abs_kappa[0] < 0.28
    assert 9.0 < b.curve_end[0] < 11.0
    b = build_paths("straight", np.array([NOMINAL["straight"]]))
    assert b.max_abs_kappa[0] == 0.0 and b.curve_end[0] == pytest.approx(7.0)


# ------------------------------------------------------------------------ property


@pytest.mark.parametrize("route", ROUTES)
@SETTINGS
@given(data=st.data())
def test_random_junctions_and_continuity(route, data):
    wp = data.draw(waypoints_in(route))
    b = build_paths(route, wp)
    assume(b.feasible[0])
    check_junctions(b, route, wp)
    check_continuity(b)
    assert np.isfinite(b.max_abs_kappa).all()
    # max |kappa| is exact: dense sampling never exceeds it and reaches it.
    s = np.linspace(0.0, b.curve_end[0], 2001)
    _, k = b.heading_curvature(s)
    assert np.abs(k).max() <= b.max_abs_kappa[0] + 1e-12
    assert np.abs(k).max() >= b.max_abs_kappa[0] - 1e-2 * b.max_abs_kappa[0] - 1e-9


def library_arcs(route: str, wp: np.ndarray):
    """The curve S2 from pyclothoids' public SolveG2 (Clothoid objects).

    build_paths rounds waypoints to 1e-9 m before fitting; so does this oracle.
    """
    wp = np.round(wp, 9)
    th1, th2, th3 = route_headings(route)
    if route == "right":
        return list(SolveG2(*P1, th1, 0.0, wp[2], wp[3], th3, 0.0))
    k2 = float(menger_curvature(P1, wp[:2], wp[2:]))
    return list(SolveG2(*P1, th1, 0.0, wp[0], wp[1], th2, k2)) + list(
        SolveG2(wp[0], wp[1], th2, k2, wp[2], wp[3], th3, 0.0)
    )


@pytest.mark.parametrize("route", ROUTES)
@SETTINGS
@given(data=st.data())
def test_matches_library(route, data):
    wp = data.draw(waypoints_in(route))
    b = build_paths(route, wp)
    assume(b.feasible[0])
    arcs = library_arcs(route, wp[0])
    assert len(arcs) == b.n_segments - 2
    for j, c in enumerate(arcs, start=1):
        assert b.length[0, j] == pytest.approx(c.length, abs=1e-12)
        assert b.kappa0[0, j] == pytest.approx(c.KappaStart, abs=1e-12)
        assert b.kappa0[0, j] + b.dk[0, j] * b.length[0, j] == pytest.approx(c.KappaEnd, abs=1e-9)
        for frac in (0.0, 0.25, 0.5, 0.9, 0.999):
            sig = frac * c.length
            x, y, th, k = b.sample(np.array([b.seg_start[0, j] + sig]))
            if b.seg_start[0, j] + sig >= b.seg_start[0, j + 1]:
                continue  # zero-length arc: the next segment owns this s
            # Quadrature positions match the library's point evaluation to 1e-9 m (the
            # arcs chain from p1; the library's own arc starts agree to about 4e-10 m).
            assert abs(x[0, 0] - c.X(sig)) < 1e-9
            assert abs(y[0, 0] - c.Y(sig)) < 1e-9
            assert abs(th[0, 0] - c.Theta(sig)) < 1e-9
            assert abs(k[0, 0] - (c.KappaStart + c.dk * sig)) < 1e-10


def test_long_arc_quadrature_accuracy():
    """Positions stay exact on a long, strongly turning (but feasible) arc."""
    wp = np.array([[-0.5, 86.0, -9.0, 86.5]])
    b = build_paths("left", wp)
    assert b.feasible[0]
    arcs = library_arcs("left", wp[0])
    for j, c in enumerate(arcs, start=1):
        sig = np.linspace(0.0, c.length, 11)[:-1]
        x, y, _, _ = b.sample(b.seg_start[0, j] + sig)
        ref_x = np.array([c.X(v) for v in sig])
        ref_y = np.array([c.Y(v) for v in sig])
        keep = b.seg_start[0, j] + sig < b.seg_start[0, j + 1]
        assert np.abs(x[0, keep] - ref_x[keep]).max(initial=0.0) < 1e-9
        assert np.abs(y[0, keep] - ref_y[keep]).max(initial=0.0) < 1e-9


# ------------------------------------------------------------------------ straight


def test_straight_collinear_is_a_line():
    b = build_paths("straight", np.array([[1.75, 83.0, 1.75, 88.0], [1.75, 84.0, 1.75, 86.5]]))
    assert b.feasible.all()
    assert np.all(b.kappa0 == 0.0) and np.all(b.dk == 0.0)
    assert np.all(b.max_abs_kappa == 0.0)
    s = np.linspace(-250.0, 250.0, 501)
    x, y, th, k = b.sample(s)
    assert np.allclose(x, 1.75, atol=1e-12)
    assert np.allclose(th, math.pi / 2, atol=1e-12)
    assert np.all(k == 0.0)
    assert np.allclose(y, R + s, atol=1e-9)


def test_straight_lateral_shift_curves():
    b = build_paths("straight", np.array([[2.0, 83.5, 1.75, 87.0]]))
    assert b.feasible[0] and b.max_abs_kappa[0] > 0.0
    check_continuity(b)


# ---------------------------------------------------------------------- infeasible


@pytest.mark.parametrize(
    ("route", "wp"),
    [
        ("left", [0.4, 83.8, 1.75, 60.0]),  # p3 behind the start
        ("left", [40.0, 200.0, -5.0, 85.25]),  # p2 far away
        ("left", [-5.0, 85.25, 0.4, 83.8]),  # waypoints swapped
        ("straight", [1.75, 90.0, 1.75, 84.0]),  # p3 before p2
        ("right", [0.0, 0.0, -5.0, 70.0]),  # p3 behind, on the wrong side
        ("left", [1.75, 80.0, 1.75, 80.0]),  # everything on p1
    ],
)
def test_infeasible_flagged_and_finite(route, wp):
    good = NOMINAL[route]
    b = build_paths(route, np.array([wp, good]))
    assert not b.feasible[0] and b.feasible[1]
    assert np.isfinite(b.max_abs_kappa).all() and b.max_abs_kappa[0] <= KAPPA_SENTINEL
    for a in (b.seg_start, b.x0, b.y0, b.theta0, b.kappa0, b.dk, b.length, b.curve_end, b.s_end):
        assert np.isfinite(a).all()
    s = np.linspace(-300.0, 600.0, 301)
    x, y, th, k = b.sample(s)
    for a in (x, y, th, k):
        assert np.isfinite(a).all()
    # Fallback: straight on north through p1.
    assert np.allclose(x[0], L / 2) and np.allclose(th[0], math.pi / 2) and np.all(k[0] == 0.0)
    assert np.all(np.diff(y[0]) >= 0.0)
    check_continuity(b)


# ---------------------------------------------------------------------- bad input


def test_bad_inputs():
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        build_paths("left", np.zeros(4))
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        build_paths("left", np.zeros((3, 3)))
    wp = np.array([NOMINAL["left"]] * 3)
    wp[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"row\(s\) \[2\]"):
        build_paths("left", wp)
    wp[2, 1] = np.inf
    with pytest.raises(ValueError, match="non-finite"):
        build_paths("left", wp)
    with pytest.raises(ValueError, match="left"):
        build_paths("u-turn", np.array([NOMINAL["left"]]))
    with pytest.raises(ValueError, match="straight"):
        route_headings("north")
    with pytest.raises(ValueError, match="exit_length"):
        build_paths("left", np.array([NOMINAL["left"]]), exit_length=0.0)
    b = build_paths("left", np.array([NOMINAL["left"]]))
    with pytest.raises(ValueError, match="shape"):
        b.sample(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="finite"):
        b.sample(np.array([np.nan]))


def test_empty_batch():
    b = build_paths("left", np.zeros((0, 4)))
    assert len(b) == 0
    x, *_ = b.sample(np.linspace(0.0, 1.0, 5))
    assert x.shape == (0, 5)


# ---------------------------------------------------------------------------- batch


def test_batch_equals_single_builds():
    rng = np.random.default_rng(7)
    lo, hi = BOXES["left"]
    wp = rng.uniform(lo, hi, (16, 4))
    wp[3] = [0.4, 83.8, 1.75, 60.0]  # one infeasible row in the batch
    b = build_paths("left", wp)
    s = np.linspace(-10.0, 40.0, 101)
    xb = b.sample(s)
    for i in range(16):
        one = build_paths("left", wp[i : i + 1])
        assert one.feasible[0] == b.feasible[i]
        for name in ("seg_start", "x0", "y0", "theta0", "kappa0", "dk", "length"):
            np.testing.assert_array_equal(getattr(one, name)[0], getattr(b, name)[i])
        for a, c in zip(one.sample(s), xb, strict=True):
            np.testing.assert_array_equal(a[0], c[i])
    sub = b.take([1, 5])
    assert len(sub) == 2
    np.testing.assert_array_equal(sub.sample(s)[0], xb[0][[1, 5]])
    assert len(b.take(b.feasible)) == int(b.feasible.sum())


def test_sample_shapes_clamp_and_heading_curvature():
    wp = np.array([NOMINAL["left"], [0.6, 83.5, -5.5, 85.0]])
    b = build_paths("left", wp)
    s2 = np.array([np.linspace(-5.0, 15.0, 7), np.linspace(0.0, 9.0, 7)])
    x, y, th, k = b.sample(s2)
    assert x.shape == (2, 7)
    th2, k2 = b.heading_curvature(s2)
    np.testing.assert_array_equal(th, th2)
    np.testing.assert_array_equal(k, k2)
    # Clamped beyond both ends.
    x, y, th, k = b.sample(np.array([-1e4, 1e4]))
    assert np.allclose(y[:, 0], R - 250.0) and np.allclose(x[:, 0], L / 2)
    assert np.allclose(x[:, 1], wp[:, 2] - 250.0) and np.allclose(y[:, 1], wp[:, 3])
    # Approach: exact straight line.
    x, y, th, k = b.sample(np.array([-100.0, -0.5]))
    assert np.allclose(y, [R - 100.0, R - 0.5], atol=1e-12)


def test_menger_curvature():
    # Points on a circle of radius 2 (counter-clockwise): +0.5; clockwise: -0.5.
    a = np.array([[2.0, 0.0]])
    b = np.array([[0.0, 2.0]])
    c = np.array([[-2.0, 0.0]])
    assert menger_curvature(a, b, c) == pytest.approx([0.5])
    assert menger_curvature(c, b, a) == pytest.approx([-0.5])
    assert menger_curvature([0, 0], [1, 1], [2, 2]) == 0.0
    assert menger_curvature([0, 0], [0, 0], [2, 2]) == 0.0
    assert menger_curvature(P1, NOMINAL["left"][:2], NOMINAL["left"][2:]) > 0.0


def test_route_headings():
    assert route_headings("left") == (math.pi / 2, 3 * math.pi / 4, math.pi)
    assert route_headings("straight") == (math.pi / 2,) * 3
    assert route_headings("right")[0] == math.pi / 2 and route_headings("right")[2] == 0.0


@pytest.mark.parametrize("route", ["left", "straight", "right"])
def test_compiled_build_and_sample_equal_the_numpy_reference(route):
    """The compiled assembly and sampling (gtp_env.kernels.paths) give the same paths,
    feasible and infeasible rows alike, and the same samples as the numpy code,
    whether the batch holds one row or many."""
    rng = np.random.default_rng(17)
    base = {"left": [0.4, 83.8, -5.0, 85.25], "straight": [1.75, 83.5, 1.75, 87.0],
            "right": [2.5, 80.75, 5.0, 81.75]}[route]  # fmt: skip
    wp = np.array(base) + rng.uniform(-1.5, 1.5, (40, 4))
    wp[3] = [30.0, 60.0, -40.0, 10.0]  # absurd: infeasible
    ref = build_paths(route, wp, compiled=False)
    assert ref.feasible.any() and not ref.feasible.all()
    s = np.linspace(-260.0, 270.0, 301)
    for rows in (slice(0, 40), slice(3, 4), slice(10, 13)):
        fast = build_paths(route, wp[rows])
        for name in ("seg_start", "x0", "y0", "theta0", "kappa0", "dk", "length",
                     "max_abs_kappa", "curve_end", "s_end"):  # fmt: skip
            np.testing.assert_allclose(getattr(fast, name), getattr(ref, name)[rows],
                                       rtol=0, atol=1e-12, err_msg=name)  # fmt: skip
        np.testing.assert_array_equal(fast.feasible, ref.feasible[rows])
        one = build_path(route, tuple(wp[rows][0]), 3.5, 80.0)  # the unchecked single build
        for name in ("seg_start", "x0", "y0", "theta0", "kappa0", "dk", "length", "feasible",
                     "max_abs_kappa", "s_end"):  # fmt: skip
            np.testing.assert_array_equal(getattr(one, name), getattr(fast, name)[:1])
        for a, b in zip(fast.sample(s), ref.take(np.arange(40)[rows]).sample(s, compiled=False),
                        strict=True):  # fmt: skip
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-11)


def test_library_first_arc_starts_at_the_given_position_and_curvature():
    """pyclothoids stores the start position and curvature of a G2 fit as given:
    paths._fit_rows takes them from its inputs instead of three getter calls (not the heading,
    which the library may shift by 2 pi or an ulp)."""
    from pyclothoids._clothoids_cpp import G2solve3arc

    solver = G2solve3arc()
    rng = np.random.default_rng(5)
    for th0 in (math.pi / 2, 3 * math.pi / 4, math.pi / 4, 0.0):
        for _ in range(500):
            x0, y0, k0 = rng.uniform(-30, 30), rng.uniform(-90, 90), rng.uniform(-0.5, 0.5)
            try:
                solver.build(x0, y0, th0, k0, rng.uniform(-30, 30), rng.uniform(-90, 90),
                             rng.uniform(-7, 7), rng.uniform(-0.3, 0.3))  # fmt: skip
            except Exception:  # noqa: S112 (degenerate input: nothing stored to check)
                continue
            a = solver.getS0()
            assert (a.XStart(), a.YStart(), a.KappaStart()) == (x0, y0, k0)


@pytest.mark.parametrize("route", ROUTES)
def test_dense_sampling_steps_from_the_previous_sample(route):
    """On a vehicle's time series (short forward steps, stops, a step back, long jumps)
    the compiled sampling, which integrates short steps from the previous sample, gives
    the positions of the numpy reference (one integral from the segment start)."""
    rng = np.random.default_rng(23)
    lo, hi = BOXES[route]
    wp = rng.uniform(lo, hi, (30, 4))
    b = build_paths(route, wp)
    assert b.feasible.any()
    steps = rng.choice([0.0, 0.05, 0.3, 0.75, 0.99, 1.5, 4.0], size=(30, 400))
    steps[:, 200] = -2.0  # one step back
    s = -20.0 + np.cumsum(steps, axis=1)
    for a, r in zip(b.sample(s), b.sample(s, compiled=False), strict=True):
        np.testing.assert_allclose(a, r, rtol=0, atol=1e-11)


# ------------------------------------------------------- the uncached, unchecked route

_FIELDS = ("seg_start", "x0", "y0", "theta0", "kappa0", "dk", "length", "feasible",
           "max_abs_kappa", "curve_end", "s_end", "packed")  # fmt: skip


def _rows_with_edge_cases(route: str, rng: np.random.Generator) -> np.ndarray:
    """Box rows, rows far outside it (loops, misses), degenerate rows and duplicates."""
    lo, hi = BOXES[route]
    wp = np.concatenate([rng.uniform(lo, hi, (40, 4)), rng.uniform(-40.0, 120.0, (20, 4))])
    wp[41] = [L / 2, R, L / 2, R]  # everything on p1
    wp[42] = [L / 2, R, -5.0, 85.25]  # p2 on p1
    wp[43] = [0.4, 83.8, 0.4, 83.8]  # p3 on p2
    wp[44] = [0.4, 83.8 + 1e-10, -5.0, 85.25 - 4e-10]  # rounded to 1e-9 m before the fit
    wp[45] = wp[3]  # a duplicate
    return wp


@pytest.mark.parametrize("route", ROUTES)
def test_uncached_unchecked_build_equals_build_paths_bit_for_bit(route):
    """build_paths(check=False, cache=False), the solver's path store's route (one batched
    loop over the library fits, no LRU cache, no validation), gives build_paths' fields to
    the last bit, feasible and infeasible rows alike, and leaves the LRU cache alone."""
    from gtp_env.model.paths import _fit_curve, fit_cache_clear

    wp = _rows_with_edge_cases(route, np.random.default_rng(11))
    fit_cache_clear()
    want = build_paths(route, wp, L, R)
    assert want.feasible.any() and not want.feasible.all()
    fit_cache_clear()
    got = build_paths(route, wp, L, R, check=False, cache=False)
    assert _fit_curve.cache_info().currsize == 0
    for name in _FIELDS:
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.flags.c_contiguous == b.flags.c_contiguous, name
        np.testing.assert_array_equal(a, b, err_msg=name)
    with np.errstate(all="ignore"):  # the numpy reference on the NaN arcs of failed fits
        ref = build_paths(route, wp, L, R, compiled=False, check=False, cache=False)
    np.testing.assert_array_equal(ref.feasible, want.feasible)
    empty = build_paths(route, np.zeros((0, 4)), L, R, check=False, cache=False)
    assert len(empty) == 0 and empty.packed.shape == (7, 0, want.n_segments)


@pytest.mark.parametrize("route", ROUTES)
@pytest.mark.parametrize("cache", [True, False])
def test_a_library_fit_that_throws_is_infeasible(route, cache, monkeypatch):
    """A G2 fit whose library call throws (degenerate input) makes its row infeasible with
    the finite fallback geometry, on both routes to the fits; the other rows are as
    without the failure."""
    from gtp_env.model import paths as paths_module

    wp = np.array([NOMINAL[route], BOXES[route][0], BOXES[route][1]], dtype=float)
    paths_module.fit_cache_clear()
    clean = build_paths(route, wp, L, R, cache=cache, fitter="library")
    build, get_s0, get_sm, get_s1 = paths_module._solver()
    bad_target = wp[1, 2]  # every fit that ends at row 1's x3 throws

    def throwing_build(x0, y0, th0, k0, x1, y1, th1, k1):
        if x1 == bad_target:
            raise RuntimeError("G2solve3arc: degenerate")
        return build(x0, y0, th0, k0, x1, y1, th1, k1)

    monkeypatch.setattr(paths_module._local, "solver", (throwing_build, get_s0, get_sm, get_s1))
    paths_module.fit_cache_clear()
    got = build_paths(route, wp, L, R, cache=cache, fitter="library")
    paths_module.fit_cache_clear()
    assert clean.feasible[1] and not got.feasible[1]
    assert got.max_abs_kappa[1] == KAPPA_SENTINEL
    np.testing.assert_array_equal(got.theta0[1, 1:-1], math.pi / 2)  # the straight fallback
    for name in _FIELDS[:-1]:
        np.testing.assert_array_equal(getattr(got, name)[[0, 2]], getattr(clean, name)[[0, 2]])


@pytest.mark.parametrize("cache", [True, False])
def test_a_failed_compiled_fit_is_infeasible_whatever_was_fitted_before(cache):
    """The compiled fitter's failed fit (p2 on p1: the library throws there) makes its row
    infeasible with the straight fallback and the sentinel peak curvature, and the rows
    around it are the library's paths; the same rows in another order give the same paths
    (no state carried from one fit to the next)."""
    from gtp_env.model import paths as paths_module

    bad = [L / 2, R, -5.0, R + 5.25]  # p2 = p1
    wp = np.array([NOMINAL["left"], bad, BOXES["left"][1]], dtype=float)
    paths_module.fit_cache_clear()
    got = build_paths("left", wp, L, R, cache=cache)
    ref = build_paths("left", wp, L, R, cache=cache, fitter="library")
    flipped = build_paths("left", wp[::-1], L, R, cache=cache)
    paths_module.fit_cache_clear()
    assert not got.feasible[1] and got.feasible[[0, 2]].all()
    assert got.max_abs_kappa[1] == KAPPA_SENTINEL
    np.testing.assert_array_equal(got.theta0[1, 1:-1], math.pi / 2)
    np.testing.assert_allclose(got.packed[:, [0, 2]], ref.packed[:, [0, 2]], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(flipped.packed[:, ::-1], got.packed)


def test_unknown_fitter_is_refused_by_name():
    with pytest.raises(ValueError, match="fitter must be one of.*'pyclothoids'"):
        build_paths("left", np.array([NOMINAL["left"]]), fitter="pyclothoids")


def test_unchecked_build_still_validated_by_default():
    """check=False is opt-in: by default bad waypoints and scalars are refused by name."""
    with pytest.raises(ValueError, match=r"row\(s\) \[1\]"):
        build_paths("left", np.array([NOMINAL["left"], [np.nan, 83.0, -5.0, 85.0]]), cache=False)
    with pytest.raises(ValueError, match="lane_width"):
        build_paths("left", np.array([NOMINAL["left"]]), lane_width=-1.0, cache=False)
