"""Waechter & Binder ray-origin offset: side, robustness at scale, size, bit-exactness."""

from __future__ import annotations

import platform
import struct

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from reference import TraceScene, offset_ray_origin
from reference.ray_offset import vector_lengths

RNG_SEED = 7


# -- reference scalar port of the paper's listing -----------------------------

def _f2i(x: float) -> int:
    return struct.unpack("<i", struct.pack("<f", x))[0]


def _i2f(i: int) -> float:
    return struct.unpack("<f", struct.pack("<i", i))[0]


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _offset_ray_scalar(p, n):
    """Line-by-line port of ``offset_ray`` (Ray Tracing Gems, ch. 6, listing 6-1)."""
    out = []
    for pc, nc in zip(p, n):
        if abs(pc) < 1.0 / 32.0:
            out.append(_f32(pc + _f32(nc / 65536.0)))
        else:
            of_i = int(_f32(256.0 * nc))  # C float->int truncates toward zero
            out.append(_i2f(_f2i(pc) + (-of_i if pc < 0 else of_i)))
    return out


def _offset_textbook(points, normals, directions):
    """The offset written plainly on broadcast (N, 3) float64 rows: np.linalg.norm, np.einsum, np.where."""
    p32 = np.asarray(points, dtype=np.float32)
    n = np.broadcast_to(np.asarray(normals, dtype=np.float64), p32.shape)
    d = np.broadcast_to(np.asarray(directions, dtype=np.float64), p32.shape)
    unit = n / np.linalg.norm(n, axis=1, keepdims=True)
    n32 = (unit * np.where(np.einsum("ij,ij->i", unit, d) < 0.0, -1.0, 1.0)[:, None]).astype(np.float32)
    of_i = (np.float32(256.0) * n32).astype(np.int32)
    p_i = (p32.view(np.int32) + np.where(p32 < 0, -of_i, of_i)).view(np.float32)
    p_f = p32 + np.float32(1.0 / 65536.0) * n32
    return np.where(np.abs(p32) < np.float32(1.0 / 32.0), p_f, p_i)


# -- test geometry --------------------------------------------------------------

def _tilted_plane(shift: float):
    """A 20 x 20 quad through ``shift * (1, 1, 1)``, tilted off every axis."""
    rot = trimesh.transformations.rotation_matrix(0.7, [1.0, 0.3, 0.2])[:3, :3]
    quad = np.array([[-10, 0, -10], [10, 0, -10], [10, 0, 10], [-10, 0, 10]], float) @ rot.T + shift
    faces = np.array([[0, 2, 1], [0, 3, 2]])
    normal = rot @ np.array([0.0, 1.0, 0.0])
    return quad, faces, normal, rot


def _plane_samples(shift: float, n: int, rng):
    quad, faces, normal, rot = _tilted_plane(shift)
    uv = rng.uniform(-8.0, 8.0, (n, 2))
    local = np.stack([uv[:, 0], np.zeros(n), uv[:, 1]], axis=1)
    # float32, as a G-buffer would hold them: off the plane by rounding.
    points = (local @ rot.T + shift).astype(np.float32)
    return quad, faces, normal, points


def _hemisphere(normals, rng):
    """Random unit directions with dot(d, n) > 0 for each row of ``normals``."""
    d = rng.normal(size=normals.shape)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * np.where(np.einsum("ij,ij->i", d, normals) < 0, -1.0, 1.0)[:, None]


def _sphere_samples(shift: float, radius: float, n: int, rng):
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=radius)
    vertices = sphere.vertices + shift
    face = rng.integers(0, len(sphere.faces), n)
    bary = rng.dirichlet(np.ones(3), n)
    points = np.einsum("ij,ijk->ik", bary, vertices[sphere.faces[face]]).astype(np.float32)
    return vertices, sphere.faces, sphere.face_normals[face], points


def _self_hit_share(scene, origins, directions):
    return scene.raw_occluded(origins, directions, np.inf).mean()


# -- properties -------------------------------------------------------------------

