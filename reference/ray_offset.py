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
it. The unit normal is computed once per run of rows that repeat a normal
(and direction) bit for bit, as a G-buffer of geometric normals does along
each face; the move itself is one loop over the coordinates, contiguous in
and out, on SIMD registers. On pillars' receivers
(``benchmarks/truth_throughput.py``, one thread) that is about 3 ns a ray
with a chunk in cache and 4 ns over the whole batch, against 6 and 9 ns
for the previous kernel, which transposed every block of rays; where rows
rarely repeat (random normals) the blocks go to that transposing SIMD path,
about 6 ns a ray, as before. Embree's query takes about 43 ns.
"""

from __future__ import annotations

import math

import numpy as np
from ._jit import njit  # numba imported when a kernel first runs

__all__ = ["offset_ray_origin", "offset_along_normals", "offset_arguments", "offset_rows", "offset_error", "offset_scale", "broadcast_rows", "vector_lengths", "ORIGIN", "FLOAT_SCALE", "INT_SCALE"]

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


def _kernel_rows(name: str, array, n: int, dtype=None) -> np.ndarray:
    """``array`` as the (1, 3) or (n, 3) rows :func:`_offset_kernel` takes: C-contiguous, read-only, of ``dtype`` (default: float32 and float64 kept, others made float64).

    Numba compiles a kernel once per type of its arguments, and dtype,
    layout and read-only flag are each part of the type, so the arguments
    are brought to one of a few types here (float32 or float64 normals,
    float64 directions) rather than compiled for each that callers pass: a
    broadcast view of one row (stride 0) becomes that row, a strided view
    is copied, a writable array is viewed read-only. Conversions to float64
    are exact, and the kernel works in float64, so no origin changes.
    """
    rows = _rows(name, array, n)
    if rows.shape[0] > 1 and rows.strides[0] == 0:
        rows = rows[:1]
    if dtype is None:
        dtype = rows.dtype if rows.dtype in (np.float32, np.float64) else np.float64
    return _read_only(np.ascontiguousarray(rows, dtype=dtype))


def _read_only(array: np.ndarray) -> np.ndarray:
    """``array`` itself if read-only, else a read-only view of it (no copy)."""
    if not array.flags.writeable:
        return array
    view = array.view()
    view.flags.writeable = False
    return view


#: What :func:`_offset_kernel` found wrong with its input, by the code it returns.
_INPUT_ERRORS = {
    1: "points contain NaN or infinite values (or overflow float32)",
    2: "normals contain NaN or infinite values",
    3: "directions contain NaN or infinite values",
    4: "normals contain zero-length vectors; a surface point needs a normal",
    5: "points so close to float32's largest value that the offset carries them past it",
}


#: Rays per block of :func:`_offset_kernel`.
_BLOCK = 256
#: A block in which more than one row in ``_RUN_DENSITY`` starts a new (normal, direction) hands
#: the next ``_SIMD_STRETCH`` blocks to the SIMD path, which does not look for repeats.
_RUN_DENSITY = 4
_SIMD_STRETCH = 16


@njit(nogil=True, cache=True, error_model="numpy")
def _offset_kernel(p32, normals, directions, normal_bits, direction_bits, scale, out_bits):  # pragma: no cover - compiled
    """Listing 6-1 of the paper over every ray, into ``out_bits`` (the int32 view of the float32 origins); 0, or the code of what was wrong (``_INPUT_ERRORS``, the first that applies).

    ``p32`` and ``out_bits`` are C-contiguous (N, 3); ``normals`` and
    ``directions`` have one row or one per point, and ``normal_bits`` and
    ``direction_bits`` are their integer views. Each block of rays takes
    two passes:

    1. each ray's unit normal (normalised in float64, flipped to the side
       the ray leaves toward, rounded to float32) goes into the ray's row
       of ``out_bits``. A row whose normal and direction are bit for bit
       those of the row before takes the same unit normal without any
       arithmetic (:func:`_units_runs`): a G-buffer of geometric normals
       repeats one per face along each scanline. Where rows rarely repeat,
       blocks go to :func:`_units_simd` instead;
    2. :func:`_move_block` moves every coordinate along its component of
       the unit normal: one loop over the block's coordinates, contiguous
       in and out, which LLVM vectorises with nothing to transpose.

    The arithmetic is that of the textbook formulation, operation for
    operation (no fast-math), so the origins agree with it bit for bit
    whichever path a block takes. A bad value is noted and reported at the
    end; an origin that the move carries past float32's range is reported
    too (code 5), so every origin returned with 0 is finite.
    """
    n_block = np.empty((3, _BLOCK), np.float64)
    d_block = np.empty((3, _BLOCK), np.float64)
    unit_block = np.empty((3, _BLOCK), np.float32)
    units = np.empty(3 * _BLOCK, np.float32)  # the block's unit normals, laid out as its points are
    bad = np.zeros(5, np.bool_)  # point, normal, direction not finite; normal zero; origin overflowed
    key = np.empty(6, np.int64)  # the bits of the last (normal, direction) whose unit normal was computed ...
    unit = np.empty(3, np.float32)  # ... and that unit normal
    _remember(normals, directions, normal_bits, direction_bits, 0, key, unit, bad)
    flat_p, flat_out = p32.reshape(-1), out_bits.reshape(-1)
    simd_blocks = 0
    for start in range(0, p32.shape[0], _BLOCK):
        rays = min(_BLOCK, p32.shape[0] - start)
        if simd_blocks:
            simd_blocks -= 1
            _units_simd(normals, directions, start, rays, n_block, d_block, unit_block, units, bad)
            _remember(normals, directions, normal_bits, direction_bits, start + rays - 1, key, unit, bad)
        elif _RUN_DENSITY * _units_runs(normals, directions, normal_bits, direction_bits, start, rays, key, unit, units, bad) > rays:
            simd_blocks = _SIMD_STRETCH
        # Slices, so that the loop counts from 0, which LLVM vectorises.
        _move_block(flat_p[3 * start : 3 * (start + rays)], units[: 3 * rays], flat_out[3 * start : 3 * (start + rays)], scale, bad)
    return 1 if bad[0] else 2 if bad[1] else 3 if bad[2] else 4 if bad[3] else 5 if bad[4] else 0


#: The exponent bits of a float32.
_EXPONENT = np.int32(0x7F800000)


@njit(nogil=True, cache=True, error_model="numpy")
def _unit_toward(x, y, z, dx, dy, dz):  # pragma: no cover - compiled
    """The normal (x, y, z) divided by its length, flipped to the side of (dx, dy, dz) and rounded to float32, with whether it was zero (float64 in).

    The dot product is summed (x + z) + y: the order of np.einsum("ij,ij->i")
    on a row of three (its SIMD reduction on x86), which the textbook
    formulation uses, so the two agree even on the side of a grazing ray.
    """
    length = np.sqrt((x * x + y * y) + z * z)
    x, y, z = x / length, y / length, z / length
    # A ray entering the surface (dot < 0) starts on the back side.
    sign = np.float32(-1.0) if (x * dx + z * dz) + y * dy < 0.0 else np.float32(1.0)
    return sign * np.float32(x), sign * np.float32(y), sign * np.float32(z), length == 0.0


@njit(nogil=True, cache=True, error_model="numpy")
def _not_finite(x, y, z):  # pragma: no cover - compiled
    """Whether any of three floats is NaN or infinite: v * 0 is NaN exactly then, a test without a branch."""
    nan = np.float64(x) * 0.0 + np.float64(y) * 0.0 + np.float64(z) * 0.0
    return nan != nan


@njit(nogil=True, cache=True)
def _row(rows, i):  # pragma: no cover - compiled
    """The row of ``rows`` that ray ``i`` uses: its own, or the single one all share."""
    return i if rows.shape[0] > 1 else 0


@njit(nogil=True, cache=True, error_model="numpy")
def _remember(normals, directions, normal_bits, direction_bits, i, key, unit, bad):  # pragma: no cover - compiled
    """Row ``i``'s unit normal, checked and computed one ray at a time, into ``unit``, with the bits of its normal and direction into ``key``."""
    i, j = _row(normals, i), _row(directions, i)
    x, y, z = np.float64(normals[i, 0]), np.float64(normals[i, 1]), np.float64(normals[i, 2])
    dx, dy, dz = np.float64(directions[j, 0]), np.float64(directions[j, 1]), np.float64(directions[j, 2])
    bad[1] |= _not_finite(x, y, z)
    bad[2] |= _not_finite(dx, dy, dz)
    ux, uy, uz, zero = _unit_toward(x, y, z, dx, dy, dz)
    bad[3] |= zero
    unit[0], unit[1], unit[2] = ux, uy, uz
    key[0], key[1], key[2] = normal_bits[i, 0], normal_bits[i, 1], normal_bits[i, 2]
    key[3], key[4], key[5] = direction_bits[j, 0], direction_bits[j, 1], direction_bits[j, 2]


