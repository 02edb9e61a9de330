"""Clothoid paths through a strategy's waypoints (paper eqs. 1-2, "Clothoid Fitting").

A path is ``T = L1 (+) S2 (+) L3``: a straight approach ``L1`` ending at the
turn start ``p1``, a curve ``S2`` of clothoid arcs through ``p2`` to ``p3``,
and a straight exit ``L3`` leaving ``p3`` along ``theta3``.

Frame
-----
Everything here is in the vehicle's **canonical frame** (DESIGN.md section 2):
the vehicle approaches from the south driving north on the lane centre
``x = l/2`` (``l`` the lane width); the stop line is ``y = R``; the
intersection box is ``x in [-l, l]``, ``y in [R, R + 2l]``. Other approaches are
rotations of this frame, handled by the caller. The turn starts at
``p1 = (l/2, R, pi/2)``. Angles are radians counter-clockwise from ``+x``;
curvature is positive for a left (counter-clockwise) bend.

Arc length ``s`` runs along the path with ``s = 0`` at ``p1`` (``s < 0`` on the
approach). ``L1`` starts at ``s = -approach_length``; ``L3`` has length
``exit_length``.

Routes (DESIGN.md sections 3-4)
-------------------------------
- ``"left"``: headings ``(pi/2, 3pi/4, pi)``. ``S2 = G2(p1 -> p2) (+) G2(p2 -> p3)``
  with Bertolazzi's three-arc G2 solver (pyclothoids), curvature 0 at ``p1``
  and ``p3`` and a shared curvature ``kappa2`` at ``p2``, the signed Menger
  curvature of p1, p2, p3 **[choice: kappa2-menger]**: position, heading and curvature are
  continuous at every junction (eq. 1). Six clothoid arcs.
- ``"straight"``: all headings ``pi/2`` (``p2``/``p3`` allow lateral shifts);
  same two-G2 construction (``kappa2 = 0`` when the waypoints are collinear).
- ``"right"``: headings ``theta1 = pi/2``, ``theta3 = 0``; **one** G2 curve
  ``p1 -> p3`` (three arcs). ``p2`` is unused (its columns are ignored);
  ``route_headings`` reports ``theta2 = pi/4`` for reference only.

A strategy's waypoint part is a float array ``(N, 4) = [x2, y2, x3, y3]``
(canonical frame, metres).

Feasibility **[choice: infeasible-paths]**
------------------------------------------
A strategy is infeasible (``feasible = False``) when the G2 solver returns a
negative status, any arc parameter is non-finite, a G2 fit's end pose (position,
heading, curvature) misses its target (``p2`` or ``p3``) or a fit's start misses its
given pose by more than ``1e-6`` (heading compared without wrapping, so a curve that
comes back with an extra ``2 pi`` counts as a miss), or the curve loops: total absolute turning of
``S2`` above ``|theta3 - theta1| + pi``, or ``S2`` longer than three times the
waypoint polyline (``p1-p2-p3``; ``p1-p3`` for ``"right"``). Infeasible
strategies never raise. Their geometry is replaced by a finite fallback: the
straight continuation of the approach (all segments heading north on
``x = l/2`` with zero curvature, still ``K`` segments; the curve part is the
polyline length split evenly over the arcs), so rollouts stay NaN-free. Their
``max_abs_kappa`` is the measured value when finite, capped at
``KAPPA_SENTINEL`` (1e3 1/m), else ``KAPPA_SENTINEL``. The curvature limit
``kappa_max`` is *not* part of ``feasible``: it is a constraint of the payoff,
read from ``max_abs_kappa``.

Evaluation
----------
Sampling is vectorized numpy on the closed-form parameters of each segment
(``x0, y0, theta0, kappa0, dk, length``): heading and curvature are exact
(``theta = theta0 + kappa0 sigma + dk sigma^2 / 2``, ``kappa = kappa0 + dk sigma``),
positions integrate ``cos``/``sin`` of the heading by Gauss-Legendre
quadrature (``N_QUAD`` nodes; about 1e-13 m on the arcs met here, exact on
straight segments, which take the closed form directly). No per-point
library calls. Within a G2 fit, each arc starts at the computed end of the one
before (the library gives each arc's sharpness and length; its own arc starts agree
with that chain to about 4e-10 m): position, heading and curvature are continuous by
construction. The compiled sampling integrates a vehicle's next instant from its
previous one when the step is short (:mod:`gtp_env.kernels.paths`), within 1e-11 m
of this reference.
"""

from __future__ import annotations

import functools
import math
import struct
import threading
from dataclasses import dataclass

import numpy as np
from pyclothoids._clothoids_cpp import ClothoidCurve, G2solve3arc

from gtp_env.kernels import g2fit
from gtp_env.kernels import paths as path_kernel
from gtp_env.model.frozen import frozen

__all__ = [
    "FITTERS",
    "KAPPA_SENTINEL",
    "N_QUAD",
    "ROUTES",
    "PathBatch",
    "build_path",
    "build_paths",
    "fit_cache_clear",
    "menger_curvature",
    "route_headings",
]

