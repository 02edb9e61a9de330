"""Gap To Collision of two rectangles from their poses (eqs. 7-8): the one closed form.

For a unit axis ``u`` the projected half-extent of a box with heading ``h`` and
normal ``n`` is ``L/2 |u.h| + W/2 |u.n|``; with ``d`` the centre offset, the gap along
``u`` is ``|u.d| - ext_a(u) - ext_b(u)`` (eq. 7), over the four face normals
``h_a, n_a, h_b, n_b``, and GTC is the largest gap, at least 0 (eq. 8).

:func:`gap_to_collision_pose` is the scalar kernel every compiled caller inlines (the
pair terms of the payoff, the environment's contact check);
:func:`gap_to_collision_poses` is the same function as a numpy ufunc, broadcasting over
arrays. Its oracle is the corner-based SAT of :func:`gtp_env.geometry.gap_to_collision`.
"""

from __future__ import annotations

import numba
import numpy as np

from gtp_env.kernels import njit


@njit(inline=True)
def gap_to_collision_pose(xa, ya, ca, sa, hla, hwa, xb, yb, cb, sb, hlb, hwb):
    """GTC [m] of boxes a and b: centres ``(x, y)`` [m], ``(cos, sin)`` of the headings,
    half lengths ``hl`` and half widths ``hw`` [m]. Unchecked: NaN in gives NaN out."""
    dx, dy = xb - xa, yb - ya
    C = abs(ca * cb + sa * sb)  # |cos(theta_b - theta_a)| = |h_a.h_b| = |n_a.n_b|
    S = abs(sb * ca - cb * sa)  # |sin(theta_b - theta_a)| = |h_a.n_b| = |n_a.h_b|
    g = abs(ca * dx + sa * dy) - hla - (hlb * C + hwb * S)  # axis h_a
    g = max(g, abs(-sa * dx + ca * dy) - hwa - (hlb * S + hwb * C))  # axis n_a
    g = max(g, abs(cb * dx + sb * dy) - hlb - (hla * C + hwa * S))  # axis h_b
    g = max(g, abs(-sb * dx + cb * dy) - hwb - (hla * S + hwa * C))  # axis n_b
    return max(g, 0.0)  # eq. 8


@numba.vectorize(["float64(" + ", ".join(["float64"] * 12) + ")"], cache=True, nopython=True)
def _gap_ufunc(xa, ya, ca, sa, la, wa, xb, yb, cb, sb, lb, wb):
    return gap_to_collision_pose(
        xa, ya, ca, sa, 0.5 * la, 0.5 * wa, xb, yb, cb, sb, 0.5 * lb, 0.5 * wb
    )


def gap_to_collision_poses(
    xa, ya, cos_a, sin_a, length_a, width_a, xb, yb, cos_b, sin_b, length_b, width_b, *, out=None
) -> np.ndarray:
    """GTC [m] of two rectangles from their poses, broadcast over all arguments (eqs. 7-8).

    Args:
        xa, ya: centre of box A [m]; cos_a, sin_a: cosine and sine of its heading;
            length_a, width_a: its size [m]. The same for box B.
        out: optional float64 array of the broadcast shape to write into.

    Returns:
        GTC [m], of the broadcast shape (e.g. ``(N, M, T)`` from A arguments of shape
        ``(N, 1, T)`` and B arguments of shape ``(1, M, T)``): 0 when the boxes touch
        or overlap. Inputs are not validated (NaN in gives NaN out).

    Raises:
        ValueError: ``out`` is not a float64 array of the broadcast shape.
    """
    args = (xa, ya, cos_a, sin_a, length_a, width_a, xb, yb, cos_b, sin_b, length_b, width_b)
    if out is not None:
        shape = np.broadcast_shapes(*(np.shape(a) for a in args))
        if not isinstance(out, np.ndarray) or out.shape != shape or out.dtype != np.float64:
            raise ValueError(
                f"out must be a float64 ndarray of shape {shape}, got "
                f"{getattr(out, 'dtype', type(out))} {getattr(out, 'shape', '')}"
            )
        return _gap_ufunc(*args, out=out)
    return np.asarray(_gap_ufunc(*args), dtype=np.float64)