@njit(nogil=True, cache=True, error_model="numpy")
def _units_runs(normals, directions, normal_bits, direction_bits, start, rays, key, unit, units, bad):  # pragma: no cover - compiled
    """Pass 1 of :func:`_offset_kernel` over rows ``start .. start + rays``, into ``units`` (3 per row), reusing the unit normal while normal and direction repeat; returns how many rows did not.

    ``key`` and ``unit`` carry the last computed row from block to block.
    A row equal in every bit to one already computed and checked gives the
    same unit normal and the same verdict, so skipping it changes nothing.
    """
    per_ray_n, per_ray_d = normals.shape[0] > 1, directions.shape[0] > 1
    changes = 0
    for r in range(rays):
        i = start + r
        differ = 0
        if per_ray_n:
            differ |= (normal_bits[i, 0] ^ key[0]) | (normal_bits[i, 1] ^ key[1]) | (normal_bits[i, 2] ^ key[2])
        if per_ray_d:
            differ |= (direction_bits[i, 0] ^ key[3]) | (direction_bits[i, 1] ^ key[4]) | (direction_bits[i, 2] ^ key[5])
        if differ:
            changes += 1
            _remember(normals, directions, normal_bits, direction_bits, i, key, unit, bad)
        units[3 * r], units[3 * r + 1], units[3 * r + 2] = unit[0], unit[1], unit[2]
    return changes