ROUTES = ("left", "straight", "right")
"""Route names, in the canonical frame of the vehicle."""

FITTERS = ("compiled", "library")
"""Who fits the G2 curves **[choice: g2-compiled-fit]**: ``"compiled"`` (default), the
numba port of pyclothoids' three-arc solver (:mod:`gtp_env.kernels.g2fit`: the library's
operations in its order, the same bits given the same inputs, a few times faster and batched
over rows), or ``"library"``: pyclothoids itself, one call per fit (the reference the tests
hold the port to, ``tests/kernels/test_g2fit.py``)."""

KAPPA_SENTINEL = 1e3
"""``max_abs_kappa`` reported for infeasible fits without a finite measure [1/m]."""

N_QUAD = path_kernel.N_QUAD
"""Gauss-Legendre nodes per position integral."""

JUNCTION_TOL = 1e-6
"""Largest accepted pose mismatch at a junction [m, rad, 1/m]."""

MAX_LENGTH_RATIO = 3.0
"""An ``S2`` longer than this many times the waypoint polyline counts as a loop."""

CHAIN_REFERENCE_PANELS = 16
"""Gauss-Legendre panels of the numpy reference's chained arc starts (the compiled
assembly adapts them to the arc: ``path_kernel.CHAIN_PANEL_TURN``)."""

_ROUND_DIGITS = 9
"""Waypoints are rounded to 1e-9 m before fitting (cache key and fit input)."""

_CACHE_SIZE = 4096
"""Bound of the per-process LRU cache of fitted curves (keyed on rounded waypoints)."""

_GL_U = path_kernel.GL_U  # nodes on [0, 1]
_GL_W2 = path_kernel.GL_W2  # weights for [0, 1]

_HALF_PI = math.pi / 2.0
_HEADINGS = {
    "left": (_HALF_PI, 3.0 * math.pi / 4.0, math.pi),
    "straight": (_HALF_PI, _HALF_PI, _HALF_PI),
    "right": (_HALF_PI, math.pi / 4.0, 0.0),
}
_N_ARCS = {"left": 6, "straight": 6, "right": 3}
_PACK_ARCS = {n: struct.Struct(f"{6 * n}d") for n in (3, 6)}
"""Native float64 layout of n arcs' parameters (what np.frombuffer reads back)."""

_local = threading.local()


def _check_route(route: str) -> None:
    if route not in ROUTES:
        raise ValueError(f"unknown route {route!r}: expected one of {ROUTES}")


def route_headings(route: str) -> tuple[float, float, float]:
    """Fixed headings ``(theta1, theta2, theta3)`` of a route [rad], canonical frame.

    Args:
        route: one of ``ROUTES``.

    Returns:
        ``(theta1, theta2, theta3)``. For ``"right"`` the curve has no middle
        waypoint; ``theta2 = pi/4`` is reported for reference only.

    Raises:
        ValueError: unknown route.
    """
    _check_route(route)
    return _HEADINGS[route]


def menger_curvature(p1, p2, p3) -> np.ndarray:
    """Signed Menger curvature of three points, vectorized.

    ``kappa = 2 cross(p2 - p1, p3 - p2) / (|p2 - p1| |p3 - p2| |p3 - p1|)``:
    the inverse radius of the circle through the points, positive when
    ``p1 -> p2 -> p3`` turns counter-clockwise (left).

    Args:
        p1, p2, p3: points, array-likes of shape ``(..., 2)`` (broadcast).

    Returns:
        Curvature [1/m], shape ``(...)``. 0 for collinear points and where two
        points coincide (the circle is undefined there) **[choice: menger-degenerate]**.
    """
    p1 = np.asarray(p1, dtype=float)
    p2 = np.asarray(p2, dtype=float)
    p3 = np.asarray(p3, dtype=float)
    a = p2 - p1
    b = p3 - p2
    c = p3 - p1
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    den = np.hypot(a[..., 0], a[..., 1]) * np.hypot(b[..., 0], b[..., 1])
    den = den * np.hypot(c[..., 0], c[..., 1])
    ok = den > 0.0
    safe = np.where(ok, den, 1.0)
    return np.where(ok, 2.0 * cross / safe, 0.0)


def _menger_scalar(x1, y1, x2, y2, x3, y3) -> float:
    ax, ay = x2 - x1, y2 - y1
    bx, by = x3 - x2, y3 - y2
    den = math.hypot(ax, ay) * math.hypot(bx, by) * math.hypot(x3 - x1, y3 - y1)
    if not den > 0.0:
        return 0.0
    return 2.0 * (ax * by - ay * bx) / den


# ----------------------------------------------------------------------------- fitting


_ARC_DK, _ARC_LENGTH, _ARC_THETA0 = ClothoidCurve.dk, ClothoidCurve.length, ClothoidCurve.ThetaStart
"""The arc getters :func:`_fit_rows` reads, unbound (no attribute lookup per arc)."""
_NAN_ARCS = (math.nan,) * 18
_FIT_FAILED = -1000
"""Status of a G2 fit whose library call threw (degenerate input): infeasible."""


