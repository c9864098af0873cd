"""A shadow ray's first occluder's local thickness (hybrid.truth.thickness): a box's side across, a sphere's diameter, a sheet's 0, whichever face the ray enters by."""

import numpy as np
import pytest
import trimesh

from reference import TraceScene
from hybrid.truth.thickness import crossing, crossing_thickness

UP = np.array([0.0, 1.0, 0.0])


def _scene(*meshes):
    mesh = trimesh.util.concatenate(list(meshes))
    return TraceScene(mesh.vertices, mesh.faces)


def _box(extents, centre):
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(centre)
    return box


def _ground():
    return _box((20.0, 0.1, 20.0), (0.0, -0.05, 0.0))


def test_a_fin_is_as_thin_as_it_is_wide_whether_the_ray_crosses_its_sides_or_enters_by_its_end():
    scene = _scene(_ground(), _box((0.05, 1.5, 2.0), (0.0, 0.75, 0.0)))  # a fin 0.05 wide (x), 1.5 tall, 2 long (z from -1 to 1)
    across = np.array([-0.8, 1.0, 0.0])  # in by one side, out by the other
    lengthwise = np.array([0.02, 0.5, 1.0])  # in by the end face (z = -1, at x = 0.02), out by the side x = 0.025 a quarter further on
    side = crossing_thickness(scene, [[0.6, 0.0, 0.0]], UP, to_light=across)
    end = crossing_thickness(scene, [[0.01, 0.0, -1.5]], UP, to_light=lengthwise)
    # less the offset of the ray's origin off the face (Waechter & Binder: 2^-16 for a coordinate under 1/32, x = 0.025 here); across the end face alone it would be 2
    np.testing.assert_allclose([side[0], end[0]], [0.05 - 2**-16] * 2, atol=1e-7)
    distance, _, _, chord = crossing(scene, [[0.6, 1e-3, 0.0]], across)
    slant = np.linalg.norm(across) / 0.8  # the path through it per unit of its width, less the entry's offset again
    assert chord[0] == pytest.approx((0.05 - 2**-16) * slant, abs=1e-7) and 0 < distance[0] < np.inf


def test_a_sphere_is_its_diameter_thick_and_a_ray_that_meets_nothing_has_no_thickness():
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.5)
    sphere.apply_translation((0.0, 2.0, 0.0))
    scene = _scene(_ground(), sphere)
    thickness = crossing_thickness(scene, [[0.0, 0.0, 0.0], [0.2, 0.0, 0.1], [3.0, 0.0, 0.0]], UP, to_light=UP)
    np.testing.assert_allclose(thickness[:2], [1.0, 1.0], atol=2e-3)  # along the entry normal: a diameter, wherever it enters
    assert thickness[2] == np.inf


def test_a_sheet_with_nothing_behind_it_is_zero_thick_and_a_point_lights_segment_ends_at_the_light():
    vertices = np.array([[-1.0, 1.0, -1.0], [1.0, 1.0, -1.0], [1.0, 1.0, 1.0], [-1.0, 1.0, 1.0]])
    sheet = trimesh.Trimesh(vertices, [[0, 2, 1], [0, 3, 2]], process=False)  # one quad at y = 1, open
    scene = _scene(_ground(), sheet)
    assert crossing_thickness(scene, [[0.0, 0.0, 0.0]], UP, to_light=UP)[0] == 0.0
    assert crossing_thickness(scene, [[0.0, 0.0, 0.0]], UP, light_position=[0.0, 0.5, 0.0])[0] == np.inf  # the sheet lies beyond the light
