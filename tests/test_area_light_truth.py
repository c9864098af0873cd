"""Area-light truth (reference.area_light) against closed forms: unoccluded irradiance, and a sphere's soft shadow.

- a disk of radius R facing a point at height h on its axis: E = L pi R^2 / (R^2 + h^2);
- a sphere of radius R at distance h: E = L pi R^2 / h^2 (the cosine of a point straight below);
- a rectangle, anywhere above: Lambert's polygon formula E = (L / 2) sum_i angle_i (n . unit(v_i x v_(i+1)));
- under a sphere occluder, the visible fraction is the share of the light's points whose segment to p
  misses the sphere, computed here in closed form per point of a fine grid on the light.
"""

import math

import numpy as np
import pytest
import trimesh

from reference import AreaLightGeometry, TraceScene, adaptive_area_light_visibility, area_light_visibility
from reference.replicates import PILOT_SAMPLES, PILOT_SEED

UP = np.array([0.0, 1.0, 0.0])
DOWN = -UP
X = np.array([1.0, 0.0, 0.0])


def _scene(*meshes):
    vertices, faces, offset = [], [], 0
    for mesh in meshes:
        vertices.append(mesh.vertices)
        faces.append(mesh.faces + offset)
        offset += len(mesh.vertices)
    return TraceScene(np.concatenate(vertices), np.concatenate(faces))


def _floor():
    return trimesh.creation.box(bounds=[[-100, -1, -100], [100, 0, 100]])


def _up(n):
    return np.tile(UP, (n, 1))


def _within(estimate, stderr, expected, what):
    assert np.all(np.abs(estimate - expected) <= 3 * stderr + 1e-12), f"{what}: {estimate} vs {expected} (stderr {stderr})"


def test_unoccluded_disk_irradiance_on_its_axis_is_the_form_factor():
    radius, height = 0.5, 2.0
    light = AreaLightGeometry("disk", np.array([0.0, height, 0.0]), DOWN, X, (radius,), radiance=3.0)
    e = area_light_visibility(_scene(_floor()), np.zeros((1, 3)), _up(1), light, samples=4096)
    _within(e.irradiance, e.irradiance_stderr, 3.0 * math.pi * radius**2 / (radius**2 + height**2), "disk")
    assert e.visibility[0] == 1.0


def test_unoccluded_sphere_irradiance_below_it_is_pi_sin_squared():
    radius, height = 0.4, 1.5
    light = AreaLightGeometry("sphere", np.array([0.0, height, 0.0]), DOWN, X, (radius,))
    e = area_light_visibility(_scene(_floor()), np.zeros((1, 3)), _up(1), light, samples=4096)
    _within(e.irradiance, e.irradiance_stderr, math.pi * radius**2 / height**2, "sphere")


def _polygon_irradiance(p, n, corners):
    """Lambert: E / L = 1/2 sum over edges of the angle they subtend times n . the edge plane's unit normal."""
    v = corners - p
    total = 0.0
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        cross = np.cross(a, b)
        angle = math.atan2(np.linalg.norm(cross), a @ b)
        total += angle * (n @ cross) / np.linalg.norm(cross)
    return abs(total) / 2.0


def test_unoccluded_rectangle_irradiance_anywhere_below_is_lamberts_polygon_formula():
    light = AreaLightGeometry("rect", np.array([0.3, 2.0, -0.2]), DOWN, X, (1.2, 0.5), radiance=2.0)
    points = np.array([[0.0, 0.0, 0.0], [1.5, 0.0, 0.7], [-2.0, 0.0, -1.0]])
    e = area_light_visibility(_scene(_floor()), points, _up(3), light, samples=4096)
    z = np.cross(light.normal, light.tangent)
    corners = np.array([light.centre + sx * 0.6 * X + sz * 0.25 * z for sx, sz in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    expected = [2.0 * _polygon_irradiance(p, UP, corners) for p in points]
    _within(e.irradiance, e.irradiance_stderr, np.array(expected), "rectangle")


def _sphere_blocks(p, y, centre, radius):
    """Does the segment p -> y (each (M, 3)) pass through the sphere?"""
    d = y - p
    f = p - centre
    a, b, c = np.einsum("ij,ij->i", d, d), 2 * np.einsum("ij,ij->i", f, d), np.einsum("ij,ij->i", f, f) - radius**2
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(disc)) / (2 * a)
    return (disc > 0) & (t > 0) & (t < 1)


def test_the_soft_shadow_of_a_sphere_is_the_share_of_the_light_it_hides():
    centre, radius = np.array([0.0, 1.0, 0.0]), 0.5
    light = AreaLightGeometry("disk", np.array([0.0, 3.0, 0.0]), DOWN, X, (0.6,))
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=radius)
    sphere.vertices += centre
    points = np.column_stack([np.linspace(0.0, 2.0, 21), np.zeros(21), np.zeros(21)])  # from umbra to full light
    e = area_light_visibility(_scene(_floor(), sphere), points, _up(len(points)), light, samples=4096)
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 201), np.linspace(-1, 1, 201)), -1).reshape(-1, 2)
    grid = grid[np.linalg.norm(grid, axis=1) <= 1.0] * 0.6
    light_points = light.centre + grid[:, 0:1] * X + grid[:, 1:2] * np.array([0.0, 0.0, 1.0])
    expected = np.array([1.0 - _sphere_blocks(np.tile(p, (len(light_points), 1)), light_points, centre, radius).mean() for p in points])
    assert e.visibility[0] == 0.0 and e.visibility[-1] == 1.0  # umbra under the centre, full light far out
    tessellation = 0.01  # the icosphere lies inside the sphere by ~1e-3 of its radius
    assert np.all(np.abs(e.visibility - expected) <= 3 * e.visibility_stderr + tessellation), np.c_[e.visibility, expected]