@pytest.mark.parametrize("shift", [0.0, 1e3, 1e5])
def test_offset_origin_lies_strictly_on_the_rays_side_of_the_surface_plane(shift):
    rng = np.random.default_rng(RNG_SEED)
    quad, _, normal, points = _plane_samples(shift, 2000, rng)
    # Both sides: rays leaving the front and rays leaving through the back.
    directions = _hemisphere(np.broadcast_to(normal, points.shape), rng)
    directions[::2] *= -1.0
    origins = offset_ray_origin(points, normal, directions)
    side = np.sign(directions @ normal)
    height = (origins.astype(np.float64) - quad[0]) @ normal
    assert np.all(side * height > 0.0)


@settings(max_examples=200, deadline=None)
@given(
    p=st.lists(st.floats(-1e6, 1e6, width=32), min_size=3, max_size=3),
    n=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 1e-3),
    flip=st.booleans(),
)
def test_offset_moves_origin_strictly_toward_the_ray_side_for_any_point_and_normal(p, n, flip):
    p = np.array([p], np.float32)
    n = np.array([n], np.float64)
    d = -n if flip else n
    o = offset_ray_origin(p, n, d).astype(np.float64)
    n_side = (d / np.linalg.norm(d)).ravel()
    assert float(((o - p.astype(np.float64)) @ n_side)[0]) > 0.0


@pytest.mark.parametrize("shift", [0.0, 1e5])
def test_rays_from_a_tilted_plane_self_hit_without_offset_and_never_with_it(shift):
    rng = np.random.default_rng(RNG_SEED)
    quad, faces, normal, points = _plane_samples(shift, 4000, rng)
    scene = TraceScene(quad, faces)
    directions = _hemisphere(np.broadcast_to(normal, points.shape), rng)
    directions[::2] *= -1.0  # an open plane: leave through either side
    assert _self_hit_share(scene, points, directions) > 0.1
    origins = offset_ray_origin(points, normal, directions)
    assert _self_hit_share(scene, origins, directions) == 0.0


@pytest.mark.parametrize(("shift", "radius"), [(0.0, 1.0), (1e5, 100.0)])
def test_rays_leaving_a_sphere_self_hit_without_offset_and_never_with_it(shift, radius):
    rng = np.random.default_rng(RNG_SEED)
    vertices, faces, normals, points = _sphere_samples(shift, radius, 4000, rng)
    scene = TraceScene(vertices, faces)
    # Outward rays from a convex closed mesh can hit nothing but their own face.
    directions = _hemisphere(normals, rng)
    assert _self_hit_share(scene, points, directions) > 0.1
    origins = offset_ray_origin(points, normals, directions)
    assert _self_hit_share(scene, origins, directions) == 0.0


def test_offset_is_tiny_relative_to_point_magnitude():
    rng = np.random.default_rng(RNG_SEED)
    points = rng.uniform(-1.0, 1.0, (5000, 3)) * 10.0 ** rng.uniform(-4, 6, (5000, 1))
    normals = rng.normal(size=points.shape)
    origins = offset_ray_origin(points, normals, normals)
    p32 = points.astype(np.float32).astype(np.float64)
    step = np.linalg.norm(origins - p32, axis=1)
    # At most 256 ULPs per coordinate, i.e. 256 * 2**-23 relative ...
    far = np.all(np.abs(p32) >= 1.0 / 32.0, axis=1)
    assert np.all(step[far] <= np.sqrt(3) * 256 * 2.0**-23 * np.linalg.norm(p32[far], axis=1))
    # ... and at most 1/65536 per coordinate near zero.
    assert np.all(np.abs(origins - p32) <= 2.0**-16 * 1.0001 + 256 * 2.0**-23 * np.abs(p32))
    assert np.all(step > 0.0)


