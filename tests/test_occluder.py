"""The first occluder on a shadow ray (reference.occluder): its distance and triangle, agreement with the hard-shadow truth."""

import numpy as np
import trimesh

from reference import TraceScene, directional_visibility
from reference.occluder import first_occluder

UP = np.array([0.0, 1.0, 0.0])


def _slabs():
    """A ground slab (top at y = 0) under two slabs 0.1 thick: the low one over x < 0 (bottom at y = 1), the high one over x > 0 (bottom at y = 3)."""
    ground = trimesh.creation.box(extents=(10.0, 0.1, 10.0))
    ground.apply_translation((0.0, -0.05, 0.0))
    low = trimesh.creation.box(extents=(2.0, 0.1, 2.0))
    low.apply_translation((-1.0, 1.05, 0.0))
    high = trimesh.creation.box(extents=(2.0, 0.1, 2.0))
    high.apply_translation((1.0, 3.05, 0.0))
    faces = np.cumsum([0, len(ground.faces), len(low.faces), len(high.faces)])
    mesh = trimesh.util.concatenate([ground, low, high])
    return TraceScene(mesh.vertices, mesh.faces), faces


def test_the_distance_is_the_gap_to_the_first_caster_and_the_triangle_is_one_of_its_faces():
    scene, faces = _slabs()
    points = np.array([[-1.0, 0.0, 0.5], [1.0, 0.0, -0.5], [4.0, 0.0, 0.0]])  # under the low slab, under the high one, in the open
    distance, triangle = first_occluder(scene, points, UP, to_light=UP)
    np.testing.assert_allclose(distance[:2], [1.0, 3.0], atol=2e-5)  # less the origin's offset, 1/65536 above y = 0
    assert faces[1] <= triangle[0] < faces[2] and faces[2] <= triangle[1] < faces[3]
    assert distance[2] == np.inf and triangle[2] == -1


def test_a_point_lights_segment_ends_at_the_light():
    scene, _ = _slabs()
    distance, triangle = first_occluder(scene, [[1.0, 0.0, 0.0]], UP, light_position=[1.0, 2.0, 0.0])
    assert distance[0] == np.inf and triangle[0] == -1  # the high slab lies beyond the light


def test_rays_are_blocked_exactly_where_the_hard_shadow_truth_says_so():
    scene, _ = _slabs()
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-3, 3, 2000), np.zeros(2000), rng.uniform(-1.5, 1.5, 2000)])
    to_light = np.array([0.3, 1.0, 0.2])
    distance, _ = first_occluder(scene, points, UP, to_light=to_light)
    lit = directional_visibility(scene, points, UP, to_light)
    np.testing.assert_array_equal(np.isfinite(distance), lit == 0.0)