def _solver() -> tuple:
    """This thread's G2 solver, as its methods ``(build, getS0, getSM, getS1)`` bound once."""
    s = getattr(_local, "solver", None)
    if s is None:
        g = G2solve3arc()
        s = _local.solver = (g.build, g.getS0, g.getSM, g.getS1)
    return s


def _fit_rows(route: str, lane_width: float, R: float, rows) -> tuple[list[int], bytes]:
    """Raw library fits of ``S2`` for rounded waypoint rows, one after the other, uncached.

    Args:
        route: one of ``ROUTES``.
        lane_width, R: the road [m] (``p1 = (lane_width / 2, R)``).
        rows: sequences of floats: ``(x2, y2, x3, y3)`` [m], ``(x3, y3)`` for ``"right"``.

    Returns:
        ``(statuses, params)``: each row's smallest solver status and the bytes of the
        rows' ``n_arcs * 6`` float64 ``(x0, y0, theta0, kappa0, dk, length)`` per arc, row
        after row (native layout: ``np.frombuffer`` reads them back).

    Each G2 fit is one library ``build`` and the reads of its three arcs. Only the arcs'
    sharpness and length and the first arc's heading are read: the first arc starts at
    the given position and curvature, which the library stores as given
    (``tests/model/test_paths.py`` checks it; the heading it may shift by 2 pi or an ulp),
    and the start pose of the second and third arcs is the end of the arc before, which
    the assembly computes (:func:`gtp_env.kernels.paths.assemble`); their slots hold 0.
    A fit whose library call throws (degenerate input) gets status ``_FIT_FAILED`` and NaN
    arcs. Two-G2 routes meet at ``p2`` with the signed Menger curvature of ``p1, p2, p3``
    (:func:`menger_curvature`).
    """
    th1, th2, th3 = _HEADINGS[route]
    x1, y1 = lane_width / 2.0, R
    build, get_s0, get_sm, get_s1 = _solver()
    dk, length, theta0 = _ARC_DK, _ARC_LENGTH, _ARC_THETA0
    hypot = math.hypot
    statuses: list[int] = []
    chunks: list[bytes] = []
    if route == "right":
        pack = _PACK_ARCS[3].pack
        for x3, y3 in rows:
            try:
                st = int(build(x1, y1, th1, 0.0, x3, y3, th3, 0.0))
                a, m, b = get_s0(), get_sm(), get_s1()
                chunks.append(
                    pack(x1, y1, theta0(a), 0.0, dk(a), length(a), 0.0, 0.0, 0.0, 0.0,
                         dk(m), length(m), 0.0, 0.0, 0.0, 0.0, dk(b), length(b))
                )  # fmt: skip
            except Exception:  # the C++ solver may throw on degenerate input: infeasible
                st = _FIT_FAILED
                chunks.append(pack(*_NAN_ARCS))
            statuses.append(st)
        return statuses, b"".join(chunks)
    pack = _PACK_ARCS[6].pack
    for x2, y2, x3, y3 in rows:
        # kappa2: the signed Menger curvature of p1, p2, p3 (0 where it is undefined)
        ax, ay = x2 - x1, y2 - y1
        bx, by = x3 - x2, y3 - y2
        den = hypot(ax, ay) * hypot(bx, by) * hypot(x3 - x1, y3 - y1)
        k2 = 2.0 * (ax * by - ay * bx) / den if den > 0.0 else 0.0
        try:  # G2(p1 -> p2)
            st_a = int(build(x1, y1, th1, 0.0, x2, y2, th2, k2))
            a, m, b = get_s0(), get_sm(), get_s1()
            fa = (x1, y1, theta0(a), 0.0, dk(a), length(a), 0.0, 0.0, 0.0, 0.0,
                  dk(m), length(m), 0.0, 0.0, 0.0, 0.0, dk(b), length(b))  # fmt: skip
        except Exception:
            st_a, fa = _FIT_FAILED, _NAN_ARCS
        try:  # G2(p2 -> p3)
            st_b = int(build(x2, y2, th2, k2, x3, y3, th3, 0.0))
            a, m, b = get_s0(), get_sm(), get_s1()
            chunks.append(
                pack(*fa, x2, y2, theta0(a), k2, dk(a), length(a), 0.0, 0.0, 0.0, 0.0,
                     dk(m), length(m), 0.0, 0.0, 0.0, 0.0, dk(b), length(b))
            )  # fmt: skip
        except Exception:
            st_b = _FIT_FAILED
            chunks.append(pack(*fa, *_NAN_ARCS))
        statuses.append(st_a if st_a <= st_b else st_b)
    return statuses, b"".join(chunks)


