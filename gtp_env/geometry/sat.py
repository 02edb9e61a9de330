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
  and validates its inputs;
- :func:`gap_to_collision_poses` is the unchecked closed-form kernel for
  rectangles given by poses, the hot path of the batched payoff.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gtp_env.geometry.boxes import _check_corners

__all__ = ["gap_to_collision", "gap_to_collision_poses"]

# Elements per block in gap_to_collision_poses. The ~8 working arrays of a block
# stay in cache across the ~40-50 in-place passes, instead of streaming each pass
# over arrays of hundreds of MB; much smaller blocks pay numpy's per-call
# overhead. Measured on (256, 256, 241): 65536 -> 0.33 s, unblocked -> 0.86 s,
# 8192 -> 0.55 s.
_BLOCK = 65536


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


def _gtc_kernel(
    xa: NDArray[np.float64],
    ya: NDArray[np.float64],
    ca: NDArray[np.float64],
    sa: NDArray[np.float64],
    hla: NDArray[np.float64],
    hwa: NDArray[np.float64],
    xb: NDArray[np.float64],
    yb: NDArray[np.float64],
    cb: NDArray[np.float64],
    sb: NDArray[np.float64],
    hlb: NDArray[np.float64],
    hwb: NDArray[np.float64],
    out: NDArray[np.float64],
    dx: NDArray[np.float64],
    dy: NDArray[np.float64],
    c: NDArray[np.float64],
    s: NDArray[np.float64],
    p: NDArray[np.float64],
    t: NDArray[np.float64],
) -> None:
    """Closed-form eq. 8 for two rectangles, written into ``out``.

    ``hla, hwa, hlb, hwb`` are half-lengths/half-widths; ``dx .. t`` are
    scratch arrays of ``out``'s shape. Every operation is in place.
    """
    np.subtract(xb, xa, out=dx)
    np.subtract(yb, ya, out=dy)
    # |h_a.h_b| = |n_a.n_b| = |cos(dtheta)|; |h_a.n_b| = |n_a.h_b| = |sin(dtheta)|.
    np.multiply(ca, cb, out=c)
    np.multiply(sa, sb, out=t)
    c += t
    np.abs(c, out=c)
    np.multiply(sa, cb, out=s)
    np.multiply(ca, sb, out=t)
    s -= t
    np.abs(s, out=s)
    # Axis h_a: |h_a.d| - La/2 - (Lb/2 |c| + Wb/2 |s|).
    np.multiply(ca, dx, out=out)
    np.multiply(sa, dy, out=t)
    out += t
    np.abs(out, out=out)
    out -= hla
    np.multiply(c, hlb, out=t)
    out -= t
    np.multiply(s, hwb, out=t)
    out -= t
    # Axis n_a = (-sa, ca): |n_a.d| - Wa/2 - (Lb/2 |s| + Wb/2 |c|).
    np.multiply(ca, dy, out=p)
    np.multiply(sa, dx, out=t)
    p -= t
    np.abs(p, out=p)
    p -= hwa
    np.multiply(s, hlb, out=t)
    p -= t
    np.multiply(c, hwb, out=t)
    p -= t
    np.maximum(out, p, out=out)
    # Axis h_b: |h_b.d| - Lb/2 - (La/2 |c| + Wa/2 |s|).
    np.multiply(cb, dx, out=p)
    np.multiply(sb, dy, out=t)
    p += t
    np.abs(p, out=p)
    p -= hlb
    np.multiply(c, hla, out=t)
    p -= t
    np.multiply(s, hwa, out=t)
    p -= t
    np.maximum(out, p, out=out)
    # Axis n_b = (-sb, cb): |n_b.d| - Wb/2 - (La/2 |s| + Wa/2 |c|).
    np.multiply(cb, dy, out=p)
    np.multiply(sb, dx, out=t)
    p -= t
    np.abs(p, out=p)
    p -= hwb
    np.multiply(s, hla, out=t)
    p -= t
    np.multiply(c, hwa, out=t)
    p -= t
    np.maximum(out, p, out=out)
    np.maximum(out, 0.0, out=out)  # eq. 8: GTC = max(max_i gap_i, 0)


