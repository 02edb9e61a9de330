"""The compiled G2 fits (:mod:`gtp_env.kernels.g2fit`) against pyclothoids itself.

The reference is :func:`gtp_env.model.paths._fit_rows`, which calls the library's
``G2solve3arc().build`` row by row. The kernel must give the same status sign on every
row (the same status, in fact) and, on solved rows, every raw entry within ``REL_TOL``
relative; fed to the compiled assembly, both raws must give the same ``feasible`` flags
and segments within ``SEG_TOL``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyclothoids._clothoids_cpp import G2solve3arc

from gtp_env.config import ScenarioConfig
from gtp_env.kernels import g2fit
from gtp_env.model import paths as P

ROUTES = ("left", "straight", "right")
N_ROWS = 2000
"""Rows drawn from each route's strategy box per test."""
REL_TOL = 1e-9
"""Largest accepted relative difference of a raw entry on solved rows [-]."""
SEG_TOL = 1e-9
"""Largest accepted difference of an assembled segment field [m, rad, 1/m, 1/m^2]."""
R = 80.0
LANE_WIDTH = 3.5
X1 = LANE_WIDTH / 2.0


def _box(route: str, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The route's waypoint box (x2, y2, x3, y3) [m], canonical frame, grown by ``margin``."""
    box = ScenarioConfig().strategy_boxes[route]
    shift = np.array([0.0, R, 0.0, R])
    return box.low[:4] + shift - margin, box.high[:4] + shift + margin


def _rows(route: str, seed: int, n: int = N_ROWS, margin: float = 0.0) -> np.ndarray:
    lo, hi = _box(route, margin)
    wp = np.random.default_rng(seed).uniform(lo, hi, size=(n, 4))
    return np.round(wp, 9)  # as build_paths rounds them


def _library(route: str, wp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    cols = wp[:, 2:] if route == "right" else wp
    statuses, params = P._fit_rows(route, LANE_WIDTH, R, cols.tolist())
    raw = np.frombuffer(params, dtype=np.float64).reshape(wp.shape[0], -1)
    return np.array(statuses, dtype=np.int64), raw


def _kernel(route: str, wp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    th1, th2, th3 = P.route_headings(route)
    return g2fit.fit_rows(g2fit.ROUTE_CODES[route], X1, R, th1, th2, th3, wp)


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest ``|a - b| / |a|`` (0 where equal, NaN-equal counts as equal)."""
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    with np.errstate(all="ignore"):
        rel = np.where(same, 0.0, np.abs(a - b) / np.abs(a))
    return float(np.max(rel, initial=0.0)) if rel.size else 0.0


def _check_rows(route: str, wp: np.ndarray) -> tuple[np.ndarray, float]:
    """Assert the kernel's fits equal the library's; return the statuses and max rel diff."""
    st_l, raw_l = _library(route, wp)
    st_k, raw_k = _kernel(route, wp)
    assert raw_k.shape == raw_l.shape
    np.testing.assert_array_equal(st_k >= 0, st_l >= 0, err_msg=f"{route}: status sign")
    np.testing.assert_array_equal(st_k, st_l, err_msg=f"{route}: Newton steps")
    ok = st_l >= 0
    rel = _max_rel(raw_l[ok], raw_k[ok])
    assert rel <= REL_TOL, f"{route}: max relative difference {rel:.3g} > {REL_TOL}"
    # solved rows are finite; a failed row has a fit whose 18 entries are all NaN
    assert np.isfinite(raw_k[ok]).all()
    fits = raw_k[~ok].reshape(-1, raw_k.shape[1] // 18, 18)
    assert np.isnan(fits).all(axis=2).any(axis=1).all()
    return st_l, rel


@pytest.mark.parametrize("route", ROUTES)
def test_box_rows_match_library(route):
    _check_rows(route, _rows(route, seed=1900 + ROUTES.index(route)))


@pytest.mark.parametrize("route", ROUTES)
def test_rows_outside_the_box_match_library(route):
    near = _rows(route, seed=1910 + ROUTES.index(route), n=500, margin=5.0)
    lo, hi = np.array([-30.0, R - 30.0, -30.0, R - 30.0]), np.array([30.0, R + 30, 30.0, R + 30])
    wide = np.round(np.random.default_rng(1920).uniform(lo, hi, size=(500, 4)), 9)
    _check_rows(route, np.concatenate([near, wide]))


def _edge_rows() -> np.ndarray:
    y = R
    rows = [
        [X1, y, -5.0, y + 5.25],  # p2 = p1
        [0.4, y + 3.8, 0.4, y + 3.8],  # p3 = p2
        [X1, y, X1, y],  # all three coincide
        [X1, y + 1e-12, -5.0, y + 5.0],  # p2 = p1 after rounding to 1e-9 m
        [X1, y + 1e-9, -5.0, y + 5.0],  # p2 1e-9 m past p1
        [X1 + 1e-9, y, -5.0, y + 5.0],
        [X1, y + 3.0, X1, y + 7.0],  # collinear on the lane centre
        [1.75, y + 3.5, 1.75, y + 7.0],
        [X1, y - 3.0, X1, y - 7.0],  # behind the stop line
        [X1, y + 3.0, X1, y + 1.0],  # p3 between p1 and p2
        [X1, y + 1e-7, X1, y + 2e-7],  # tiny
        [1e6, 1e6, -1e6, 1e6],  # far away
        [X1, y + 1e8, X1, y + 2e8],
        [-5.0, y, 5.0, y],
        [X1, y - 5.0, -5.0, y - 5.0],
        [X1 + 20.0, y, X1 + 40.0, y],
        [X1, y + 3.0, X1 + 1e-9, y + 3.0],
    ]
    return np.round(np.array(rows), 9)


@pytest.mark.parametrize("route", ROUTES)
def test_edge_cases_match_library(route):
    wp = _edge_rows()
    if route == "right":  # p3 = p1, the right turn's degenerate case
        wp = np.concatenate([wp, [[0.0, 0.0, X1, R], [0.0, 0.0, X1, R + 1e-12]]])
    status, _ = _check_rows(route, wp)
    assert (status < 0).any(), "the edge cases include fits the library fails"
    assert (status >= 0).any()


@pytest.mark.parametrize("route", ROUTES)
def test_same_inputs_give_the_same_bits(route):
    """Given the very same inputs (kappa2 from the C library's hypot, as the kernel computes
    it), the kernel reproduces the library's fits to the last bit."""
    wp = _rows(route, seed=1930, n=300)
    th1, th2, th3 = P.route_headings(route)
    g = G2solve3arc()
    st_k, raw_k = _kernel(route, wp)
    for i, (x2, y2, x3, y3) in enumerate(wp.tolist()):
        if route == "right":
            fits = [(X1, R, th1, 0.0, x3, y3, th3, 0.0)]
        else:
            ax, ay, bx, by = x2 - X1, y2 - R, x3 - x2, y3 - y2
            den = np.hypot(ax, ay) * np.hypot(bx, by) * np.hypot(x3 - X1, y3 - R)
            k2 = float(2.0 * (ax * by - ay * bx) / den)
            fits = [(X1, R, th1, 0.0, x2, y2, th2, k2), (x2, y2, th2, k2, x3, y3, th3, 0.0)]
        for f, args in enumerate(fits):
            st = g.build(*args)
            a, m, b = g.getS0(), g.getSM(), g.getS1()
            lib = [a.ThetaStart(), a.dk(), a.length(), m.dk(), m.length(), b.dk(), b.length()]
            base = 18 * f
            mine = raw_k[
                i, [base + 2, base + 4, base + 5, base + 10, base + 11, base + 16, base + 17]
            ]
            assert st >= 0
            assert mine.tolist() == lib, f"{route} row {i} fit {f}: {mine.tolist()} != {lib}"
            assert args[3] == raw_k[i, base + 3]


@pytest.mark.parametrize("route", ROUTES)
def test_assembled_paths_match(route):
    wp = np.concatenate([_rows(route, seed=1940, n=1000), _rows(route, 1941, 200, 5.0)])
    wp = np.concatenate([wp, _edge_rows()])
    st_l, raw_l = _library(route, wp)
    st_k, raw_k = _kernel(route, wp)
    args = (LANE_WIDTH, R, 250.0, 250.0)
    lib = P._assemble_compiled(route, wp, st_l, np.ascontiguousarray(raw_l), *args)
    ker = P._assemble_compiled(route, wp, st_k, raw_k, *args)
    np.testing.assert_array_equal(ker.feasible, lib.feasible)
    assert (~lib.feasible).any() and lib.feasible.any()
    err = np.max(np.abs(ker.packed - lib.packed))
    assert err <= SEG_TOL, f"{route}: segments differ by {err:.3g}"
    # all rows: a failed fit's arcs are NaN here, infinite in the library (its partial
    # solution): both give the sentinel
    np.testing.assert_allclose(ker.max_abs_kappa, lib.max_abs_kappa, rtol=REL_TOL, atol=0)
    np.testing.assert_allclose(ker.curve_end, lib.curve_end, rtol=0, atol=SEG_TOL)


def test_preallocated_and_two_column_calls_agree():
    wp = _rows("left", seed=1950, n=200)
    th1, th2, th3 = P.route_headings("left")
    st, raw = g2fit.fit_rows(0, X1, R, th1, th2, th3, wp)
    st2 = np.full(200, 7, dtype=np.int64)
    raw2 = np.full((200, 36), math.inf)
    g2fit.fit_rows_into(0, X1, R, th1, th2, th3, wp, st2, raw2)
    np.testing.assert_array_equal(st2, st)
    np.testing.assert_array_equal(raw2, raw)
    wr = _rows("right", seed=1951, n=200)
    th1, th2, th3 = P.route_headings("right")
    a = g2fit.fit_rows(2, X1, R, th1, th2, th3, wr)
    b = g2fit.fit_rows(2, X1, R, th1, th2, th3, np.ascontiguousarray(wr[:, 2:]))
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_bad_arguments_name_the_bad_value():
    th1, th2, th3 = P.route_headings("left")
    with pytest.raises(ValueError, match="route_code"):
        g2fit.fit_rows(3, X1, R, th1, th2, th3, np.zeros((1, 4)))
    with pytest.raises(ValueError, match=r"\(N, 4\), got \(2, 3\)"):
        g2fit.fit_rows(0, X1, R, th1, th2, th3, np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"\(N, 2 or 4\), got \(4,\)"):
        g2fit.fit_rows(2, X1, R, th1, th2, th3, np.zeros(4))
    # lists and integer arrays are converted
    a = g2fit.fit_rows(2, X1, R, th1, th2, th3, [[5, 82]])
    b = g2fit.fit_rows(2, X1, R, th1, th2, th3, np.array([[5.0, 82.0]]))
    np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.parametrize("route", ROUTES)
def test_fits_do_not_depend_on_the_rows_before(route):
    """The kernel's caches (a = 0 integrals by b) never change a result: any row order,
    any row alone, the same bits."""
    wp = np.concatenate([_rows(route, seed=1960, n=300), _edge_rows()])
    st, raw = _kernel(route, wp)
    perm = np.random.default_rng(1961).permutation(wp.shape[0])
    st_p, raw_p = _kernel(route, wp[perm])
    np.testing.assert_array_equal(st_p, st[perm])
    np.testing.assert_array_equal(raw_p, raw[perm])
    for i in range(0, wp.shape[0], 37):
        one = _kernel(route, wp[i : i + 1])
        np.testing.assert_array_equal(one[1][0], raw[i])