def _fit_compiled(route: str, lane_width: float, R: float, rows: np.ndarray) -> tuple:
    """:func:`_fit_rows`' fits by the compiled port (:mod:`gtp_env.kernels.g2fit`), as arrays.

    Args:
        rows: float64 ``(N, 4)`` rounded waypoints ``(x2, y2, x3, y3)`` [m] (``(N, 2)``
            ``(x3, y3)`` also for ``"right"``).

    Returns:
        ``(status, raw)``: int64 (N,) and float64 (N, n_arcs * 6), the layout of
        :func:`_fit_rows`. A fit that fails has NaN arcs (the library would leave its
        previous fit's arcs in place), so its path gets ``KAPPA_SENTINEL`` as its peak
        curvature whatever was fitted before.
    """
    th1, th2, th3 = _HEADINGS[route]
    return g2fit.fit_rows(path_kernel.ROUTE_CODES[route], lane_width / 2.0, R, th1, th2, th3, rows)


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _fit_curve(
    route: str, lane_width: float, R: float, wp: tuple[float, ...], fitter: str = "compiled"
) -> tuple:
    """The fit of one rounded waypoint tuple (``(x2, y2, x3, y3)``, ``(x3, y3)`` for
    ``"right"``) by ``fitter``, in a bounded LRU cache.

    Returns:
        ``(status, params)``: the smallest solver status and the bytes of ``n_arcs * 6``
        float64 ``(x0, y0, theta0, kappa0, dk, length)`` per arc (a batch joins them
        into one array at once).
    """
    if fitter == "library":
        statuses, params = _fit_rows(route, lane_width, R, (wp,))
        return statuses[0], params
    status, raw = _fit_compiled(route, lane_width, R, np.array([wp], dtype=np.float64))
    return int(status[0]), raw.tobytes()


def fit_cache_clear() -> None:
    """Empty the LRU cache of fitted curves."""
    _fit_curve.cache_clear()


# ------------------------------------------------------------------------- closed form


def _arc_end(x0, y0, th0, k0, dk, length, panels: int = 1):
    """Closed-form end pose of arcs (any shape, broadcast): (x, y, theta, kappa); the
    position by ``panels`` Gauss-Legendre panels of ``N_QUAD`` nodes."""
    h = length / panels
    u = h[..., None, None] * (np.arange(panels)[:, None] + _GL_U)  # (..., panels, nodes)
    th = th0[..., None, None] + k0[..., None, None] * u + 0.5 * dk[..., None, None] * u * u
    x = x0 + h * (np.cos(th) @ _GL_W2).sum(axis=-1)
    y = y0 + h * (np.sin(th) @ _GL_W2).sum(axis=-1)
    return x, y, th0 + k0 * length + 0.5 * dk * length * length, k0 + dk * length


def _abs_turning(k0, dk, length):
    """Exact integral of |kappa| over arcs whose curvature is linear in s."""
    k1 = k0 + dk * length
    a0, a1 = np.abs(k0), np.abs(k1)
    same = k0 * k1 >= 0.0
    tot = a0 + a1
    cross = np.where(tot > 0.0, (k0 * k0 + k1 * k1) / np.where(tot > 0.0, tot, 1.0), 0.0)
    return 0.5 * length * np.where(same, tot, cross)


# -------------------------------------------------------------------------- the batch