def test_adaptive_counts_follow_the_penumbra_and_bring_no_bias():
    centre, radius = np.array([0.0, 1.0, 0.0]), 0.5
    light = AreaLightGeometry("rect", np.array([0.0, 3.0, 0.0]), DOWN, X, (1.0, 1.0))
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=radius)
    sphere.vertices += centre
    scene = _scene(_floor(), sphere)
    points = np.column_stack([np.linspace(0.0, 2.5, 40), np.zeros(40), np.zeros(40)])
    fixed = area_light_visibility(scene, points, _up(40), light, samples=2048, seed=1)
    adaptive = adaptive_area_light_visibility(scene, points, _up(40), light, tolerance=0.01, max_samples=2048, seed=2)
    in_penumbra = (fixed.visibility > 0.05) & (fixed.visibility < 0.95)
    assert adaptive.samples[in_penumbra].mean() > adaptive.samples[~in_penumbra].mean()
    z = (adaptive.visibility - fixed.visibility) / np.hypot(adaptive.visibility_stderr, fixed.visibility_stderr).clip(1e-9)
    assert abs(z[in_penumbra].mean()) < 4 / math.sqrt(in_penumbra.sum())  # no systematic offset
    assert adaptive.selection is not None and adaptive.rays == adaptive.samples.sum() + 32 * 40


def test_the_pilot_and_so_the_counts_and_the_regions_are_the_same_for_every_seed_and_the_estimate_is_not():
    """A new seed redraws the estimate over the same umbra, penumbra and lit pixels (reference.replicates.pilot_stream)."""
    light = AreaLightGeometry("rect", np.array([0.0, 3.0, 0.0]), DOWN, X, (1.0, 1.0))
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.5)
    sphere.vertices += [0.0, 1.0, 0.0]
    scene = _scene(_floor(), sphere)
    points = np.column_stack([np.linspace(0.0, 2.5, 40), np.zeros(40), np.zeros(40)])
    runs = [adaptive_area_light_visibility(scene, points, _up(40), light, tolerance=0.02, max_samples=512, seed=s) for s in (0, 1, 12345)]
    for run in runs[1:]:
        np.testing.assert_array_equal(run.selection, runs[0].selection)
        np.testing.assert_array_equal(run.samples, runs[0].samples)
        assert not np.array_equal(run.visibility, runs[0].visibility)
    for seed in (0, 1, PILOT_SEED):  # at the pilot's count, an estimate from the pilot's stream would be the selection itself
        fixed = area_light_visibility(scene, points, _up(40), light, samples=PILOT_SAMPLES, seed=seed, selection=True)
        np.testing.assert_array_equal(fixed.selection, runs[0].selection)
        assert np.mean(fixed.visibility == fixed.selection) < 1.0


@pytest.mark.parametrize("options, named", [({"samples": 40}, "multiple of 16")])
def test_bad_options_are_refused_by_name(options, named):
    light = AreaLightGeometry("disk", np.array([0.0, 2.0, 0.0]), DOWN, X, (0.5,))
    with pytest.raises(ValueError, match=named):
        area_light_visibility(_scene(_floor()), np.zeros((1, 3)), _up(1), light, **options)