def test_offset_matches_a_scalar_port_of_the_papers_listing_bit_for_bit():
    rng = np.random.default_rng(RNG_SEED)
    points = rng.normal(size=(300, 3)) * 10.0 ** rng.uniform(-3, 5, (300, 1))
    points[:10, 0] = 0.0
    points[10:20, 1] = -0.0
    normals = rng.normal(size=(300, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    origins = offset_ray_origin(points, normals, normals)
    p32 = points.astype(np.float32)
    n32 = normals.astype(np.float32)
    expected = np.array([_offset_ray_scalar(p, n) for p, n in zip(p32.tolist(), n32.tolist())], np.float32)
    assert origins.dtype == np.float32
    assert np.array_equal(origins.view(np.int32), expected.view(np.int32))


def _grazing(vectors, rng):
    """Vectors orthogonal to ``vectors`` up to rounding: dot products of about 1e-17."""
    return np.cross(vectors, rng.normal(size=vectors.shape))


#: Rays along the surface, whose side hangs on the last bits of a dot product
#: summed in np.einsum's order, which is that of its x86 SIMD kernel.
GRAZING = pytest.param(True, id="grazing", marks=pytest.mark.skipif(
    platform.machine().lower() not in ("x86_64", "amd64"), reason="np.einsum sums in another order here"))


@pytest.mark.parametrize("grazing", [pytest.param(False, id="random"), GRAZING])
@pytest.mark.parametrize("shared_direction", [pytest.param(False, id="per-ray"), pytest.param(True, id="shared")])
def test_offset_equals_the_plain_float64_formulation_bit_for_bit_in_any_chunking(grazing, shared_direction):
    rng = np.random.default_rng(RNG_SEED)
    n = 20_000
    points = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-3, 5, (n, 1))
    points[::7, 1] = 0.0  # a floor at y = 0: the absolute offset
    normals = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-2, 2, (n, 1))
    directions = rng.normal(size=3) if shared_direction else rng.normal(size=(n, 3))
    if grazing:
        normals = _grazing(np.broadcast_to(directions, (n, 3)), rng)
    expected = _offset_textbook(points, normals, directions).view(np.int32)
    assert np.array_equal(offset_ray_origin(points, normals, directions).view(np.int32), expected)
    d = np.broadcast_to(directions, (n, 3))
    chunks = [slice(i, i + 4096) for i in range(0, n, 4096)]
    chunked = np.concatenate([offset_ray_origin(points[s], normals[s], d[s]) for s in chunks])
    assert np.array_equal(chunked.view(np.int32), expected)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("shared_direction", [pytest.param(False, id="per-ray"), pytest.param(True, id="shared")])
