"""Gap To Collision (GTC) by the Separating Axis Theorem (paper eqs. 7-8).

For two convex polygons, the candidate separating axes are the unit face
normals ``N_i`` of both. Projecting all vertices on an axis gives each polygon
an interval ``[D_min, D_max]`` (eq. 7); the gap along the axis is
``max(D_min^a, D_min^b) - min(D_max^a, D_max^b)`` (negative when the intervals
overlap), and (eq. 8)::

    GTC = max(max_i gap_i, 0)

So GTC is 0 when the boxes overlap or touch and positive when they are
separated, equal to the largest separation along any candidate axis. It never
exceeds the Euclidean distance between the boxes (projections are 1-Lipschitz)
and equals it unless the closest features are two corners.

Two implementations give the same value (to ~1e-12 m for coordinates of a few
hundred metres):

- :func:`gap_to_collision` works on corner arrays (any convex quadrilaterals)
  and validates its inputs: the direct SAT, the oracle of the closed form;
- :func:`gap_to_collision_poses` is the unchecked closed form for rectangles given
  by poses, :mod:`gtp_env.kernels.gap` (the one copy of the formula, which the
  compiled payoff and environment kernels inline).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gtp_env.geometry.boxes import _check_corners
from gtp_env.kernels.gap import gap_to_collision_poses

__all__ = ["gap_to_collision", "gap_to_collision_poses"]


def _unit_face_normals(corners: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    """Unit normals of the 4 edges of quadrilaterals, shape ``(..., 4, 2)``.

    The sign of a normal (outward or inward) does not matter: the SAT gap along
    ``-u`` equals the gap along ``u``. Hence vertex order may be CCW or CW.
    """
    edges = np.roll(corners, -1, axis=-2)
    edges -= corners
    norm = np.hypot(edges[..., 0], edges[..., 1])
    if not (norm > 0.0).all():
        raise ValueError(
            f"{name} has a zero-length edge (repeated corner); expected 4 distinct corners of a convex quadrilateral"
        )
    normals = np.empty_like(edges)
    normals[..., 0] = edges[..., 1] / norm
    normals[..., 1] = -edges[..., 0] / norm
    return normals


def _max_gap_on_axes(
    axes: NDArray[np.float64], corners_a: NDArray[np.float64], corners_b: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Largest SAT gap over the given axes (eq. 7 projections, eq. 8 gap).

    Args:
        axes: Unit axes, shape ``(..., K, 2)``.
        corners_a: Corners of box A, shape ``(..., 4, 2)``.
        corners_b: Corners of box B, shape ``(..., 4, 2)``.

    Returns:
        ``max_i [max(Dmin_a, Dmin_b) - min(Dmax_a, Dmax_b)]_i``, shape ``(...)``.
    """
    axes_t = np.swapaxes(axes, -1, -2)  # (..., 2, K)
    proj_a = corners_a @ axes_t  # eq. 7: vertex projections, (..., 4, K)
    proj_b = corners_b @ axes_t
    lo = np.maximum(proj_a.min(axis=-2), proj_b.min(axis=-2))
    hi = np.minimum(proj_a.max(axis=-2), proj_b.max(axis=-2))
    lo -= hi
    return lo.max(axis=-1)


def gap_to_collision(corners_a: ArrayLike, corners_b: ArrayLike) -> NDArray[np.float64]:
    """Gap To Collision of two convex quadrilaterals (eqs. 7-8).

    The candidate axes are the unit normals of all 4 edges of each box
    (computed from the corners, so any convex quadrilateral works; for
    rectangles opposite edges give the same axis up to sign, which gives the
    same gap).

    Args:
        corners_a: Corners of box A [m], shape ``(..., 4, 2)``, convex, in
            order around the polygon (e.g. from :func:`box_corners`).
        corners_b: Corners of box B [m], shape ``(..., 4, 2)``; leading dims
            broadcast against those of ``corners_a``.

    Returns:
        GTC [m], shape ``broadcast(...a, ...b)``: 0 when the boxes overlap or
        touch, else the largest separation along a candidate axis.

    Raises:
        ValueError: If a corners array is not of shape ``(..., 4, 2)``, holds
            NaN/inf, has a repeated corner, or the leading dims do not broadcast.
    """
    ca = _check_corners("corners_a", corners_a)
    cb = _check_corners("corners_b", corners_b)
    try:
        np.broadcast_shapes(ca.shape[:-2], cb.shape[:-2])
    except ValueError as exc:
        raise ValueError(
            f"leading dims of corners_a {ca.shape} and corners_b {cb.shape} do not broadcast"
        ) from exc
    gap = np.asarray(
        np.maximum(
            _max_gap_on_axes(_unit_face_normals(ca, "corners_a"), ca, cb),
            _max_gap_on_axes(_unit_face_normals(cb, "corners_b"), ca, cb),
        )
    )
    return np.maximum(gap, 0.0, out=gap)  # eq. 8
