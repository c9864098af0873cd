"""The cone truth: a cone tracer's cones traced exactly with Embree, and df_ao's estimate on the exact distance."""

import math

import numpy as np
import pytest
from reference import TraceScene

from hybrid.truth.cone_truth import cap_directions, cone_ambient_occlusion, field_ambient_occlusion, lifted_cones, tangent_frames


def _box(low, high):
    v = np.array([[x, y, z] for z in (low[2], high[2]) for y in (low[1], high[1]) for x in (low[0], high[0])], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    return v, np.array([f for a, b, c, d in quads for f in ((a, b, c), (a, c, d))], np.int64)


def _floor_and_ceiling(height):
    """A floor (top at z = 0) and a ceiling (bottom at z = height), 40 units across: (vertices, faces)."""
    v1, f1 = _box((-20.0, -20.0, -1.0), (20.0, 20.0, 0.0))
    v2, f2 = _box((-20.0, -20.0, height), (20.0, 20.0, height + 1.0))
    return np.concatenate([v1, v2]), np.concatenate([f1, f2 + len(v1)])


AXES = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, -0.6, 0.8]])
POINTS = np.array([[0.0, 0.0, 0.0], [1.5, -2.0, 0.0], [-3.0, 0.5, 0.0]])
UP = np.tile([0.0, 0.0, 1.0], (3, 1))


def test_cap_directions_fill_the_cap_evenly():
    cos_half = math.cos(math.radians(30.0))
    d = cap_directions(512, cos_half)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-12)
    assert d[:, 2].min() >= cos_half - 1e-12
    assert abs(d[:, 2].mean() - (1.0 + cos_half) / 2.0) < 1e-9  # the uniform cap's mean cosine
    assert np.linalg.norm(d[:, :2].mean(axis=0)) < 0.01


def test_tangent_frames_are_orthonormal_about_the_normal():
    normals = np.array([[0.0, 1.0, 0.0], [0.3, -0.2, 0.93], [1.0, 0.0, 0.0]])
    t, b = tangent_frames(normals, np.array([0.0, 0.25, 0.7]))
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    for u, w in ((t, b), (t, n), (b, n)):
        np.testing.assert_allclose(np.sum(u * w, axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, rtol=1e-12)


def test_cones_under_nothing_are_open_and_under_a_low_ceiling_closed():
    tan = math.tan(math.radians(30.0))
    open_scene = TraceScene(*_box((-20.0, -20.0, -1.0), (20.0, 20.0, 0.0)))
    ao = cone_ambient_occlusion(open_scene, POINTS, UP, np.zeros(3), AXES, tan, 1.0, rays=64)
    np.testing.assert_array_equal(ao, 1.0)
    closed = TraceScene(*_floor_and_ceiling(0.2))
    ao = cone_ambient_occlusion(closed, POINTS, UP, np.zeros(3), AXES, tan, 1.0, rays=64)
    np.testing.assert_array_equal(ao, 0.0)  # every ray above the horizon meets the ceiling within 0.2 / cos(67 degrees) < 1


def test_a_ceiling_hides_the_rays_that_reach_it():
    """A ceiling at height c hides a ray of elevation cosine z exactly where c / z is within the reach: count them."""
    tan, c, reach = math.tan(math.radians(30.0)), 0.5, 0.55
    ao = cone_ambient_occlusion(TraceScene(*_floor_and_ceiling(c)), POINTS[:1], UP[:1], np.zeros(1), AXES[:1], tan, reach, rays=256)
    z = cap_directions(256, 1.0 / math.sqrt(1.0 + tan * tan))[:, 2]
    assert ao[0] == pytest.approx(1.0 - np.mean(c / z <= reach), abs=1e-12)
    assert 0.0 < ao[0] < 1.0


def test_the_same_seed_gives_the_same_cone_truth_and_another_seed_another():
    scene = TraceScene(*_floor_and_ceiling(0.5))
    args = (scene, POINTS, UP, np.array([0.1, 0.2, 0.3]), AXES[1:], 0.4, 0.8)
    first, again, other = (cone_ambient_occlusion(*args, rays=16, seed=s) for s in (3, 3, 4))
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)


def test_lifted_cones_tilt_toward_the_normal_and_narrow():
    tan = math.tan(math.radians(30.0))
    axes, tans, reach = lifted_cones(AXES, tan, 2.0)
    assert np.all(axes[:, 2] >= AXES[:, 2]) and np.all(tans < tan) and np.all(reach > 2.0)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=1), 1.0, rtol=1e-12)
    same, same_tan, same_reach = lifted_cones(AXES, tan, 2.0, lift=0.0)
    np.testing.assert_allclose(same, AXES, atol=1e-15)
    np.testing.assert_allclose(same_tan, tan)


def test_field_ao_on_the_exact_distance_is_df_aos_formula_between_two_planes():
    c, radius, steps = 0.6, 1.0, 6
    ao = field_ambient_occlusion(*_floor_and_ceiling(c), POINTS, UP, radius, steps)
    d = radius * np.arange(1, steps + 1) / steps
    signed = np.where(d < c, np.minimum(d, c - d), -(d - c))  # nearest of floor and ceiling; inside the ceiling beyond c
    expected = 1.0 - np.clip((d - signed) / d, 0.0, 1.0).mean()
    np.testing.assert_allclose(ao, expected, atol=1e-9)


def test_a_lifted_apex_and_a_late_start_count_hits_within_the_reach_of_the_apex():
    tan, c, apex, start, reach = math.tan(math.radians(30.0)), 0.6, 0.1, 0.05, 0.55
    ao = cone_ambient_occlusion(TraceScene(*_floor_and_ceiling(c)), POINTS[:1], UP[:1], np.zeros(1), AXES[:1], tan, reach, rays=256, apex=apex, start=start)
    z = cap_directions(256, 1.0 / math.sqrt(1.0 + tan * tan))[:, 2]
    assert ao[0] == pytest.approx(1.0 - np.mean((c - apex) / z <= reach), abs=1e-12)
    assert 0.0 < ao[0] < 1.0
