"""Oriented bounding boxes (OBBs) of vehicles.

A box is given by its centre ``(x, y)`` [m], heading ``theta`` [rad] (CCW from
+x), ``length`` [m] along the heading and ``width`` [m] across it. Its corners
come in the fixed counter-clockwise order front-right, front-left, rear-left,
rear-right, as an array of shape ``(..., 4, 2)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["box_corners"]


def _as_float_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Converts ``value`` to a float64 array, raising ValueError if it is not numeric."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric (array-like of floats), got {value!r}") from exc


def _check_finite(name: str, arr: NDArray[np.float64]) -> None:
    """Raises ValueError if ``arr`` holds a NaN or an infinity."""
    if not np.isfinite(arr).all():
        bad = arr[~np.isfinite(arr)].ravel()[:3]
        raise ValueError(
            f"{name} must be finite, got non-finite value(s) {bad.tolist()} in an array of shape {arr.shape}"
        )


def _check_positive(name: str, arr: NDArray[np.float64]) -> None:
    """Raises ValueError unless every element of ``arr`` is finite and > 0."""
    _check_finite(name, arr)
    if not (arr > 0.0).all():
        bad = arr[~(arr > 0.0)].ravel()[:3]
        raise ValueError(f"{name} must be > 0, got {bad.tolist()} (shape {arr.shape})")


def _broadcast_shape(**arrays: NDArray[np.float64]) -> tuple[int, ...]:
    """Broadcast shape of ``arrays``, with a ValueError naming all their shapes on mismatch."""
    try:
        return np.broadcast_shapes(*(a.shape for a in arrays.values()))
    except ValueError as exc:
        shapes = ", ".join(f"{k}{v.shape}" for k, v in arrays.items())
        raise ValueError(f"shapes do not broadcast together: {shapes}") from exc


def box_corners(
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    length: ArrayLike,
    width: ArrayLike,
) -> NDArray[np.float64]:
    """Corners of oriented boxes (the OBBs of eqs. 7-8).

    All inputs broadcast together (scalars or arrays of any shape ``...``).

    Args:
        x: Centre x [m].
        y: Centre y [m].
        theta: Heading [rad], CCW from +x.
        length: Extent along the heading [m], > 0.
        width: Extent across the heading [m], > 0.

    Returns:
        Corners, shape ``(..., 4, 2)``, in CCW order front-right, front-left,
        rear-left, rear-right.

    Raises:
        ValueError: If an input is NaN/inf, a length or width is not > 0, or the
            shapes do not broadcast.
    """
    x = _as_float_array("x", x)
    y = _as_float_array("y", y)
    theta = _as_float_array("theta", theta)
    length = _as_float_array("length", length)
    width = _as_float_array("width", width)
    shape = _broadcast_shape(x=x, y=y, theta=theta, length=length, width=width)
    for name, arr in (("x", x), ("y", y), ("theta", theta)):
        _check_finite(name, arr)
    _check_positive("length", length)
    _check_positive("width", width)

    c = np.cos(theta)
    s = np.sin(theta)
    hl = 0.5 * length
    hw = 0.5 * width
    # Half-length along the heading u = hl * (c, s); half-width along the left
    # normal w = hw * (-s, c). Corners: u - w, u + w, -u + w, -u - w (CCW).
    ux, uy = hl * c, hl * s
    wx, wy = -hw * s, hw * c
    out = np.empty((*shape, 4, 2), dtype=np.float64)
    out[..., 0, 0] = x + ux - wx
    out[..., 0, 1] = y + uy - wy
    out[..., 1, 0] = x + ux + wx
    out[..., 1, 1] = y + uy + wy
    out[..., 2, 0] = x - ux + wx
    out[..., 2, 1] = y - uy + wy
    out[..., 3, 0] = x - ux - wx
    out[..., 3, 1] = y - uy - wy
    return out


def _check_corners(name: str, corners: ArrayLike) -> NDArray[np.float64]:
    """Validates a corners array: float, shape ``(..., 4, 2)``, finite.

    Returns:
        The corners as a float64 array.
    """
    arr = _as_float_array(name, corners)
    if arr.ndim < 2 or arr.shape[-2:] != (4, 2):
        raise ValueError(
            f"{name} must have shape (..., 4, 2) (4 corners of 2-D points), got {arr.shape}"
        )
    _check_finite(name, arr)
    return arr


def _check_points(name: str, points: ArrayLike, min_ndim: int = 1) -> NDArray[np.float64]:
    """Validates a points array: float, shape ``(..., 2)`` with >= ``min_ndim`` dims, finite.

    Returns:
        The points as a float64 array.
    """
    arr = _as_float_array(name, points)
    if arr.ndim < min_ndim or arr.shape[-1:] != (2,):
        expected = "(..., K, 2)" if min_ndim >= 2 else "(..., 2)"
        raise ValueError(f"{name} must have shape {expected} (2-D points [m]), got {arr.shape}")
    _check_finite(name, arr)
    return arr
