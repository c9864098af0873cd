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
it. At about 13 ns a ray (one thread, pillars' receivers) it costs a third
of the 43 ns Embree query it prepares; the whole-array numpy formulation
cost 38 ns, about as much as the query.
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
}


@njit(nogil=True, cache=True)
def _offset_kernel(p32, normals, directions, scale, out):  # pragma: no cover - compiled
    """Listing 6-1 of the paper, one ray at a time, into ``out``; 0, or the code of what was wrong (``_INPUT_ERRORS``).

    ``normals`` and ``directions`` have one row or one per point. The
    normal is normalised in float64, flipped to the side the ray leaves
    toward and rounded to float32; each coordinate then moves along it. The
    arithmetic is that of the textbook formulation, operation for operation
    (no fast-math), so the origins agree with it bit for bit.
    """
    p_bits, out_bits = p32.view(np.int32), out.view(np.int32)
    shared_normal, shared_direction = normals.shape[0] == 1, directions.shape[0] == 1
    for i in range(p32.shape[0]):
        k = 0 if shared_normal else i
        j = 0 if shared_direction else i
        x, y, z = np.float64(normals[k, 0]), np.float64(normals[k, 1]), np.float64(normals[k, 2])
        dx, dy, dz = np.float64(directions[j, 0]), np.float64(directions[j, 1]), np.float64(directions[j, 2])
        if not (np.isfinite(p32[i, 0]) and np.isfinite(p32[i, 1]) and np.isfinite(p32[i, 2])):
            return 1
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            return 2
        if not (np.isfinite(dx) and np.isfinite(dy) and np.isfinite(dz)):
            return 3
        length = np.sqrt((x * x + y * y) + z * z)
        if length == 0.0:
            return 4
        x, y, z = x / length, y / length, z / length
        # A ray entering the surface (dot < 0) starts on the back side. The
        # dot product is summed (x + z) + y: the order of np.einsum("ij,ij->i")
        # on a row of three (its SIMD reduction on x86), which the textbook
        # formulation uses, so the two agree even on the side of a grazing ray.
        sign = np.float32(-1.0) if (x * dx + z * dz) + y * dy < 0.0 else np.float32(1.0)
        unit = (sign * np.float32(x), sign * np.float32(y), sign * np.float32(z))
        for a in range(3):
            p, n_a = p32[i, a], unit[a]
            if abs(p) < ORIGIN * scale:
                out[i, a] = p + FLOAT_SCALE * scale * n_a
            else:
                # Adding to the bit pattern of a negative float shrinks its
                # magnitude, hence the sign flip: the move is toward +n_a in
                # both cases. Truncation toward zero, as in the paper.
                ulps = -INT_SCALE if p < 0 else INT_SCALE
                out_bits[i, a] = p_bits[i, a] + np.int32(ulps * n_a)
    return 0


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
    error = _offset_kernel(p32, n, d, np.float32(scale), out) if len(p32) else 0
    if error:
        raise ValueError(_INPUT_ERRORS[error])
    return out
