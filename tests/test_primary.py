"""Primary hits on a known box: distances, faces, normals, positions, misses."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from reference import TraceScene, primary_hits

# A 2 x 4 x 6 box centred at (1, 2, 3): faces at x in {0, 2}, y in {0, 4}, z in {0, 6}.
CENTER = np.array([1.0, 2.0, 3.0])
EXTENTS = np.array([2.0, 4.0, 6.0])


@pytest.fixture(scope="module")
def box():
    return trimesh.creation.box(extents=EXTENTS, transform=trimesh.transformations.translation_matrix(CENTER))


@pytest.fixture(scope="module")
def scene(box):
    return TraceScene(box.vertices, box.faces)


# origin, direction, expected distance, expected outward normal of the face hit
AXIS_RAYS = [
    ([1.0, 2.0, 10.0], [0.0, 0.0, -1.0], 4.0, [0.0, 0.0, 1.0]),
    ([1.0, 2.0, -5.0], [0.0, 0.0, 1.0], 5.0, [0.0, 0.0, -1.0]),
    ([7.0, 1.0, 2.0], [-1.0, 0.0, 0.0], 5.0, [1.0, 0.0, 0.0]),
    ([0.5, -3.0, 4.0], [0.0, 1.0, 0.0], 3.0, [0.0, -1.0, 0.0]),
    ([1.5, 12.0, 1.0], [0.0, -1.0, 0.0], 8.0, [0.0, 1.0, 0.0]),
]


def test_axis_rays_hit_the_box_at_known_distances_positions_and_normals(scene):
    o, d, t, n = (np.array(x, float) for x in zip(*AXIS_RAYS))
    hits = primary_hits(scene, o, d)
    assert hits["hit"].all()
    np.testing.assert_allclose(hits["t"], t, rtol=1e-6)
    np.testing.assert_allclose(hits["position"], o + t[:, None] * d, atol=1e-5)
    np.testing.assert_allclose(hits["normal"], n, atol=1e-6)


def test_prim_id_indexes_the_face_array_and_the_normal_is_that_faces_winding_normal(scene, box):
    rng = np.random.default_rng(11)
    targets = CENTER + rng.uniform(-0.45, 0.45, (500, 3)) * EXTENTS
    origins = CENTER + rng.normal(size=(500, 3)) * 20.0
    hits = primary_hits(scene, origins, targets - origins)
    hit = hits["hit"]
    assert hit.all()  # every ray aims inside the box, so each one hits it
    np.testing.assert_allclose(hits["normal"][hit], box.face_normals[hits["prim_id"][hit]], atol=1e-6)
    # Outside rays meet the front of a face: normal and ray oppose.
    assert np.all(np.einsum("ij,ij->i", hits["normal"], targets - origins) < 0)


def test_hit_positions_lie_on_the_box_surface(scene):
    rng = np.random.default_rng(12)
    origins = CENTER + rng.normal(size=(500, 3)) * 20.0
    hits = primary_hits(scene, origins, CENTER + rng.uniform(-0.4, 0.4, (500, 3)) * EXTENTS - origins)
    local = np.abs(hits["position"] - CENTER) / (EXTENTS / 2.0)
    assert np.all(np.abs(local.max(axis=1) - 1.0) < 1e-5)  # on some face ...
    assert np.all(local <= 1.0 + 1e-5)  # ... and within the box


def test_unnormalised_directions_still_give_distances(scene):
    o, d, t, _ = (np.array(x, float) for x in zip(*AXIS_RAYS))
    hits = primary_hits(scene, o, d * np.array([0.01, 3.0, 7.5, 100.0, 0.5])[:, None])
    np.testing.assert_allclose(hits["t"], t, rtol=1e-6)


def test_misses_have_infinite_t_prim_id_minus_one_and_nan_geometry(scene):
    origins = np.array([[1.0, 2.0, 10.0], [5.0, 2.0, 10.0], [1.0, 2.0, 10.0]])
    directions = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 0.0, -1.0]])
    hits = primary_hits(scene, origins, directions)
    assert hits["hit"].tolist() == [False, False, True]
    assert hits["t"][:2].tolist() == [np.inf, np.inf]
    assert hits["prim_id"][:2].tolist() == [-1, -1]
    assert np.isnan(hits["position"][:2]).all() and np.isnan(hits["normal"][:2]).all()
    assert np.isfinite(hits["position"][2]).all()


def test_first_hit_reports_zero_normals_on_a_miss(scene):
    t, prim, normal = scene.first_hit(np.array([[0.0, 50.0, 0.0]]), [0.0, 1.0, 0.0])
    assert t.tolist() == [np.inf] and prim.tolist() == [-1] and normal.tolist() == [[0.0, 0.0, 0.0]]


def test_result_dtypes_and_shapes(scene):
    o, d, _, _ = (np.array(x, float) for x in zip(*AXIS_RAYS))
    hits = primary_hits(scene, o.astype(np.float32), d.astype(np.float32))
    assert hits["t"].dtype == np.float64 and hits["t"].shape == (5,)
    assert hits["prim_id"].dtype == np.int64
    assert hits["position"].dtype == np.float64 and hits["position"].shape == (5, 3)
    assert hits["normal"].dtype == np.float64 and hits["normal"].shape == (5, 3)


def test_a_single_direction_is_shared_by_all_origins(scene):
    origins = np.array([[0.5, 1.0, 10.0], [1.5, 3.0, 20.0]])
    hits = primary_hits(scene, origins, [0.0, 0.0, -1.0])
    np.testing.assert_allclose(hits["t"], [4.0, 14.0], rtol=1e-6)


def test_empty_scene_misses_everything():
    scene = TraceScene(np.zeros((0, 3)), np.zeros((0, 3), int))
    hits = primary_hits(scene, np.zeros((2, 3)), [0.0, 0.0, 1.0])
    assert not hits["hit"].any() and np.isinf(hits["t"]).all()
