"""Adaptive elliptic safety zone (paper eqs. 10-12).

Each vehicle carries an ellipse centred on it and aligned with its heading;
the constraint of eq. 11 holds for a point when the point lies outside:

    [cos(th)(xp - x) + sin(th)(yp - y)]^2 / D^2
        + [sin(th)(xp - x) - cos(th)(yp - y)]^2 / d^2 > 1        (eq. 11)

with semi-axes (eq. 12) ``D = L/2 + TTC * v`` (along the heading) and
``d = W/2 + d_safe`` (across it). The model's zone keeps ``D`` ahead of the centre
only; behind it the semi-axis is :func:`rear_semi_axis` (``L/2 + d_safe``,
**[choice: rear-semi-axis]**). :func:`ellipse_value` tests points against it (with
``semi_major_rear``) and :func:`safety_zone_outline` draws its boundary, so the
pictures show the zone the payoff tests.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gtp_env.geometry.boxes import (
    _as_float_array,
    _broadcast_shape,
    _check_finite,
    _check_points,
    _check_positive,
)

__all__ = ["ellipse_value", "rear_semi_axis", "safety_zone_axes", "safety_zone_outline"]


def _check_nonnegative(name: str, arr: NDArray[np.float64]) -> None:
    """Raises ValueError unless every element of ``arr`` is finite and >= 0."""
    _check_finite(name, arr)
    if not (arr >= 0.0).all():
        bad = arr[~(arr >= 0.0)].ravel()[:3]
        raise ValueError(f"{name} must be >= 0, got {bad.tolist()} (shape {arr.shape})")


def safety_zone_axes(
    length: ArrayLike,
    width: ArrayLike,
    speed: ArrayLike,
    ttc: ArrayLike,
    d_safe: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Semi-axes of the elliptic safety zone (eq. 12).

    ``D = length/2 + ttc * speed`` and ``d = width/2 + d_safe``. The paper
    names the 1.9 m of ``l_v`` the wheelbase but uses it as the vehicle's
    width; the width is used here (**[choice: width-not-wheelbase]**, DESIGN.md).

    Args:
        length: Vehicle length ``L_v`` [m], > 0.
        width: Vehicle width [m], > 0.
        speed: Speed ``v(s)`` [m/s], >= 0.
        ttc: Time To Collision horizon [s], >= 0.
        d_safe: Lateral safety distance [m], >= 0.

    Returns:
        ``(D, d)`` [m]: ``D`` of the broadcast shape of ``length, speed, ttc``
        and ``d`` of the broadcast shape of ``width, d_safe``.

    Raises:
        ValueError: On NaN/inf, non-positive length/width, negative speed,
            ttc or d_safe, or shapes that do not broadcast.
    """
    length = _as_float_array("length", length)
    width = _as_float_array("width", width)
    speed = _as_float_array("speed", speed)
    ttc = _as_float_array("ttc", ttc)
    d_safe = _as_float_array("d_safe", d_safe)
    _check_positive("length", length)
    _check_positive("width", width)
    _check_nonnegative("speed", speed)
    _check_nonnegative("ttc", ttc)
    _check_nonnegative("d_safe", d_safe)
    _broadcast_shape(length=length, speed=speed, ttc=ttc)
    _broadcast_shape(width=width, d_safe=d_safe)
    major = ttc * speed
    major += 0.5 * length  # eq. 12: D = L_v/2 + TTC * v
    minor = 0.5 * width + d_safe  # eq. 12: d = W/2 + d_safe
    return major, minor