@dataclass(frozen=True)
class PathBatch:
    """N paths of one route, each K segments (L1, clothoid arcs..., L3) of closed-form parameters.

    All arrays are in the canonical frame. ``K = 8`` for ``"left"`` and
    ``"straight"`` (1 + 6 + 1), ``K = 5`` for ``"right"`` (1 + 3 + 1).
    Segments may have zero length (the solver returns such arcs for straight
    lines); sampling skips them.
    """

    seg_start: np.ndarray
    """(N, K) arc length where each segment starts [m]; s = 0 at p1; ``seg_start[:, 0] = -approach_length``."""
    x0: np.ndarray
    """(N, K) segment start x [m]."""
    y0: np.ndarray
    """(N, K) segment start y [m]."""
    theta0: np.ndarray
    """(N, K) segment start heading [rad] (continuous along the path, not wrapped)."""
    kappa0: np.ndarray
    """(N, K) segment start curvature [1/m]."""
    dk: np.ndarray
    """(N, K) curvature rate (sharpness) [1/m^2]."""
    length: np.ndarray
    """(N, K) segment length [m]."""
    feasible: np.ndarray
    """(N,) bool: the fit succeeded and did not loop."""
    max_abs_kappa: np.ndarray
    """(N,) max |kappa| over S2 [1/m], exact (finite; see the module docstring for infeasible rows)."""
    curve_end: np.ndarray
    """(N,) s where S2 ends and L3 starts [m] (= length of S2)."""
    s_end: np.ndarray
    """(N,) last s of the path [m] (= curve_end + exit_length)."""

    def __len__(self) -> int:
        return int(self.seg_start.shape[0])

    @functools.cached_property
    def packed(self) -> np.ndarray:
        """``(7, N, K)``: seg_start, x0, y0, theta0, kappa0, dk, length stacked (for the
        compiled kernels: one argument instead of seven)."""
        return np.stack(
            [self.seg_start, self.x0, self.y0, self.theta0, self.kappa0, self.dk, self.length]
        )

    @property
    def n_segments(self) -> int:
        """K, the number of segments per path."""
        return int(self.seg_start.shape[1])

    def take(self, indices) -> PathBatch:
        """Sub-batch of the given rows (integer indices or a boolean mask)."""
        idx = np.asarray(indices)
        if idx.ndim == 0:
            idx = idx[None]
        return PathBatch(**{name: getattr(self, name)[idx] for name in self.__dataclass_fields__})

    # -- evaluation ------------------------------------------------------------------

    def _queries(self, s) -> np.ndarray:
        """Arc-length queries as a finite (N, T) float64 array (a (T,) row is shared)."""
        n = self.seg_start.shape[0]
        s = np.asarray(s, dtype=np.float64)
        if s.ndim == 0:
            s = s[None]
        if s.ndim == 1:
            s = np.broadcast_to(s, (n, s.shape[0]))
        elif s.ndim != 2 or s.shape[0] != n:
            raise ValueError(f"s must have shape (T,) or (N, T) with N = {n}, got {s.shape}")
        if not np.isfinite(s).all():
            raise ValueError("s must be finite")
        return s

    def _locate(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Flat segment index and local arc length ``sigma`` for each query."""
        n, k = self.seg_start.shape
        s = self._queries(s)
        # [choice: clamp-to-path] s outside the path is clamped onto it (L1 and L3 are long enough).
        s = np.clip(s, self.seg_start[:, :1], self.s_end[:, None])
        idx = np.zeros(s.shape, dtype=np.intp)
        for j in range(1, k):
            idx += s >= self.seg_start[:, j : j + 1]
        flat = idx + (np.arange(n, dtype=np.intp) * k)[:, None]
        sigma = s - self.seg_start.ravel()[flat]
        return flat, sigma

    def heading_curvature(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Heading [rad] and curvature [1/m] at arc lengths ``s``.

        Args:
            s: ``(N, T)`` or ``(T,)`` (shared by all rows) arc lengths [m];
                clamped into ``[seg_start[:, 0], s_end]``.

        Returns:
            ``theta, kappa``, each ``(N, T)``; heading is continuous (unwrapped).
        """
        flat, sigma = self._locate(s)
        k0 = self.kappa0.ravel()[flat]
        dk = self.dk.ravel()[flat]
        theta = self.theta0.ravel()[flat] + sigma * (k0 + 0.5 * dk * sigma)
        return theta, k0 + dk * sigma

    def sample(
        self, s, compiled: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pose and curvature at arc lengths ``s``.

        Args:
            s: ``(N, T)`` or ``(T,)`` (shared by all rows) arc lengths [m];
                clamped into ``[seg_start[:, 0], s_end]``.
            compiled: run the compiled loop of :mod:`gtp_env.kernels.paths`
                (False: the vectorized numpy reference; same values).

        Returns:
            ``x, y, theta, kappa``, each ``(N, T)`` [m, m, rad, 1/m].
        """
        if compiled:
            xc, yc, thc, kappa, _, _, _ = self.sample_world(s, 0.0, 0.0, 0.0)
            return xc, yc, thc, kappa
        flat, sigma = self._locate(s)
        th0 = self.theta0.ravel()[flat]
        k0 = self.kappa0.ravel()[flat]
        dk = self.dk.ravel()[flat]
        theta = th0 + sigma * (k0 + 0.5 * dk * sigma)
        kappa = k0 + dk * sigma
        # Straight segments in closed form; clothoid arcs by Gauss-Legendre.
        x = self.x0.ravel()[flat] + sigma * np.cos(self.theta0).ravel()[flat]
        y = self.y0.ravel()[flat] + sigma * np.sin(self.theta0).ravel()[flat]
        curved = (k0 != 0.0) | (dk != 0.0)
        if curved.any():
            sg = sigma[curved]
            u = sg[:, None] * _GL_U
            th = th0[curved][:, None] + u * (k0[curved][:, None] + 0.5 * dk[curved][:, None] * u)
            fl = flat[curved]
            x[curved] = self.x0.ravel()[fl] + sg * (np.cos(th) @ _GL_W2)
            y[curved] = self.y0.ravel()[fl] + sg * (np.sin(th) @ _GL_W2)
        return x, y, theta, kappa

    def sample_world(self, s, phi: float, cx: float, cy: float) -> tuple[np.ndarray, ...]:
        """Canonical pose, curvature and world pose at arc lengths ``s``, in one compiled pass.

        Args:
            s: ``(N, T)`` or ``(T,)`` arc lengths [m] (clamped onto the path).
            phi: rotation of the world frame about ``(cx, cy)`` [rad] (see
                :mod:`gtp_env.geometry.frames`; 0 for the identity).

        Returns:
            ``xc, yc, thetac, kappa, x, y, theta``, each ``(N, T)`` [m, m, rad, 1/m, m, m, rad].
        """
        s = self._queries(s)
        out = [np.empty(s.shape) for _ in range(7)]
        path_kernel.sample(
            self.seg_start,
            self.x0,
            self.y0,
            self.theta0,
            self.kappa0,
            self.dk,
            self.s_end,
            s,
            _GL_U,
            _GL_W2,
            float(phi),
            float(cx),
            float(cy),
            *out,
        )
        return tuple(out)


# ---------------------------------------------------------------------------- builder


def build_paths(
    route: str,
    waypoints: np.ndarray,
    lane_width: float = 3.5,
    R: float = 80.0,
    approach_length: float = 250.0,
    exit_length: float = 250.0,
    compiled: bool = True,
    *,
    check: bool = True,
    cache: bool = True,
    fitter: str = "compiled",
) -> PathBatch:
    """Fit the paths ``L1 (+) S2 (+) L3`` of N strategies of one route (eqs. 1-2).

    Args:
        route: one of ``ROUTES``.
        waypoints: ``(N, 4)`` array ``[x2, y2, x3, y3]`` [m], canonical frame
            (``x2, y2`` ignored for ``"right"``). Rounded to 1e-9 m before fitting.
        lane_width: lane width ``l`` [m]; ``p1 = (l/2, R)``.
        R: distance of the stop line / turn start ``y = R`` [m].
        approach_length: length of ``L1`` [m] (``s`` starts at ``-approach_length``).
        exit_length: length of ``L3`` [m].
        compiled: assemble and check the segments in the compiled loop of
            :mod:`gtp_env.kernels.paths` (False: the vectorized numpy reference;
            same values).
        check: validate the arguments (False: the caller knows the route valid, the
            waypoints a finite float ``(N, 4)`` array and the scalars finite and
            positive, as the solver's searches do; the same result).
        cache: look each row's library fit up in the process's bounded LRU cache
            (keyed on the rounded waypoints) and keep it there (False: fit every row
            anew, for a caller with a cache of its own such as the solver's path
            store; the same result).
        fitter: one of :data:`FITTERS`: the compiled port of the library's G2 solver
            (default) or pyclothoids itself (the reference; the same fits to about
            1e-12 relative, ``tests/kernels/test_g2fit.py``).

    Returns:
        The batch of paths. Infeasible strategies are flagged, never raised
        (see the module docstring).

    Raises:
        ValueError: unknown route, waypoints not ``(N, 4)``, non-finite
            waypoints (the offending rows are named), or bad scalar arguments
            (only with ``check``).
    """
    if check:
        _check_arguments(route, waypoints, lane_width, R, approach_length, exit_length)
    lane_width = float(lane_width)
    R = float(R)
    wp = np.round(np.asarray(waypoints, dtype=float), _ROUND_DIGITS)
    n = wp.shape[0]
    n_arcs = _N_ARCS[route]

    # -- raw G2 fits (cached per rounded waypoint tuple) --------------------------------
    if fitter not in FITTERS:
        raise ValueError(f"fitter must be one of {FITTERS}, got {fitter!r}")
    if cache:
        key_cols = (wp[:, 2:] if route == "right" else wp).tolist()
        fits = [_fit_curve(route, lane_width, R, tuple(row), fitter) for row in key_cols]
        status = np.array([st for st, _ in fits], dtype=np.int64)
        params = b"".join([p for _, p in fits])
        raw = np.frombuffer(bytearray(params), dtype=np.float64).reshape(n, n_arcs * 6)
    elif fitter == "compiled":
        status, raw = _fit_compiled(route, lane_width, R, wp)
    else:
        key_cols = (wp[:, 2:] if route == "right" else wp).tolist()
        statuses, params = _fit_rows(route, lane_width, R, key_cols)
        status = np.array(statuses, dtype=np.int64)
        raw = np.frombuffer(bytearray(params), dtype=np.float64).reshape(n, n_arcs * 6)
    if compiled:
        return _assemble_compiled(
            route, wp, status, raw, lane_width, R, approach_length, exit_length
        )
    return _assemble_reference(route, wp, status, raw, lane_width, R, approach_length, exit_length)


def _check_arguments(route, waypoints, lane_width, R, approach_length, exit_length) -> None:
    """The validation of :func:`build_paths` (ValueError naming the bad argument)."""
    _check_route(route)
    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[1] != 4:
        raise ValueError(f"waypoints: expected shape (N, 4) = [x2, y2, x3, y3], got {wp.shape}")
    bad = ~np.isfinite(wp).all(axis=1)
    if bad.any():
        rows = np.flatnonzero(bad)
        raise ValueError(
            f"waypoints: non-finite values in row(s) {rows[:10].tolist()}"
            + (" ..." if rows.size > 10 else "")
            + f" (first: {wp[rows[0]].tolist()})"
        )
    for name, val in (
        ("lane_width", lane_width),
        ("approach_length", approach_length),
        ("exit_length", exit_length),
    ):
        if not (math.isfinite(val) and val > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {val}")
    if not math.isfinite(R):
        raise ValueError(f"R must be finite, got {R}")


def _assemble_reference(route, wp, status, raw, lane_width, R, approach_length, exit_length):
    """The segments of :func:`build_paths` from the raw fits, in vectorized numpy (the
    reference of :func:`_assemble_compiled`)."""
    n = wp.shape[0]
    n_arcs = _N_ARCS[route]
    th1, th2, th3 = _HEADINGS[route]
    x1, y1 = lane_width / 2.0, R
    arcs = raw.reshape(n, n_arcs, 6).copy()
    for a in range(1, n_arcs):
        if a % 3:  # a chained start: the end of the arc before (see _fit_rows)
            end = _arc_end(*(arcs[:, a - 1, j] for j in range(6)), panels=CHAIN_REFERENCE_PANELS)
            arcs[:, a, :4] = np.stack(end, axis=1)
    ax0, ay0, ath, ak0, adk, alen = (arcs[..., j] for j in range(6))

    # -- validation (vectorized) ---------------------------------------------------
    with np.errstate(all="ignore"):
        finite = np.isfinite(arcs).all(axis=(1, 2)) & (alen >= 0.0).all(axis=1)
        ex, ey, eth, ek = _arc_end(ax0, ay0, ath, ak0, adk, alen)
        # Targets: every arc's end must meet the next arc's start, the last arc p3.
        tx = np.concatenate([ax0[:, 1:], wp[:, 2:3]], axis=1)
        ty = np.concatenate([ay0[:, 1:], wp[:, 3:4]], axis=1)
        tth = np.concatenate([ath[:, 1:], np.full((n, 1), th3)], axis=1)
        tk = np.concatenate([ak0[:, 1:], np.zeros((n, 1))], axis=1)
        err = np.maximum.reduce(
            [np.abs(ex - tx), np.abs(ey - ty), np.abs(eth - tth), np.abs(ek - tk)]
        ).max(axis=1)
        # Starts at p1 and (two-G2 routes) at p2 with the fixed heading and kappa2.
        start_err = np.maximum.reduce(
            [
                np.abs(ax0[:, 0] - x1),
                np.abs(ay0[:, 0] - y1),
                np.abs(ath[:, 0] - th1),
                np.abs(ak0[:, 0]),
            ]
        )
        if route == "right":
            poly = np.hypot(wp[:, 2] - x1, wp[:, 3] - y1)
        else:
            p1 = np.array([x1, y1])
            k2 = menger_curvature(p1, wp[:, 0:2], wp[:, 2:4])
            start_err = np.maximum.reduce(
                [
                    start_err,
                    np.abs(ax0[:, 3] - wp[:, 0]),
                    np.abs(ay0[:, 3] - wp[:, 1]),
                    np.abs(ath[:, 3] - th2),
                    np.abs(ak0[:, 3] - k2),
                ]
            )
            poly = np.hypot(wp[:, 0] - x1, wp[:, 1] - y1) + np.hypot(
                wp[:, 2] - wp[:, 0], wp[:, 3] - wp[:, 1]
            )
        turning = _abs_turning(ak0, adk, alen).sum(axis=1)
        s2_len = alen.sum(axis=1)
        kmax = np.maximum(np.abs(ak0), np.abs(ak0 + adk * alen)).max(axis=1)
        feasible = (
            (status >= 0)
            & finite
            & (err <= JUNCTION_TOL)
            & (start_err <= JUNCTION_TOL)
            & (turning <= abs(th3 - th1) + math.pi)
            & (s2_len <= MAX_LENGTH_RATIO * poly)
        )
    feasible &= np.isfinite(kmax)  # implied by `finite`; explicit for readers
    max_abs_kappa = np.where(
        feasible,
        kmax,
        np.where(np.isfinite(kmax), np.minimum(kmax, KAPPA_SENTINEL), KAPPA_SENTINEL),
    )

    # -- fallback geometry for infeasible rows: straight north through p1 ---------------
    bad = ~feasible
    if bad.any():
        fall_len = np.where(poly > 0.0, poly, 1.0)[bad, None] / n_arcs
        alen = alen.copy()
        alen[bad] = fall_len
        starts = fall_len * np.arange(n_arcs)
        ax0, ay0, ath, ak0, adk = (a.copy() for a in (ax0, ay0, ath, ak0, adk))
        ax0[bad] = x1
        ay0[bad] = y1 + starts
        ath[bad] = _HALF_PI
        ak0[bad] = 0.0
        adk[bad] = 0.0

    # -- assemble L1, arcs, L3 ---------------------------------------------------------
    curve_end = alen.sum(axis=1)
    arc_start = np.concatenate([np.zeros((n, 1)), np.cumsum(alen, axis=1)[:, :-1]], axis=1)
    seg_start = np.concatenate(
        [np.full((n, 1), -float(approach_length)), arc_start, curve_end[:, None]], axis=1
    )
    ones = np.ones((n, 1))
    x3 = np.where(feasible, wp[:, 2], x1)[:, None]
    y3 = np.where(feasible, wp[:, 3], y1 + curve_end)[:, None]
    th3c = np.where(feasible, th3, _HALF_PI)[:, None]
    return PathBatch(
        seg_start=seg_start,
        x0=np.concatenate([x1 * ones, ax0, x3], axis=1),
        y0=np.concatenate([(y1 - approach_length) * ones, ay0, y3], axis=1),
        theta0=np.concatenate([th1 * ones, ath, th3c], axis=1),
        kappa0=np.concatenate([0.0 * ones, ak0, 0.0 * ones], axis=1),
        dk=np.concatenate([0.0 * ones, adk, 0.0 * ones], axis=1),
        length=np.concatenate([approach_length * ones, alen, exit_length * ones], axis=1),
        feasible=feasible,
        max_abs_kappa=max_abs_kappa,
        curve_end=curve_end,
        s_end=curve_end + float(exit_length),
    )


def build_path(
    route: str,
    waypoints: tuple[float, float, float, float],
    lane_width: float,
    R: float,
    approach_length: float = 250.0,
    exit_length: float = 250.0,
) -> PathBatch:
    """One path from waypoints already known to be finite: :func:`build_paths` of one row,
    the same result, minus the validation (the environment's hot path).

    Args:
        route: one of ``ROUTES``.
        waypoints: ``(x2, y2, x3, y3)`` [m], canonical frame, finite.
        lane_width, R, approach_length, exit_length: as :func:`build_paths`.
    """
    n_arcs = _N_ARCS[route]
    # np.round(w, 9) is rint(w * 1e9) / 1e9; Python's round() to an int rounds half to even too
    wp = [round(w * 1e9) / 1e9 for w in waypoints]
    status, params = _fit_curve(
        route, lane_width, R, tuple(wp[2:]) if route == "right" else tuple(wp)
    )
    raw = np.frombuffer(params, dtype=np.float64).reshape(1, n_arcs * 6)
    return _assemble_compiled(
        route,
        np.array([wp]),
        np.array([status], dtype=np.int64),
        raw,
        float(lane_width),
        float(R),
        approach_length,
        exit_length,
    )


@functools.lru_cache(maxsize=64)
def _assembly_consts(route, lane_width, R, approach_length, exit_length) -> np.ndarray:
    """The ``consts`` of :func:`gtp_env.kernels.paths.assemble` (cached: the environment's
    one-row builds reuse them; the kernel only reads them)."""
    th1, th2, th3 = _HEADINGS[route]
    return np.array(
        [
            _N_ARCS[route],
            th1,
            th2,
            th3,
            lane_width / 2.0,
            R,
            approach_length,
            exit_length,
            JUNCTION_TOL,
            MAX_LENGTH_RATIO,
            KAPPA_SENTINEL,
        ],
        dtype=np.float64,
    )


def _assemble_compiled(route, wp, status, raw, lane_width, R, approach_length, exit_length):
    """The segments of :func:`build_paths` from the raw fits, by :func:`gtp_env.kernels.paths.assemble`."""
    n = wp.shape[0]
    consts = _assembly_consts(route, lane_width, R, approach_length, exit_length)
    seg = np.empty((7, n, _N_ARCS[route] + 2))
    feasible = np.empty(n, dtype=np.bool_)
    kappa_end = np.empty((2, n))
    path_kernel.assemble(
        path_kernel.ROUTE_CODES[route],
        wp,
        status,
        raw,
        consts,
        _GL_U,
        _GL_W2,
        seg,
        feasible,
        kappa_end,
    )
    return batch_from_packed(
        seg, feasible, kappa_end[0], kappa_end[1], kappa_end[1] + float(exit_length)
    )


def batch_from_packed(
    seg: np.ndarray,
    feasible: np.ndarray,
    max_abs_kappa: np.ndarray,
    curve_end: np.ndarray,
    s_end: np.ndarray,
) -> PathBatch:
    """A :class:`PathBatch` whose segment fields are the rows of ``seg`` (7, N, K): seg_start,
    x0, y0, theta0, kappa0, dk, length (the layout of :attr:`PathBatch.packed`).

    PathBatch(...) minus its __init__ (:func:`gtp_env.model.frozen.frozen`); ``packed``, the
    cached_property, is filled too: the fields are its rows. ``feasible`` (N,) bool,
    ``max_abs_kappa`` (N,) [1/m], ``curve_end`` and ``s_end`` (N,) [m].
    """
    return frozen(
        PathBatch,
        seg_start=seg[0],
        x0=seg[1],
        y0=seg[2],
        theta0=seg[3],
        kappa0=seg[4],
        dk=seg[5],
        length=seg[6],
        feasible=feasible,
        max_abs_kappa=max_abs_kappa,
        curve_end=curve_end,
        s_end=s_end,
        packed=seg,
    )
