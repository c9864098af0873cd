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

The work is whole-array numpy, which releases the GIL, so callers may offset
disjoint chunks of a batch on several threads; each ray's origin depends on
its own row only, so chunking never changes a bit of it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["offset_ray_origin", "broadcast_rows", "vector_lengths", "ORIGIN", "FLOAT_SCALE", "INT_SCALE"]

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


def _finite_rows(name: str, array, n: int) -> np.ndarray:
    """``array`` as float (1, 3) or (n, 3) rows, rejecting NaN and inf.

    float32 and float64 are kept as they are (float32 -> float64 is exact);
    any other type is converted to float64.
    """
    rows = _rows(name, array, n)
    if rows.dtype not in (np.float32, np.float64):
        rows = rows.astype(np.float64)
    if not np.all(np.isfinite(rows)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return rows


def _unit_normals_facing(normals: np.ndarray, directions: np.ndarray, n: int) -> np.ndarray:
    """Unit normals as an (n, 3) float32 array, each flipped to the side its ray leaves toward.

    ``normals`` and ``directions`` are (1, 3) or (n, 3) rows. The normals are
    normalised in float64 and then rounded; the float64 arithmetic runs on
    one contiguous array per coordinate, where numpy is fastest.
    """
    x, y, z = np.array(normals.T, dtype=np.float64)
    length = vector_lengths(x, y, z)
    if np.any(length == 0.0):
        raise ValueError("normals contain zero-length vectors; a surface point needs a normal")
    x, y, z = x / length, y / length, z / length
    dx, dy, dz = np.asarray(directions, dtype=np.float64).T
    # A ray entering the surface (dot < 0) must start on the back side. The
    # dot product is summed (x + z) + y: the order of np.einsum("ij,ij->i")
    # on a row of three (its SIMD reduction on x86), so the two formulations
    # agree bit for bit, even on the side of a grazing ray.
    enters = np.broadcast_to((x * dx + z * dz) + y * dy < 0.0, (n,))
    unit = np.empty((n, 3), dtype=np.float32)
    unit[:, 0], unit[:, 1], unit[:, 2] = x, y, z
    # Negation is exact, so this equals rounding the flipped float64 normal.
    unit[enters] *= np.float32(-1.0)
    return unit


def _offset_along(p32: np.ndarray, n32: np.ndarray) -> np.ndarray:
    """Listing 6-1 of the paper, vectorised: move float32 points ``p32`` along unit normals ``n32``."""
    # Adding to the bit pattern of a negative float shrinks its magnitude,
    # hence the sign flip: the move is toward +n_i in both cases. Scaling by
    # -256 is exact and truncation is odd, so this is -trunc(256 n_i) there.
    scale = np.where(p32 < 0, -INT_SCALE, INT_SCALE)
    # C-style float -> int conversion truncates toward zero, as in the paper.
    of_i = (scale * n32).astype(np.int32)
    p_i = (p32.view(np.int32) + of_i).view(np.float32)
    p_f = p32 + FLOAT_SCALE * n32
    return np.where(np.abs(p32) < ORIGIN, p_f, p_i)


def offset_ray_origin(points, normals, directions) -> np.ndarray:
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

    Parameters
    ----------
    points : (N, 3) float32 or float64
        Surface points; they are rounded to float32 first.
    normals : (N, 3) or (3,) float
        Geometric surface normals (any length but zero, either orientation).
    directions : (N, 3) or (3,) float
        Ray directions (any length); only their side of the surface matters.

    Returns
    -------
    (N, 3) float32
        Ray origins, strictly on the ray's side of the surface plane.
    """
    p = np.asarray(points)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    p32 = np.ascontiguousarray(p, dtype=np.float32)
    if not np.all(np.isfinite(p32)):
        raise ValueError("points contain NaN or infinite values (or overflow float32)")
    n = _finite_rows("normals", normals, len(p32))
    d = _finite_rows("directions", directions, len(p32))
    return _offset_along(p32, _unit_normals_facing(n, d, len(p32)))