@njit(nogil=True, cache=True, error_model="numpy")
def _units_simd(normals, directions, start, rays, n_block, d_block, unit_block, units, bad):  # pragma: no cover - compiled
    """Pass 1 of :func:`_offset_kernel` over rows ``start .. start + rays``, into ``units`` (3 per row), every row computed: on SIMD registers.

    The rows are transposed to a row per coordinate first, and nothing
    branches on the data, which is what lets LLVM vectorise the arithmetic.
    """
    _block_rows(normals, start, rays, n_block)
    _block_rows(directions, start, rays, d_block)
    # Reduced into locals (which the loop vectorises), not into ``bad``.
    bad_normal = bad_direction = zero_normal = False
    for r in range(rays):
        x, y, z = n_block[0, r], n_block[1, r], n_block[2, r]
        dx, dy, dz = d_block[0, r], d_block[1, r], d_block[2, r]
        bad_normal |= _not_finite(x, y, z)
        bad_direction |= _not_finite(dx, dy, dz)
        ux, uy, uz, zero = _unit_toward(x, y, z, dx, dy, dz)
        zero_normal |= zero
        unit_block[0, r], unit_block[1, r], unit_block[2, r] = ux, uy, uz
    bad[1] |= bad_normal
    bad[2] |= bad_direction
    bad[3] |= zero_normal
    for r in range(rays):
        units[3 * r], units[3 * r + 1], units[3 * r + 2] = unit_block[0, r], unit_block[1, r], unit_block[2, r]


