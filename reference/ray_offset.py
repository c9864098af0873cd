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
that is what the GPU G-buffer holds and what Embree traces.
"""

from __future__ import annotations

import numpy as np

__all__ = ["offset_ray_origin", "ORIGIN", "FLOAT_SCALE", "INT_SCALE"]

#: Below this magnitude a coordinate is offset by an absolute amount.
ORIGIN = np.float32(1.0 / 32.0)
#: Absolute offset (times the normal component) used below ``ORIGIN``.
FLOAT_SCALE = np.float32(1.0 / 65536.0)
#: ULPs of offset per unit normal component above ``ORIGIN``.
INT_SCALE = np.float32(256.0)


def _as_rows(name: str, array, n: int | None = None) -> np.ndarray:
    """Return ``array`` as a float64 (N, 3) array, broadcasting a single (3,) row."""
    a = np.asarray(array, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {np.shape(array)}")
    if n is not None and a.shape[0] not in (1, n):
        raise ValueError(f"{name} has {a.shape[0]} rows, expected 1 or {n}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a


def _unit_normals_facing(normals: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Normalise ``normals`` and flip each one to the side its ray leaves toward."""
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    if np.any(length == 0.0):
        raise ValueError("normals contain zero-length vectors; a surface point needs a normal")
    unit = normals / length
    # A ray entering the surface (dot < 0) must start on the back side.
    side = np.where(np.einsum("ij,ij->i", unit, directions) < 0.0, -1.0, 1.0)
    return unit * side[:, None]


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
    n_rays = p.shape[0]
    p32 = np.ascontiguousarray(p, dtype=np.float32)
    if not np.all(np.isfinite(p32)):
        raise ValueError("points contain NaN or infinite values (or overflow float32)")
    n = _as_rows("normals", normals, n_rays)
    d = _as_rows("directions", directions, n_rays)
    n, d = np.broadcast_arrays(n, d)
    n = np.broadcast_to(_unit_normals_facing(n, d), (n_rays, 3)).astype(np.float32)

    # C-style float -> int conversion truncates toward zero, as in the paper.
    of_i = (INT_SCALE * n).astype(np.int32)
    # Adding to the bit pattern of a negative float shrinks its magnitude,
    # hence the sign flip: the move is toward +n_i in both cases.
    bits = p32.view(np.int32)
    p_i = (bits + np.where(p32 < 0, -of_i, of_i)).view(np.float32)
    p_f = p32 + FLOAT_SCALE * n
    return np.where(np.abs(p32) < ORIGIN, p_f, p_i).astype(np.float32)