def ellipse_value(
    points: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    semi_major: ArrayLike,
    semi_minor: ArrayLike,
    *,
    semi_major_rear: ArrayLike | None = None,
    check: bool = True,
) -> NDArray[np.float64]:
    """Safety-zone constraint value ``1 - lhs(eq. 11)`` of points against ellipses.

    Positive means the point is strictly inside the ellipse, i.e. the
    constraint of eqs. 10-11 is violated; 0 on the ellipse; 1 at its centre;
    negative outside.

    Args:
        points: Points [m], shape ``(..., K, 2)`` (e.g. the 4 opponent OBB
            vertices, or closest points on lane edges).
        x: Ellipse centre x [m], shape broadcasting with ``...``.
        y: Ellipse centre y [m], same.
        theta: Ellipse orientation (vehicle heading) [rad], same.
        semi_major: Semi-axis ``D`` along the heading [m], > 0, same.
        semi_minor: Semi-axis ``d`` across the heading [m], > 0, same.
        semi_major_rear: Semi-axis behind the centre [m], > 0, same (None: ``semi_major``,
            the symmetric ellipse of eq. 11). The safety zone of :mod:`gtp_env.model.payoff`
            stretches by TTC * v ahead only (see :func:`safety_zone_axes`).
        check: Validate inputs (finite, positive axes, shapes). ``False``
            skips it on hot paths.

    Returns:
        ``1 - lhs``, shape ``broadcast(points.shape[:-2], x.shape, ...) + (K,)``.

    Raises:
        ValueError: If ``check`` and an input is NaN/inf, an axis is not > 0,
            ``points`` is not ``(..., K, 2)`` or the shapes do not broadcast.
    """
    if check:
        points = _check_points("points", points, min_ndim=2)
        x, y, theta = (_as_float_array(n, v) for n, v in (("x", x), ("y", y), ("theta", theta)))
        semi_major = _as_float_array("semi_major", semi_major)
        semi_minor = _as_float_array("semi_minor", semi_minor)
        for name, arr in (("x", x), ("y", y), ("theta", theta)):
            _check_finite(name, arr)
        _check_positive("semi_major", semi_major)
        _check_positive("semi_minor", semi_minor)
        try:
            np.broadcast_shapes(
                points.shape[:-2], x.shape, y.shape, theta.shape, semi_major.shape, semi_minor.shape
            )
        except ValueError as exc:
            raise ValueError(
                f"leading dims of points {points.shape} (without (K, 2)) do not broadcast with "
                f"x{x.shape}, y{y.shape}, theta{theta.shape}, semi_major{semi_major.shape}, "
                f"semi_minor{semi_minor.shape}"
            ) from exc
    else:
        points = np.asarray(points, dtype=np.float64)
        x, y, theta, semi_major, semi_minor = (
            np.asarray(v, dtype=np.float64) for v in (x, y, theta, semi_major, semi_minor)
        )
    # Per-ellipse coefficients (small arrays), with a trailing axis for K; one
    # common shape so that every later in-place operation has the output shape.
    if semi_major_rear is not None:
        rear = np.asarray(semi_major_rear, dtype=np.float64)
        if check:
            _check_positive("semi_major_rear", rear)
        c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
        dx = points[..., 0] - np.asarray(x)[..., None]
        dy = points[..., 1] - np.asarray(y)[..., None]
        along = c * dx + s * dy
        across = s * dx - c * dy
        axis = np.where(along >= 0.0, np.asarray(semi_major)[..., None], rear[..., None])
        return 1.0 - (along / axis) ** 2 - (across / np.asarray(semi_minor)[..., None]) ** 2
    x, y, theta, semi_major, semi_minor = np.broadcast_arrays(x, y, theta, semi_major, semi_minor)
    c = np.cos(theta)[..., None]
    s = np.sin(theta)[..., None]
    inv_major = 1.0 / semi_major[..., None]
    inv_minor = 1.0 / semi_minor[..., None]
    c_major, s_major = c * inv_major, s * inv_major
    c_minor, s_minor = c * inv_minor, s * inv_minor
    dx = points[..., 0] - x[..., None]
    dy = points[..., 1] - y[..., None]
    # eq. 11: u = [cos(th) dx + sin(th) dy] / D, w = [sin(th) dx - cos(th) dy] / d.
    u = c_major * dx
    u += s_major * dy
    w = s_minor * dx
    w -= c_minor * dy
    np.square(u, out=u)
    np.square(w, out=w)
    u += w  # lhs of eq. 11
    return np.subtract(1.0, u, out=u)


def rear_semi_axis(length: float, d_safe: float) -> float:
    """Semi-axis of the safety zone behind the vehicle's centre: ``L_v/2 + d_safe`` [m].

    **[choice: rear-semi-axis]** eq. 12 stretches the ellipse by ``TTC * v``, the distance
    covered in TTC seconds, which lies *ahead* of the vehicle. The symmetric ellipse of eq. 11
    would also reach ``TTC * v`` behind it, so a car crossing safely behind a passing
    car would violate the passing car's constraint (a constraint the crossing car does
    not pay for): the game then has no equilibrium in most yield scenes. Behind the
    centre the zone keeps the safety margin only, like its sides (``d = W/2 + d_safe``).
    """
    return 0.5 * float(length) + float(d_safe)


def safety_zone_outline(
    x: float,
    y: float,
    theta: float,
    semi_major: float,
    semi_minor: float,
    semi_major_rear: float,
    n: int = 72,
) -> NDArray[np.float64]:
    """The boundary of one safety zone as a closed polygon: the points where
    :func:`ellipse_value` with ``semi_major_rear`` is 0.

    Ahead of the centre (along the heading) it is the half-ellipse of semi-axes
    ``(semi_major, semi_minor)``, behind it the half-ellipse of ``(semi_major_rear,
    semi_minor)``: the zone of eqs. 10-12 with the rear semi-axis of
    :func:`rear_semi_axis`. The frame renderer and the figures draw this polygon.

    Args:
        x, y: Centre [m]. theta: Heading [rad].
        semi_major: Semi-axis ahead ``D`` [m], > 0. semi_minor: Semi-axis across ``d``
            [m], > 0. semi_major_rear: Semi-axis behind [m], > 0.
        n: Number of vertices, >= 8 (at angles ``2 pi k / n`` around the centre, in the
            zone's frame: the first straight ahead).

    Returns:
        World points (n, 2) [m], counter-clockwise.

    Raises:
        ValueError: On NaN/inf, an axis not > 0, or ``n`` not an integer >= 8.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 8:
        raise ValueError(f"n must be an integer >= 8 (vertices), got {n!r}")
    values = {"x": x, "y": y, "theta": theta}
    axes = {"semi_major": semi_major, "semi_minor": semi_minor, "semi_major_rear": semi_major_rear}
    for name, val in {**values, **axes}.items():
        arr = _as_float_array(name, val)
        _check_finite(name, arr)
        if arr.shape != ():
            raise ValueError(f"{name} must be a scalar, got shape {arr.shape}")
    for name, val in axes.items():
        _check_positive(name, _as_float_array(name, val))
    phi = np.linspace(0.0, 2.0 * np.pi, int(n), endpoint=False)
    cphi, sphi = np.cos(phi), np.sin(phi)
    u = cphi * np.where(cphi >= 0.0, float(semi_major), float(semi_major_rear))  # along
    w = sphi * float(semi_minor)  # across, to the left
    c, s = np.cos(float(theta)), np.sin(float(theta))
    return np.stack([x + c * u - s * w, y + s * u + c * w], axis=1)
