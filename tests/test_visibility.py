"""Hard-shadow truth: occluders, back faces, segments ending at the light,
threaded batching, input validation."""

from __future__ import annotations

import time

import numpy as np
import pytest
import trimesh

from reference import TraceScene, directional_visibility, embree_rays, offset_ray_origin, point_visibility

UP = np.array([0.0, 1.0, 0.0])


def _floor(size: float = 20.0, y: float = 0.0) -> trimesh.Trimesh:
    """An open, single quad facing +y."""
    h = size / 2.0
    vertices = np.array([[-h, y, -h], [h, y, -h], [h, y, h], [-h, y, h]])
    return trimesh.Trimesh(vertices, [[0, 2, 1], [0, 3, 2]], process=False)


def _box(center, extents=(1.0, 1.0, 1.0)) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents, transform=trimesh.transformations.translation_matrix(center))


def _scene(*meshes) -> TraceScene:
    mesh = trimesh.util.concatenate(meshes)
    return TraceScene(mesh.vertices, mesh.faces)


def _on_floor(*xz):
    return np.array([[x, 0.0, z] for x, z in xz])


# -- occluders --------------------------------------------------------------------

def test_floor_point_under_a_box_is_shadowed_and_beside_it_is_lit():
    scene = _scene(_floor(), _box([0.0, 1.0, 0.0]))
    points = _on_floor((0.0, 0.0), (3.0, 0.0))
    normals = np.broadcast_to(UP, points.shape)
    assert directional_visibility(scene, points, normals, UP).tolist() == [0.0, 1.0]
    assert point_visibility(scene, points, normals, [0.0, 10.0, 0.0]).tolist() == [0.0, 1.0]


def test_visibility_is_float32_in_zero_one_and_ignores_to_light_length():
    scene = _scene(_floor(), _box([0.0, 1.0, 0.0]))
    points = _on_floor((0.0, 0.0), (3.0, 0.0)).astype(np.float32)
    normals = np.broadcast_to(UP, points.shape)
    v = directional_visibility(scene, points, normals, 5.0 * UP)
    assert v.dtype == np.float32 and v.shape == (2,)
    assert np.array_equal(v, directional_visibility(scene, points, normals, UP))


def test_point_light_behind_the_receivers_own_back_face_is_blocked_by_its_body():
    # Closed box receiver; the light is below it: the path runs through the box.
    scene = _scene(_box([0.0, 0.0, 0.0]))
    top = np.array([[0.1, 0.5, -0.2]])
    assert point_visibility(scene, top, [UP], [0.0, -3.0, 0.0]).tolist() == [0.0]
    assert directional_visibility(scene, top, [UP], -UP).tolist() == [0.0]


def test_light_behind_an_open_receiver_is_not_blocked_by_the_receiver_itself():
    # Visibility is geometric (no N.L term): the offset moves the origin to the
    # back side, so the point's own quad does not shadow it.
    scene = _scene(_floor())
    points = _on_floor((0.0, 0.0), (2.5, -4.0), (7.0, 7.0))
    normals = np.broadcast_to(UP, points.shape)
    assert point_visibility(scene, points, normals, [1.0, -3.0, 0.0]).tolist() == [1.0, 1.0, 1.0]
    assert directional_visibility(scene, points, normals, [0.2, -1.0, 0.1]).tolist() == [1.0, 1.0, 1.0]


def test_segment_stops_at_the_light_so_an_occluder_beyond_it_casts_no_shadow():
    scene = _scene(_floor(), _box([0.0, 3.5, 0.0]))  # box spans y in [3, 4]
    point = _on_floor((0.0, 0.0))
    assert point_visibility(scene, point, [UP], [0.0, 2.0, 0.0]).tolist() == [1.0]
    # The same occluder does shadow once the light is past it ...
    assert point_visibility(scene, point, [UP], [0.0, 6.0, 0.0]).tolist() == [0.0]
    # ... and an unbounded directional ray always reaches it.
    assert directional_visibility(scene, point, [UP], UP).tolist() == [0.0]


def test_light_touching_an_occluders_surface_is_not_shadowed_by_that_surface():
    scene = _scene(_floor(), _box([0.0, 3.5, 0.0]))
    point = _on_floor((0.0, 0.0))
    assert point_visibility(scene, point, [UP], [0.0, 3.0, 0.0]).tolist() == [1.0]


def test_visibility_stays_correct_at_large_world_coordinates():
    shift = np.array([1e5, 0.0, -1e5])
    scene = _scene(_floor(size=200.0).apply_translation(shift), _box(shift + [0.0, 20.0, 0.0], (10, 10, 10)))
    points = shift + _on_floor((0.0, 0.0), (40.0, 0.0), (-30.0, 25.0))
    normals = np.broadcast_to(UP, points.shape)
    assert directional_visibility(scene, points, normals, UP).tolist() == [0.0, 1.0, 1.0]
    assert point_visibility(scene, points, normals, shift + [0.0, 60.0, 0.0]).tolist() == [0.0, 1.0, 1.0]


