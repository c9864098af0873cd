"""The sparse voxel clipmap: its bricks hold only cells near surfaces and are the dense levels exactly, its memory is its textures', and voxel_ao on it converges toward the exact truth of its own cones."""

from dataclasses import replace

import numpy as np
import pytest

from hybrid.techniques.cone_tracing.clipmap import (
    BRICK,
    PADDED,
    UNIFORM_DISTANCE,
    _signed_distance,
    build_clipmap,
    cell_opacity,
    clipmap_metrics,
    level_origin,
    texture_bytes,
    upload,
)


def _box(low, high):
    """A closed axis-aligned box: vertices (8, 3), faces (12, 3) wound outward."""
    v = np.array([[x, y, z] for z in (low[2], high[2]) for y in (low[1], high[1]) for x in (low[0], high[0])], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    faces = [f for a, b, c, d in quads for f in ((a, b, c), (a, c, d))]
    return v, np.array(faces, np.int64)


def _scene():
    """A box on a slab: the vertices, faces and bounds."""
    v1, f1 = _box((-2.0, -0.2, -2.0), (2.0, 0.0, 2.0))
    v2, f2 = _box((-0.5, 0.0, -0.5), (0.5, 1.0, 0.5))
    vertices, faces = np.concatenate([v1, v2]), np.concatenate([f1, f2 + len(v1)])
    return vertices, faces, (vertices.min(axis=0), vertices.max(axis=0))


@pytest.fixture(scope="module")
def built():
    vertices, faces, bounds = _scene()
    return vertices, faces, bounds, build_clipmap(vertices, faces, bounds, (0.3, 1.7, 2.9), 0.1, 32, 3)


def test_the_bricks_read_back_are_every_cell_of_the_dense_levels(built):
    vertices, faces, bounds, clip = built
    for level in range(clip.levels):
        size = clip.size(level)
        z, y, x = np.indices((clip.cells,) * 3).reshape(3, -1)
        centres = clip.origins[level] + (np.stack([x, y, z], axis=1) + 0.5) * size
        dense = cell_opacity(vertices, faces, centres, size, level).reshape((clip.cells,) * 3).astype(np.float32)
        np.testing.assert_array_equal(clip.dense_level(level), dense)


def test_stored_bricks_are_near_surfaces_and_few(built):
    vertices, faces, bounds, clip = built
    per = clip.cells // BRICK
    counts = clip.brick_counts()
    assert 0 < counts[0] < per**3 / 4  # the finest level stores a quarter of its bricks at most here: sparse
    for level in range(clip.levels):
        size = clip.size(level)
        for bz, by, bx in np.argwhere(clip.index[level * per : (level + 1) * per] >= 0):
            z, y, x = np.indices((PADDED,) * 3).reshape(3, -1) - 1
            centres = clip.origins[level] + (np.stack([x, y, z], axis=1) + np.array([bx, by, bz]) * BRICK + 0.5) * size
            assert np.abs(_signed_distance(centres, vertices, faces)).min() < UNIFORM_DISTANCE * size  # a cell of it (or its border) is partial


def test_levels_nest_around_the_eye(built):
    *_, clip = built
    for level in range(clip.levels - 1):
        low, high = clip.origins[level], clip.origins[level] + clip.cells * clip.size(level)
        low_up, high_up = clip.origins[level + 1], clip.origins[level + 1] + clip.cells * clip.size(level + 1)
        assert np.all(low >= low_up) and np.all(high <= high_up)
        steps = (clip.origins[level] - clip.origins[level + 1]) / clip.size(level + 1)
        np.testing.assert_allclose(steps, np.rint(steps), atol=1e-9)  # a whole number of the coarser cells: cell faces shared
    np.testing.assert_allclose(level_origin((0.3, 1.7, 2.9), 0.1, 32) + 1.6, [0.2, 1.6, 2.8], atol=1e-12)


def test_the_memory_metric_is_the_textures_bytes(gl_ctx, built):
    *_, bounds, clip = built
    index, pool = upload(gl_ctx, clip)
    metrics = clipmap_metrics(clip, index, pool, bounds)
    assert metrics["memory_bytes"] == len(index.read()) + len(pool.read()) == texture_bytes(index) + texture_bytes(pool)
    assert metrics["memory_bytes"] == clip.index.nbytes + clip.pool.nbytes
    assert metrics["finest_stored_cells"] == clip.brick_counts()[0] * BRICK**3 < metrics["finest_dense_cells"]


def _run(resolution, voxel, seed=0):
    from hybrid.pipeline.analysis import Settings, analyze, select_techniques
    from hybrid.scene.builtin import builtin_scene
    from hybrid.truth.ambient_occlusion import TruthSampling

    scene = replace(builtin_scene("corner-room").with_resolution(*resolution), techniques=("voxel_ao",))
    settings = Settings(seed=seed, ao_truth=TruthSampling(tolerance=0.05, max_samples=128))
    return analyze(scene, select_techniques(scene, {"voxel_ao": voxel}), settings=settings, repeats=0), scene


def test_the_same_seed_gives_the_same_clipmap_result(gl_ctx):
    voxel = {"volume": "clipmap", "cell": 0.45, "blur": False}
    first, _ = _run((32, 24), voxel)
    again, _ = _run((32, 24), voxel)
    other, _ = _run((32, 24), voxel, seed=1)
    np.testing.assert_array_equal(first.layers["voxel_ao.ao"], again.layers["voxel_ao.ao"])
    assert not np.array_equal(first.layers["voxel_ao.ao"], other.layers["voxel_ao.ao"])  # the seed turns the cones


def test_voxel_ao_on_the_clipmap_converges_toward_its_cones_exact_truth(gl_ctx):
    """Against the exact truth of the cones its march traces (hybrid.truth.cone_truth: no sampling noise worth the name at 128 rays a cone), halving the finest cell lowers the error."""
    import math

    from reference import TraceScene

    from hybrid.techniques.cone_tracing.voxel_cones import cone_directions, pixel_turns
    from hybrid.truth.cone_truth import cone_ambient_occlusion, lifted_cones

    errors = []
    for cell in (0.45, 0.225, 0.1125):
        analysis, scene = _run((48, 36), {"volume": "clipmap", "cell": cell, "blur": False})
        layers = analysis.layers
        mask = layers["gbuffer.coverage"] > 0.5
        options = analysis.document["results"]["voxel_ao"]["options"]
        axes, tan = cone_directions(options["cones"]).astype(np.float64), math.tan(math.radians(options["aperture"]))
        bent, bent_tan, reach = lifted_cones(axes, tan, options["radius"], options["lift"])
        turns = pixel_turns(0, *mask.shape)[mask]
        exact = cone_ambient_occlusion(TraceScene(*scene.triangles()), layers["gbuffer.position"][mask][:, :3], layers["gbuffer.normal"][mask][:, :3], turns, bent, bent_tan, reach, rays=128)
        errors.append(float(np.sqrt(np.mean((layers["voxel_ao.ao"][mask] - exact) ** 2))))
    assert errors[0] > errors[1] > errors[2], errors



def test_the_step_correction_only_opens(gl_ctx):
    """1 - sqrt(1 - a) <= a, and the march's accumulation grows with each sample: corrected AO is at least the raw, but for the march's stop at 0.99 (at most 0.01 a cone)."""
    voxel = {"volume": "clipmap", "cell": 0.45, "blur": False}
    raw, _ = _run((32, 24), voxel)
    corrected, _ = _run((32, 24), {**voxel, "step_correction": True})
    a, b = raw.layers["voxel_ao.ao"], corrected.layers["voxel_ao.ao"]
    assert np.all(b >= a - 0.01)
    assert b.mean() > a.mean() + 0.01