def test_offset_of_normals_repeated_in_runs_equals_the_plain_formulation_bit_for_bit(dtype, shared_direction):
    # A G-buffer's geometric normals repeat along each face: runs of every length, then rows that never
    # repeat (the kernel switches paths on both), with 0.0 and -0.0 neighbours, which only the bits tell apart.
    rng = np.random.default_rng(RNG_SEED)
    faces = rng.normal(size=(300, 3))
    faces[::4, 2] = 0.0
    runs = np.repeat(faces, rng.integers(1, 120, len(faces)), axis=0)
    normals = np.concatenate([runs, rng.normal(size=(9000, 3)), runs[:5000]]).astype(dtype)
    normals[1::2, 2][normals[1::2, 2] == 0.0] = -0.0
    n = len(normals)
    points = (rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-3, 3, (n, 1))).astype(np.float32)
    points[::5, 2] = -0.0
    directions = rng.normal(size=3) if shared_direction else np.repeat(rng.normal(size=(n // 50 + 1, 3)), 50, axis=0)[:n]
    expected = _offset_textbook(points, normals, directions).view(np.int32)
    assert np.array_equal(offset_ray_origin(points, normals, directions).view(np.int32), expected)


def test_vector_lengths_equal_numpy_norm_bit_for_bit():
    rng = np.random.default_rng(RNG_SEED)
    v = rng.normal(size=(100_000, 3)) * 10.0 ** rng.uniform(-5, 5, (100_000, 3))
    assert np.array_equal(vector_lengths(*v.T), np.linalg.norm(v, axis=1))


def test_offset_depends_only_on_the_side_the_ray_leaves_not_on_normal_orientation():
    rng = np.random.default_rng(RNG_SEED)
    points = rng.normal(size=(100, 3)) * 50.0
    normals = rng.normal(size=(100, 3))
    directions = rng.normal(size=(100, 3))
    a = offset_ray_origin(points, normals, directions)
    b = offset_ray_origin(points, -normals, directions)
    assert np.array_equal(a, b)


def test_offset_of_float64_points_equals_offset_of_their_float32_rounding():
    rng = np.random.default_rng(RNG_SEED)
    points = rng.normal(size=(100, 3)) * 1e4
    normals = rng.normal(size=(100, 3))
    assert np.array_equal(
        offset_ray_origin(points, normals, normals),
        offset_ray_origin(points.astype(np.float32), normals, normals),
    )


def test_offset_rejects_zero_normals_and_non_finite_points():
    with pytest.raises(ValueError, match="normal"):
        offset_ray_origin(np.zeros((1, 3)), np.zeros((1, 3)), [0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="points"):
        offset_ray_origin(np.full((1, 3), np.nan), [0.0, 1.0, 0.0], [0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        offset_ray_origin(np.zeros((2, 2)), [0.0, 1.0, 0.0], [0.0, 1.0, 0.0])


def test_an_origin_carried_past_float32s_range_is_rejected_not_returned_as_inf():
    largest = np.finfo(np.float32).max
    with pytest.raises(ValueError, match="past"):
        offset_ray_origin([[largest, 1.0, 1.0]], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    inward = offset_ray_origin([[largest, 1.0, 1.0]], [-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0])
    assert np.all(np.isfinite(inward)) and inward[0, 0] < largest


def test_a_scale_multiplies_the_absolute_offset_of_every_small_coordinate_after_a_large_one():
    scale = 2.0**-10
    points = np.array([[1.0, 1e-6, -1e-6]], np.float32)  # the first coordinate takes the ULP path, the others the absolute one
    normal = np.array([[1.0, 1.0, 1.0]]) / np.sqrt(3.0)
    moved = offset_ray_origin(points, normal, normal, scale=scale).astype(np.float64) - points
    n32 = np.float32(1.0 / np.sqrt(3.0))
    ulp = float(np.spacing(np.float32(1e-6)))  # the moved coordinate is rounded to float32 again
    np.testing.assert_allclose(moved[0, 1:], float(np.float32(1.0 / 65536.0) * np.float32(scale) * n32), rtol=0, atol=ulp)
    assert 0.0 < moved[0, 0] < 1e-4  # 147 ULPs of 1.0


def test_an_offset_scale_must_be_a_power_of_two():
    with pytest.raises(ValueError, match="power of two"):
        offset_ray_origin(np.zeros((1, 3)), [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], scale=0.3)


# -- one compilation per kind of normal -------------------------------------------------------------


def test_the_kernel_is_compiled_for_two_types_whatever_layout_flags_or_dtype_the_caller_passes():
    """Numba compiles per argument type (dtype, layout, read-only flag): callers' variants reach the kernel as float32 or float64 normals alone.

    In a fresh process, so that only these calls have typed the kernel (from numba's cache or compiled).
    """
    import subprocess
    import sys

    code = """
import numpy as np
from reference.ray_offset import _offset_kernel, broadcast_rows, offset_ray_origin
rng = np.random.default_rng(1)
p64 = rng.normal(size=(40, 3))
n64 = rng.normal(size=(40, 3))
wide = rng.normal(size=(40, 6))
frozen = n64.astype(np.float32)
frozen.flags.writeable = False
reference = {dtype: offset_ray_origin(p64, n64.astype(dtype), [0.0, 0.0, 1.0]) for dtype in (np.float32, np.float64)}
variants = [
    (p64, n64, [0.0, 0.0, 1.0]),
    (p64.astype(np.float32), n64.astype(np.float32), np.array([0.0, 0.0, 1.0], np.float32)),
    (p64, broadcast_rows("normals", n64[0], 40), np.float32([0, 0, 1])),
    (p64[::-1][::-1], wide[:, ::2], np.tile([0.0, 0.0, 1.0], (40, 1)).astype(np.float32)),
    (p64.astype(np.float32), frozen, np.broadcast_to(np.array([0.0, 0.0, 1.0]), (40, 3))),
    (p64, n64.astype(np.int64) + 1, np.array([0, 0, 1])),
    (p64, n64[0], rng.normal(size=(40, 3)).astype(np.float32)),
    (p64, np.asfortranarray(n64), rng.normal(size=(40, 3))),
]
for points, normals, directions in variants:
    offset_ray_origin(points, normals, directions)
for dtype, origins in reference.items():  # float32 directions are taken exactly as float64
    assert np.array_equal(offset_ray_origin(p64, n64.astype(dtype), np.float32([0, 0, 1])), origins)
print(len(_offset_kernel.signatures))
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "2"