@njit(nogil=True, cache=True, error_model="numpy")
def _move_block(flat_p, units, flat_out, scale, bad):  # pragma: no cover - compiled
    """Pass 2 of :func:`_offset_kernel`: each coordinate of the flat points moved along the matching component of ``units``, into ``flat_out`` (bits)."""
    bad_point = overflow = False
    bits = flat_p.view(np.int32)
    for e in range(flat_p.shape[0]):
        p = flat_p[e]
        # All exponent bits set: inf or NaN (a test on the bits, cheaper than arithmetic in float64).
        bad_point |= (bits[e] & _EXPONENT) == _EXPONENT
        moved = _moved(p, units[e], scale)
        overflow |= (moved & _EXPONENT) == _EXPONENT  # the same test after the move: it overflowed
        flat_out[e] = moved
    bad[0] |= bad_point
    bad[4] |= overflow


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


@njit(nogil=True, cache=True)
def offset_along_normals(p32, normals, scale, out_bits):  # pragma: no cover - compiled
    """For compiled callers: :func:`offset_ray_origin` of float32 points ``p32`` along their own float64 ``normals`` (each (P, 3), C-contiguous) into ``out_bits`` (the int32 view of the (P, 3) origins); 0, or the code that :func:`offset_error` names.

    The AO truth offsets each chunk's points this way inside its own
    compiled loop, holding no GIL, where a call of :func:`offset_ray_origin`
    per chunk would make several small numpy calls.
    """
    bits = normals.view(np.int64)
    return _offset_kernel(p32, normals, normals, bits, bits, scale, out_bits)


def offset_error(code: int) -> str:
    """What a nonzero code of :func:`offset_along_normals` found wrong with its input."""
    return _INPUT_ERRORS[code]


def _bit_view(rows: np.ndarray) -> np.ndarray:
    """The float32 or float64 ``rows`` as the integers of their bit patterns (so -0.0 differs from 0.0), which the kernel compares to find repeats."""
    return rows.view(np.int32 if rows.dtype == np.float32 else np.int64)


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
    arguments = offset_arguments(points, normals, directions, scale=scale)
    out = np.empty(arguments[0].shape, np.float32)
    error = _offset_kernel(*arguments, out.view(np.int32)) if len(out) else 0
    if error:
        raise ValueError(_INPUT_ERRORS[error])
    return out


def offset_arguments(points, normals, directions, *, scale=1.0) -> tuple:
    """What :func:`offset_ray_origin` hands its compiled kernel, checked and converted as it converts them, for a compiled caller that offsets origins inside its own loop with :func:`offset_rows`.

    Returns ``(p32, normals, directions, normal_bits, direction_bits,
    scale)``: the points as C-contiguous read-only float32 (N, 3), the
    normals and directions as the (1, 3) or (N, 3) read-only rows of
    :func:`_kernel_rows` (float32 or float64 normals, float64 directions)
    with their integer bit views, and ``scale`` as float32. Raises the
    ``ValueError`` :func:`offset_ray_origin` raises for a bad shape or scale.
    """
    p = np.asarray(points)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    p32 = _read_only(np.ascontiguousarray(p, dtype=np.float32))
    n = _kernel_rows("normals", normals, len(p32))
    d = _kernel_rows("directions", directions, len(p32), np.float64)  # float32 directions exactly as float64: one type fewer to compile
    if not (scale > 0 and math.frexp(scale)[0] == 0.5):
        raise ValueError(f"scale must be a positive power of two, got {scale!r}")
    return p32, n, d, _bit_view(n), _bit_view(d), np.float32(scale)


@njit(nogil=True, cache=True)
def offset_rows(p32, normals, directions, normal_bits, direction_bits, scale, out_bits):  # pragma: no cover - compiled
    """For compiled callers: :func:`offset_ray_origin`'s origins of rows of :func:`offset_arguments` (or of slices of its (N, 3) arrays, the same rows of each; a (1, 3) row whole) into ``out_bits`` (the int32 view of their (P, 3) float32 origins); 0, or the code :func:`offset_error` names (the first that applies).

    Each row's origin depends on its own row only, so offsetting a batch
    block by block (as :meth:`reference.embree_calls.Scene.escaped_offset`
    does, tracing each block as it goes) gives the very origins of one call.
    """
    return _offset_kernel(p32, normals, directions, normal_bits, direction_bits, scale, out_bits)