# -- threading ---------------------------------------------------------------------

def _random_rays(n: int, seed: int = 3):
    rng = np.random.default_rng(seed)
    origins = rng.uniform(-2.0, 2.0, (n, 3))
    directions = rng.normal(size=(n, 3))
    tfar = rng.uniform(0.0, 3.0, n)
    return origins, directions, tfar


def test_threaded_occlusion_equals_the_raw_single_call_bit_for_bit():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    scene = TraceScene(sphere.vertices, sphere.faces, threads=4)
    origins, directions, tfar = _random_rays(60_000)
    raw = scene.raw_occluded(origins, directions, tfar)
    assert 0.1 < raw.mean() < 0.9  # a mixed batch, not trivially all-equal
    for threads in (None, 1, 2, 3):
        assert np.array_equal(scene.occluded(origins, directions, tfar, threads=threads), raw)


def _pillars(threads: int) -> TraceScene:
    boxes = [_box([x, 1.5, z], (1.0, 3.0, 1.0)) for x in (-4.0, -1.0, 2.0) for z in (-3.0, 0.0, 3.0)]
    mesh = trimesh.util.concatenate([_floor()] + boxes)
    return TraceScene(mesh.vertices, mesh.faces, threads=threads)


def _floor_samples(n: int, seed: int = 5):
    """float32 floor points (as a G-buffer holds them) with float32 normals, up but each a little off."""
    rng = np.random.default_rng(seed)
    xz = rng.uniform(-9.0, 9.0, (n, 2))
    points = np.stack([xz[:, 0], np.zeros(n), xz[:, 1]], axis=1).astype(np.float32)
    normals = (UP + rng.normal(scale=0.05, size=(n, 3))).astype(np.float32)
    return points, normals


def test_threaded_visibility_equals_one_raw_call_on_the_offset_rays_bit_for_bit():
    points, normals = _floor_samples(100_000)  # many chunks on every thread count
    to_light = np.array([-0.55, 1.0, -0.45])
    l32 = (to_light / np.linalg.norm(to_light)).astype(np.float32)
    raw = _pillars(1).raw_occluded(offset_ray_origin(points, normals, l32), l32, np.inf)
    assert 0.05 < raw.mean() < 0.95
    for threads in (1, 2, 3):
        lit = directional_visibility(_pillars(threads), points, normals, to_light)
        assert np.array_equal(lit, (~raw).astype(np.float32))


def test_threaded_point_visibility_equals_single_threaded_bit_for_bit():
    points, normals = _floor_samples(60_000)
    light = [1.0, 6.0, -0.5]
    one = point_visibility(_pillars(1), points, normals, light)
    assert 0.05 < one.mean() < 0.95
    for threads in (2, 3):
        assert np.array_equal(point_visibility(_pillars(threads), points, normals, light), one)


def test_rays_built_chunk_by_chunk_trace_as_all_at_once():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    scene = TraceScene(sphere.vertices, sphere.faces, threads=3)
    origins, directions, tfar = _random_rays(50_000)
    per_ray = scene.occluded_chunked(len(origins), lambda s: (origins[s], directions[s], tfar[s]))
    assert np.array_equal(per_ray, scene.occluded(origins, directions, tfar))
    # A (3,) direction and a scalar tfar are shared by each chunk.
    shared = scene.occluded_chunked(len(origins), lambda s: (origins[s], directions[0], 1.5))
    assert np.array_equal(shared, scene.raw_occluded(origins, directions[0], 1.5))


def test_chunked_rays_are_validated_and_must_match_their_slice():
    scene = _scene(_floor())
    origins = np.zeros((10_000, 3))
    with pytest.raises(ValueError, match="zero"):
        scene.occluded_chunked(len(origins), lambda s: (origins[s], [0.0, 0.0, 0.0], 1.0))
    with pytest.raises(ValueError, match="built"):
        scene.occluded_chunked(len(origins), lambda s: (origins[s][:1], UP, 1.0))


def test_map_gives_every_items_result_once_and_in_order_however_uneven_the_items():
    scene = _scene(_floor())
    taken = []

    def work(item):
        time.sleep(0.001 * (item % 3))  # uneven items, and the GIL released between them
        taken.append(item)
        return item * item

    assert scene.map(work, list(range(40)), threads=2) == [i * i for i in range(40)]
    assert sorted(taken) == list(range(40))


def test_map_raises_the_first_error_and_stops_handing_out_items():
    scene = _scene(_floor())
    taken = []

    def work(item):
        taken.append(item)
        if item == 0:
            raise ValueError("item 0 is bad")
        time.sleep(0.01)

    with pytest.raises(ValueError, match="item 0 is bad"):
        scene.map(work, list(range(100)), threads=2)
    assert len(taken) <= 5  # the other thread finishes the item it holds, and takes no more


@pytest.mark.parametrize("per_worker", [1, 2, 8])
def test_map_chunks_covers_the_range_once_in_consecutive_slices(per_worker):
    scene = _scene(_floor())
    slices = scene.map_chunks(lambda s: s, 100_003, threads=2, per_worker=per_worker)
    assert len(slices) >= 2 * per_worker
    assert slices[0].start == 0 and slices[-1].stop == 100_003
    assert all(a.stop == b.start for a, b in zip(slices, slices[1:]))


