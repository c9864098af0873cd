"""Robust secondary-ray origins: the integer-ULP offset of Waechter & Binder.

A point reconstructed on a surface (a G-buffer texel, a ray hit) is only
accurate to its floating-point rounding, so it lies a little in front of or
behind the triangle it came from. A ray started there may hit that same
triangle again at t ~ 0 ("self-intersection", the origin of shadow acne in
ray tracers). Any fixed epsilon is either too large near the origin or too
small far away, because float32 spacing grows with magnitude.

Waechter & Binder move the origin along the normal by a fixed number of
units in the last place (ULPs) of each coordinate, which scales with the
coordinate itself; close to zero, where ULPs become vanishingly small, they
fall back to a small absolute offset:

    C. Waechter and N. Binder, "A Fast and Robust Method for Avoiding
    Self-Intersection", Ray Tracing Gems, ch. 6, Apress, 2019,
    https://doi.org/10.1007/978-1-4842-4427-2_6

The arithmetic is done on the float32 representation of the point, because
that is what the GPU G-buffer holds and what Embree traces. Normals are
normalised in float64 before rounding to float32.

The work is one compiled loop over the rays (Numba, without fast-math, so
every operation rounds as IEEE 754 says), which releases the GIL: callers
offset disjoint chunks of a batch on several threads, next to Embree. Each
ray's origin depends on its own row only, so chunking never changes a bit of
it. Rays go in blocks transposed to a row per coordinate, and nothing
branches on the data, so the arithmetic runs on SIMD registers: about 7 ns
a ray on one thread (pillars' receivers, ``benchmarks/truth_throughput.py``),
a sixth of the 43 ns Embree query it prepares; a ray at a time it was 13 ns,
and the whole-array numpy formulation 38 ns.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["offset_ray_origin", "offset_scale", "broadcast_rows", "vector_lengths", "ORIGIN", "FLOAT_SCALE", "INT_SCALE"]

#: Below this magnitude a coordinate is offset by an absolute amount.
ORIGIN = np.float32(1.0 / 32.0)
#: Absolute offset (times the normal component) used below ``ORIGIN``.
FLOAT_SCALE = np.float32(1.0 / 65536.0)
#: ULPs of offset per unit normal component above ``ORIGIN``.
INT_SCALE = np.float32(256.0)


def _rows(name: str, array, n: int) -> np.ndarray:
    """``array`` as a (1, 3) or (n, 3) array, checking only its shape."""
    a = np.asarray(array)
    rows = a[None, :] if a.ndim == 1 else a
    if rows.ndim != 2 or rows.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {a.shape}")
    if rows.shape[0] not in (1, n):
        raise ValueError(f"{name} has {rows.shape[0]} rows, expected 1 or {n}")
    return rows


def broadcast_rows(name: str, array, n: int) -> np.ndarray:
    """Return ``array`` as an (n, 3) array; a single (3,) or (1, 3) row becomes a read-only view repeating it.

    Only the shape is checked (no pass over the data), so this is how a caller
    prepares per-ray arguments for slicing into chunks.
    """
    return np.broadcast_to(_rows(name, array, n), (n, 3))


def vector_lengths(x, y, z) -> np.ndarray:
    """Euclidean lengths ``sqrt((x*x + y*y) + z*z)`` of vectors given by their float64 coordinates.

    Summed in the order ``np.linalg.norm(v, axis=1)`` sums the rows of an
    (N, 3) array, so ``vector_lengths(*v.T)`` is bit-identical to it, but
    several times faster.
    """
    return np.sqrt(x * x + y * y + z * z)


#: The scene size the paper's constants suit; smaller scenes scale them down (:func:`offset_scale`).
REFERENCE_EXTENT = 8.0


def offset_scale(extent: float) -> float:
    """The ``scale`` of :func:`offset_ray_origin` for a scene ``extent`` across: 1 from about 6 up, else the nearest power of two to extent / 8.

    Scenes larger than the reference keep the paper's constants (their
    coordinates are mostly beyond 1/32, where the offset is in ULPs and
    grows with them anyway).
    """
    if not extent > 0.0 or not math.isfinite(extent):
        return 1.0
    return min(1.0, 2.0 ** round(math.log2(extent / REFERENCE_EXTENT)))


def _finite_rows(name: str, array, n: int) -> np.ndarray:
    """``array`` as float (1, 3) or (n, 3) rows; float32 and float64 kept as they are, others made float64."""
    rows = _rows(name, array, n)
    return rows if rows.dtype in (np.float32, np.float64) else rows.astype(np.float64)


#: What :func:`_offset_kernel` found wrong with its input, by the code it returns.
_INPUT_ERRORS = {
    1: "points contain NaN or infinite values (or overflow float32)",
    2: "normals contain NaN or infinite values",
    3: "directions contain NaN or infinite values",
    4: "normals contain zero-length vectors; a surface point needs a normal",
    5: "points so close to float32's largest value that the offset carries them past it",
}


#: Rays per block of :func:`_offset_kernel`: copied to one contiguous row per coordinate, which SIMD loads fill.
_BLOCK = 256


@njit(nogil=True, cache=True, error_model="numpy")
def _offset_kernel(p32, normals, directions, scale, out_bits):  # pragma: no cover - compiled
    """Listing 6-1 of the paper over every ray, into ``out_bits`` (the int32 view of the float32 origins); 0, or the code of what was wrong (``_INPUT_ERRORS``, the first that applies).

    ``normals`` and ``directions`` have one row or one per point. The
    normal is normalised in float64, flipped to the side the ray leaves
    toward and rounded to float32; each coordinate then moves along it. The
    arithmetic is that of the textbook formulation, operation for operation
    (no fast-math), so the origins agree with it bit for bit. Rays go in
    blocks, transposed to a row per coordinate so that the arithmetic runs
    on SIMD registers; nothing branches on the data (a bad value is noted
    and reported at the end), which is what lets it. An origin that the move
    carries past float32's range is reported too (code 5), so every origin
    returned with 0 is finite.
    """
    p = np.empty((3, _BLOCK), np.float32)
    n = np.empty((3, _BLOCK), np.float64)
    d = np.empty((3, _BLOCK), np.float64)
    moved = np.empty((3, _BLOCK), np.int32)
    bad = np.zeros(5, np.bool_)  # point, normal, direction not finite; normal zero; origin overflowed
    for start in range(0, p32.shape[0], _BLOCK):
        rays = min(_BLOCK, p32.shape[0] - start)
        _block_rows(p32, start, rays, p)
        _block_rows(normals, start, rays, n)
        _block_rows(directions, start, rays, d)
        # Per block, so that the loop below reduces into locals (which it vectorises).
        bad_point = bad_normal = bad_direction = zero_normal = overflow = False
        for r in range(rays):
            x, y, z = n[0, r], n[1, r], n[2, r]
            dx, dy, dz = d[0, r], d[1, r], d[2, r]
            # v * 0 is NaN exactly where v is NaN or infinite: a test without a branch.
            point_nan = np.float64(p[0, r]) * 0.0 + np.float64(p[1, r]) * 0.0 + np.float64(p[2, r]) * 0.0
            normal_nan = x * 0.0 + y * 0.0 + z * 0.0
            direction_nan = dx * 0.0 + dy * 0.0 + dz * 0.0
            bad_point |= point_nan != point_nan
            bad_normal |= normal_nan != normal_nan
            bad_direction |= direction_nan != direction_nan
            length = np.sqrt((x * x + y * y) + z * z)
            zero_normal |= length == 0.0
            x, y, z = x / length, y / length, z / length
            # A ray entering the surface (dot < 0) starts on the back side. The
            # dot product is summed (x + z) + y: the order of np.einsum("ij,ij->i")
            # on a row of three (its SIMD reduction on x86), which the textbook
            # formulation uses, so the two agree even on the side of a grazing ray.
            sign = np.float32(-1.0) if (x * dx + z * dz) + y * dy < 0.0 else np.float32(1.0)
            mx = _moved(p[0, r], sign * np.float32(x), scale)
            my = _moved(p[1, r], sign * np.float32(y), scale)
            mz = _moved(p[2, r], sign * np.float32(z), scale)
            # All exponent bits set: the move overflowed to inf (or NaN).
            overflow |= ((mx & _EXPONENT) == _EXPONENT) | ((my & _EXPONENT) == _EXPONENT) | ((mz & _EXPONENT) == _EXPONENT)
            moved[0, r], moved[1, r], moved[2, r] = mx, my, mz
        bad[0] |= bad_point
        bad[1] |= bad_normal
        bad[2] |= bad_direction
        bad[3] |= zero_normal
        bad[4] |= overflow
        for r in range(rays):
            i = start + r
            out_bits[i, 0], out_bits[i, 1], out_bits[i, 2] = moved[0, r], moved[1, r], moved[2, r]
    return 1 if bad[0] else 2 if bad[1] else 3 if bad[2] else 4 if bad[3] else 5 if bad[4] else 0


#: The exponent bits of a float32.
_EXPONENT = np.int32(0x7F800000)


@njit(nogil=True, cache=True)
def _block_rows(rows, start, count, block):  # pragma: no cover - compiled
    """Rows ``start .. start + count`` of the (N, 3) ``rows`` (or its single row, repeated) into ``block``'s columns, one row of ``block`` per coordinate.

    One loop body reads a row's three coordinates together, which LLVM
    vectorises as interleaved loads; a single row is branched on once, outside it.
    """
    if rows.shape[0] == 1:
        for a in range(3):
            block[a, :count] = rows[0, a]
        return
    for r in range(count):
        i = start + r
        block[0, r], block[1, r], block[2, r] = rows[i, 0], rows[i, 1], rows[i, 2]


@njit(nogil=True, cache=True, error_model="numpy")
def _moved(p, n_a, scale):  # pragma: no cover - compiled
    """The bits of coordinate ``p`` moved along the unit normal's component ``n_a``.

    Below ``ORIGIN`` (times ``scale``) by an absolute amount; above, by
    ``trunc(INT_SCALE * n_a)`` ULPs, added to the bit pattern. Adding to the
    pattern of a negative float shrinks its magnitude, hence the sign flip:
    the move is toward +n_a in both cases. Truncation toward zero, as in the
    paper.
    """
    ulps = -INT_SCALE if p < 0 else INT_SCALE
    far = np.float32(p).view(np.int32) + np.int32(ulps * n_a)
    near = np.float32(p + FLOAT_SCALE * scale * n_a).view(np.int32)
    return near if abs(p) < ORIGIN * scale else far


def offset_ray_origin(points, normals, directions, *, scale=1.0) -> np.ndarray:
    """Offset surface points so that rays leaving them cannot hit their own surface.

    Implements ``offset_ray`` of Waechter & Binder (Ray Tracing Gems, ch. 6)
    with its constants ``origin = 1/32``, ``float_scale = 1/65536`` and
    ``int_scale = 256``, vectorised over rays:

    1. each normal is normalised and flipped, if needed, so that
       ``dot(n, direction) >= 0``: the offset goes to the side the ray leaves
       toward (so a ray toward a light behind the surface starts behind it);
    2. ``p`` is rounded to float32; each coordinate whose magnitude is at
       least 1/32 is moved by ``trunc(256 * n_i)`` ULPs in the direction of
       ``n_i`` (integer arithmetic on the float's bit pattern);
    3. a coordinate smaller than 1/32 is moved by ``n_i / 65536`` instead.

    The two absolute constants assume a scene of about unit size: in a scene
    a thousandth that size, 1/65536 is a visible gap through which light
    leaks. ``scale`` (a power of two, :func:`offset_scale`) multiplies both,
    which is the paper's offset applied to the scene divided by ``scale``:
    exact, because dividing by a power of two is.

    Parameters
    ----------
    points : (N, 3) float32 or float64
        Surface points; they are rounded to float32 first.
    normals : (N, 3) or (3,) float
        Geometric surface normals (any length but zero, either orientation).
    directions : (N, 3) or (3,) float
        Ray directions (any length); only their side of the surface matters.
    scale : float
        A power of two multiplying ``origin`` and ``float_scale`` (1: the paper's).

    Returns
    -------
    (N, 3) float32
        Ray origins, strictly on the ray's side of the surface plane.
    """
    p = np.asarray(points)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    p32 = np.ascontiguousarray(p, dtype=np.float32)
    n = _finite_rows("normals", normals, len(p32))
    d = _finite_rows("directions", directions, len(p32))
    if not (scale > 0 and math.frexp(scale)[0] == 0.5):
        raise ValueError(f"scale must be a positive power of two, got {scale!r}")
    out = np.empty_like(p32)
    error = _offset_kernel(p32, n, d, np.float32(scale), out.view(np.int32)) if len(p32) else 0
    if error:
        raise ValueError(_INPUT_ERRORS[error])
    return out