def _gtc_kernel_same_size(
    xa: NDArray[np.float64],
    ya: NDArray[np.float64],
    ca: NDArray[np.float64],
    sa: NDArray[np.float64],
    hl: float,
    hw: float,
    xb: NDArray[np.float64],
    yb: NDArray[np.float64],
    cb: NDArray[np.float64],
    sb: NDArray[np.float64],
    out: NDArray[np.float64],
    dx: NDArray[np.float64],
    dy: NDArray[np.float64],
    c: NDArray[np.float64],
    s: NDArray[np.float64],
    p: NDArray[np.float64],
    t: NDArray[np.float64],
) -> None:
    """:func:`_gtc_kernel` for two boxes of the same size (scalar ``hl``, ``hw``).

    Then the extents on ``h_a`` and ``h_b`` are both ``hl + hl|c| + hw|s|`` and
    those on ``n_a`` and ``n_b`` both ``hw + hl|s| + hw|c|``, so the max over
    each pair of axes is taken before subtracting: about 20% fewer passes.
    """
    np.subtract(xb, xa, out=dx)
    np.subtract(yb, ya, out=dy)
    np.multiply(ca, cb, out=c)
    np.multiply(sa, sb, out=t)
    c += t
    np.abs(c, out=c)  # |cos(dtheta)|
    np.multiply(sa, cb, out=s)
    np.multiply(ca, sb, out=t)
    s -= t
    np.abs(s, out=s)  # |sin(dtheta)|
    # Axes h_a, h_b: max(|h_a.d|, |h_b.d|) - (hl + hl|c| + hw|s|).
    np.multiply(ca, dx, out=out)
    np.multiply(sa, dy, out=t)
    out += t
    np.abs(out, out=out)
    np.multiply(cb, dx, out=p)
    np.multiply(sb, dy, out=t)
    p += t
    np.abs(p, out=p)
    np.maximum(out, p, out=out)
    np.multiply(c, hl, out=p)
    np.multiply(s, hw, out=t)
    p += t
    p += hl
    out -= p
    # Axes n_a, n_b: max(|n_a.d|, |n_b.d|) - (hw + hl|s| + hw|c|); c, s reused.
    np.multiply(s, hl, out=s)
    np.multiply(c, hw, out=c)
    s += c
    s += hw
    np.multiply(ca, dy, out=p)
    np.multiply(sa, dx, out=t)
    p -= t
    np.abs(p, out=p)
    np.multiply(cb, dy, out=c)
    np.multiply(sb, dx, out=t)
    c -= t
    np.abs(c, out=c)
    np.maximum(p, c, out=p)
    p -= s
    np.maximum(out, p, out=out)
    np.maximum(out, 0.0, out=out)  # eq. 8: GTC = max(max_i gap_i, 0)