def test_unbounded_occlusion_leaves_the_shared_inf_tfar_as_it_was():
    from reference.embree_scene import _unbounded

    mesh = trimesh.util.concatenate([_floor(), _box((0.0, 2.0, 0.0))])
    scene = TraceScene(mesh.vertices, mesh.faces, threads=1)  # traced on this thread, with this thread's buffer
    points = _on_floor(*[(x, 0.0) for x in np.linspace(-3.0, 3.0, 5000)])
    lit = directional_visibility(scene, points, UP, UP)
    assert 0 < lit.sum() < len(lit)  # some rays were blocked: Embree had tfar to write, had it written any
    assert np.all(np.isposinf(_unbounded(5000)))


def test_a_scalar_tfar_is_rounded_toward_zero_like_an_array_of_it():
    scene = _scene(_floor())
    origin = np.array([[0.0, 2.0, 0.0]])
    short = 2.0 - 1e-9  # its nearest float32 is 2.0, past the requested end
    assert scene.occluded(origin, -UP, short).tolist() == [False]
    assert scene.occluded(origin, -UP, np.array([short])).tolist() == [False]


def test_a_single_direction_is_shared_by_every_origin():
    origins = np.arange(12.0).reshape(4, 3)
    o, d = embree_rays(origins, [0.0, 0.5, 0.0])
    assert o.dtype == d.dtype == np.float32 and d.shape == (4, 3)
    assert np.array_equal(d, np.tile(np.float32([0.0, 0.5, 0.0]), (4, 1)))


def test_threaded_first_hit_equals_single_threaded_bit_for_bit():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    scene = TraceScene(sphere.vertices, sphere.faces)
    origins, directions, _ = _random_rays(40_000)
    one = scene.first_hit(origins, directions, threads=1)
    many = scene.first_hit(origins, directions, threads=4)
    for a, b in zip(one, many):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def test_occlusion_counts_a_hit_exactly_at_tfar_and_not_beyond():
    scene = _scene(_floor())
    origin = np.array([[0.0, 2.0, 0.0]])
    down = -UP
    assert scene.occluded(origin, down, 2.0).tolist() == [True]
    assert scene.occluded(origin, down, np.nextafter(np.float32(2.0), np.float32(0))).tolist() == [False]
    # tfar is in units of |d|: a direction twice as long reaches twice as far.
    assert scene.occluded(origin, 2.0 * down, 1.0).tolist() == [True]
    assert scene.occluded(origin, 2.0 * down, 0.99).tolist() == [False]


def test_empty_query_returns_empty_arrays():
    scene = _scene(_floor())
    empty = np.zeros((0, 3))
    assert directional_visibility(scene, empty, empty, UP).shape == (0,)
    assert point_visibility(scene, empty, empty, [0.0, 1.0, 0.0]).shape == (0,)
    assert scene.occluded(empty, empty, np.inf).shape == (0,)


# -- invalid input ---------------------------------------------------------------------

def test_scene_rejects_non_finite_vertices():
    with pytest.raises(ValueError, match="finite"):
        TraceScene([[0, 0, 0], [1, 0, np.nan], [0, 1, 0]], [[0, 1, 2]])


@pytest.mark.parametrize("faces", [[[0, 1, 3]], [[0, -1, 2]]])
def test_scene_rejects_face_indices_out_of_range(faces):
    with pytest.raises(ValueError, match="face indices"):
        TraceScene([[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces)


@pytest.mark.parametrize(
    ("vertices", "faces"),
    [([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]]), ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0.0, 1.0, 2.0]])],
)
def test_scene_rejects_malformed_vertex_and_face_arrays(vertices, faces):
    with pytest.raises(ValueError):
        TraceScene(vertices, faces)


def test_visibility_rejects_bad_points_normals_and_lights():
    scene = _scene(_floor())
    p = _on_floor((0.0, 0.0))
    with pytest.raises(ValueError, match="points"):
        directional_visibility(scene, np.full((1, 3), np.nan), [UP], UP)
    with pytest.raises(ValueError, match="normal"):
        directional_visibility(scene, p, [[0.0, 0.0, 0.0]], UP)
    with pytest.raises(ValueError, match="to_light"):
        directional_visibility(scene, p, [UP], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="light_position"):
        point_visibility(scene, p, [UP], [0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match="shape"):
        point_visibility(scene, p[0], [UP], [0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="coincides"):
        point_visibility(scene, p, [UP], p[0])


def test_occlusion_rejects_negative_tfar_and_zero_directions():
    scene = _scene(_floor())
    o = np.array([[0.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match="tfar"):
        scene.occluded(o, -UP, -1.0)
    with pytest.raises(ValueError, match="zero"):
        scene.occluded(o, [0.0, 0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="threads"):
        scene.occluded(o, -UP, 1.0, threads=0)