def _blocks(shape: tuple[int, ...], block: int) -> list[tuple[slice, ...]]:
    """Index tuples (slices only) tiling ``shape`` into C-contiguous blocks of <= ``block`` items.

    One index at a time over the axes before some axis ``k``, chunks over ``k``,
    whole axes after ``k``.
    """
    ndim = len(shape)
    inner = 1
    k = ndim - 1
    while k > 0 and inner * shape[k] <= block:
        inner *= shape[k]
        k -= 1
    step = max(1, block // inner)
    tail = (slice(None),) * (ndim - k - 1)
    return [
        (*(slice(i, i + 1) for i in outer), slice(start, start + step), *tail)
        for outer in np.ndindex(*shape[:k])
        for start in range(0, shape[k], step)
    ]


def _block_view(a: NDArray[np.float64], block: tuple[slice, ...]) -> NDArray[np.float64]:
    """The part of a (broadcastable, same-ndim) input under ``block``; size-1 dims are kept."""
    return a[tuple(sl if dim != 1 else slice(None) for sl, dim in zip(block, a.shape, strict=True))]


def gap_to_collision_poses(
    xa: ArrayLike,
    ya: ArrayLike,
    cos_a: ArrayLike,
    sin_a: ArrayLike,
    length_a: ArrayLike,
    width_a: ArrayLike,
    xb: ArrayLike,
    yb: ArrayLike,
    cos_b: ArrayLike,
    sin_b: ArrayLike,
    length_b: ArrayLike,
    width_b: ArrayLike,
    *,
    out: NDArray[np.float64] | None = None,
    n_threads: int = 1,
) -> NDArray[np.float64]:
    """Gap To Collision of two rectangles from their poses (eqs. 7-8, closed form).

    Same value as ``gap_to_collision(box_corners(...a), box_corners(...b))``
    without building corners. For a unit axis ``u`` the projected half-extent
    of a box with heading ``h`` and normal ``n`` is ``L/2 |u.h| + W/2 |u.n|``,
    so with ``d`` the centre offset the gap along ``u`` (eq. 8) is
    ``|u.d| - ext_a(u) - ext_b(u)``, over the axes ``h_a, n_a, h_b, n_b``.

    This is the **unchecked hot-path kernel**: inputs are not validated (NaN
    in gives NaN out; ``(cos, sin)`` must be unit vectors, lengths and widths
    positive). Large outputs are computed block by block, in place, with six
    block-sized scratch arrays; when all lengths and widths are scalars with
    ``length_a == length_b`` and ``width_a == width_b`` a cheaper kernel runs.

    Args:
        xa: Centre x of box A [m].
        ya: Centre y of box A [m].
        cos_a: cos of box A's heading.
        sin_a: sin of box A's heading.
        length_a: Length of box A [m].
        width_a: Width of box A [m].
        xb: Centre x of box B [m].
        yb: Centre y of box B [m].
        cos_b: cos of box B's heading.
        sin_b: sin of box B's heading.
        length_b: Length of box B [m].
        width_b: Width of box B [m].
        out: Optional float64 output array of the broadcast shape.
        n_threads: Threads sharing the blocks (numpy releases the GIL in its
            loops; 2 threads on 2 cores: about 1.7x faster on large inputs).
            Default 1: no threads are started.

    Returns:
        GTC [m], shape = broadcast shape of all inputs (e.g. ``(N, M, T)`` from
        A inputs of shape ``(N, 1, T)`` and B inputs of shape ``(1, M, T)``).

    Raises:
        ValueError: Only if ``out`` has the wrong shape/dtype or ``n_threads`` < 1
            (the input values are not checked).
    """
    f8 = np.float64
    xa, ya, ca, sa = (np.asarray(v, dtype=f8) for v in (xa, ya, cos_a, sin_a))
    xb, yb, cb, sb = (np.asarray(v, dtype=f8) for v in (xb, yb, cos_b, sin_b))
    hla, hwa, hlb, hwb = (
        0.5 * np.asarray(v, dtype=f8) for v in (length_a, width_a, length_b, width_b)
    )
    shape = np.broadcast_shapes(
        *(a.shape for a in (xa, ya, ca, sa, hla, hwa, xb, yb, cb, sb, hlb, hwb))
    )
    if out is None:
        out = np.empty(shape, dtype=f8)
    elif not isinstance(out, np.ndarray) or out.shape != shape or out.dtype != f8:
        raise ValueError(
            f"out must be a float64 ndarray of shape {shape}, got {getattr(out, 'dtype', type(out))} "
            f"{getattr(out, 'shape', '')}"
        )
    if n_threads < 1:
        raise ValueError(f"n_threads must be >= 1, got {n_threads}")

    if hla.ndim == hwa.ndim == hlb.ndim == hwb.ndim == 0 and hla == hlb and hwa == hwb:
        kernel = _gtc_kernel_same_size
        args: tuple = (xa, ya, ca, sa, float(hla), float(hwa), xb, yb, cb, sb)
    else:
        kernel = _gtc_kernel
        args = (xa, ya, ca, sa, hla, hwa, xb, yb, cb, sb, hlb, hwb)

    if out.size <= _BLOCK:
        scratch = np.empty((6, *shape), dtype=f8)
        kernel(*args, out, *(scratch[j, ...] for j in range(6)))
        return out

    # Blocked evaluation; size-1 (broadcast) dims of an input are not sliced.
    ndim = len(shape)
    args = tuple(
        a.reshape((1,) * (ndim - a.ndim) + a.shape) if isinstance(a, np.ndarray) else a
        for a in args
    )
    blocks = _blocks(shape, _BLOCK)

    def run(blocks_part: list[tuple[slice, ...]]) -> None:
        buf = np.empty((6, _BLOCK), dtype=f8)
        for block in blocks_part:
            oblk = out[block]
            n = oblk.size
            blk_args = [_block_view(a, block) if isinstance(a, np.ndarray) else a for a in args]
            kernel(*blk_args, oblk, *(buf[j, :n].reshape(oblk.shape) for j in range(6)))

    if n_threads == 1 or len(blocks) < 2:
        run(blocks)
    else:
        n = min(n_threads, len(blocks))
        parts = [blocks[i * len(blocks) // n : (i + 1) * len(blocks) // n] for i in range(n)]
        with ThreadPoolExecutor(max_workers=n) as pool:
            for fut in [pool.submit(run, part) for part in parts]:
                fut.result()
    return out
