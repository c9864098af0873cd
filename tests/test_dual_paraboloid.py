"""The dual-paraboloid shadow map of a point light (hybrid.techniques.shadow_maps.dual_paraboloid)."""

from dataclasses import replace

import numpy as np
import pytest

from hybrid.core import names
from hybrid.raster.light_space import (
    PARABOLOID_AXES,
    fit_cube,
    fit_dual_paraboloid,
    paraboloid_coordinates,
)
from hybrid.scene.transforms import normalize, transform_points

LIGHT = np.array([0.5, 2.0, -1.0])
BOUNDS = (LIGHT - 10, LIGHT + 10)


def _texel_ray(uv):
    """The ray through paraboloid coordinates (N, 2) as the depth pass takes it (shaders/shadow_depth.glsl): (2u, 2v, rho^2 - 1) / (1 + rho^2)."""
    rho2 = (uv**2).sum(axis=1, keepdims=True)
    return np.concatenate([2.0 * uv, rho2 - 1.0], axis=1) / (1.0 + rho2)


def _hemisphere(frusta, points):
    """0 (front) or 1 (back) per point, as the lookup picks it (shaders/shadow_lookup.glsl): the -z side of the front's view."""
    return np.where(-transform_points(frusta[0].view, points)[:, 2] >= 0.0, 0, 1)


def _directions(count, seed):
    return normalize(np.random.default_rng(seed).normal(size=(count, 3)))


def test_the_paraboloid_mapping_round_trips_and_maps_a_hemisphere_onto_the_unit_disk_by_tan_half_angle():
    d = _directions(5000, 1)
    front = d[-d[:, 2] >= 0]  # view space: the axis is -z
    uv = paraboloid_coordinates(front * np.random.default_rng(2).uniform(0.1, 50, size=(len(front), 1)))  # any distance
    assert np.allclose(_texel_ray(uv), front, atol=1e-12)  # the depth pass's ray inverts the mapping
    theta = np.arccos(np.clip(-front[:, 2], -1, 1))
    assert np.allclose(np.linalg.norm(uv, axis=1), np.tan(theta / 2), atol=1e-12)  # the stereographic projection
    assert np.all(np.linalg.norm(uv, axis=1) <= 1 + 1e-12)
    rim = normalize(np.concatenate([d[:, :2], np.zeros((len(d), 1))], axis=1))  # s = 0: on the unit circle
    assert np.allclose(np.linalg.norm(paraboloid_coordinates(rim), axis=1), 1.0)


def test_each_point_falls_inside_the_disk_of_the_hemisphere_the_lookup_picks():
    rng = np.random.default_rng(4)
    points = LIGHT + _directions(4000, 3) * rng.uniform(0.1, 5.0, size=(4000, 1))
    for axis in PARABOLOID_AXES.values():
        frusta = fit_dual_paraboloid(LIGHT, axis, BOUNDS, 256)
        chosen = _hemisphere(frusta, points)
        assert np.array_equal(chosen == 0, (points - LIGHT) @ axis >= 0)
        for index, frustum in enumerate(frusta):
            texel = frustum.texel_coordinates(points[chosen == index])
            assert np.all(frustum.rim_distance(texel) >= -1e-9), index
            assert np.all(np.linalg.norm(texel - 128, axis=1) <= 128 + 1e-9)


def test_the_texel_jacobian_is_the_mapping_s_derivative_and_a_texel_spans_2_r_1_plus_s_over_size():
    size = 512
    frustum = fit_dual_paraboloid(LIGHT, PARABOLOID_AXES["z"], BOUNDS, size)[0]
    rng = np.random.default_rng(5)
    points = LIGHT + _directions(3000, 6) * rng.uniform(0.2, 8.0, size=(3000, 1))
    points = points[(points - LIGHT)[:, 2] >= 0.05 * np.linalg.norm(points - LIGHT, axis=1)]
    h = 1e-6
    numeric = np.stack([(frustum.texel_coordinates(points + h * e) - frustum.texel_coordinates(points - h * e)) / (2 * h) for e in np.eye(3)], axis=2)
    assert np.allclose(frustum.texel_jacobian(points), numeric, rtol=1e-5, atol=1e-3)
    r = np.linalg.norm(points - LIGHT, axis=1)
    s = (points - LIGHT)[:, 2] / r
    world = frustum.texel_world_size(points, normalize(LIGHT - points))
    assert np.allclose(world, 2 * r * (1 + s) / size, rtol=1e-9)
    # At the axis a texel spans twice the angle of a cube face's central texel; at the rim the same angle.
    cube_centre = fit_cube(LIGHT, BOUNDS, size)[4].texel_world_size(LIGHT[None] + [[0, 0, 1.0]], [[0, 0, -1.0]])
    assert frustum.texel_world_size(LIGHT[None] + [[0, 0, 1.0]], [[0, 0, -1.0]]) == pytest.approx(2 * cube_centre)
    assert frustum.texel_world_size(LIGHT[None] + [[1.0, 0, 0]], [[-1.0, 0, 0]]) == pytest.approx(cube_centre)


def test_bad_options_are_named():
    from hybrid.techniques.shadow_maps.dual_paraboloid import DualParaboloidOptions

    with pytest.raises(ValueError, match="axis"):
        DualParaboloidOptions(axis="w")
    with pytest.raises(ValueError, match="paraboloid_depth"):
        DualParaboloidOptions(paraboloid_depth="linear")


# point-room at 96x72, size 2048 (the default): 38 of 6892 receivers wrong (0.55%; the cube map: none), every
# one within the edge band of a truth shadow boundary. They are the per-vertex projection's error: the boxes'
# straight edges (2 triangles a face) should be arcs on the paraboloid, so their shadows' edges move by the
# chord's distance from the arc, a distance fixed by the geometry, not by the map's size (0.70 to 0.75% at
# 512x384 for sizes 256 to 2048). The band is about one pixel wide here; a pixel more across it along every
# edge (rasterisation rounding) would double it, hence the bound: twice the measured share.
POINT_ROOM_MISCLASSIFIED = 2 * 38 / 6892


@pytest.mark.gl
def test_on_point_room_the_lookup_picks_the_named_hemisphere_and_misclassifies_within_twice_the_measured_share(run_scene):
    analysis = run_scene("point-room", (96, 72), dual_paraboloid={})
    metrics = analysis.document["results"]["dual_paraboloid:bulb"]["metrics"]
    assert metrics["misclassified"] < POINT_ROOM_MISCLASSIFIED
    assert metrics["d_measured_rel_error_p95"] < 0.05  # the texel size d uses agrees with the texels the lookup wrote
    from hybrid.scene.builtin import builtin_scene
    from hybrid.truth.receivers import receivers

    scene = builtin_scene("point-room").with_resolution(96, 72)
    layers = analysis.layers
    light = scene.light("bulb")
    mask = receivers(light, layers[names.POSITION], layers[names.COVERAGE] > 0.5, layers[names.NORMAL])
    split = layers[names.resource("dual_paraboloid", "split", "bulb")][mask]
    expected = np.where((layers[names.POSITION][mask].astype(np.float64) - light.position) @ PARABOLOID_AXES["z"] >= 0, 0, 1)
    assert np.mean(split == expected) > 0.999  # float32 ties on the seam's plane may go either way
    assert set(np.unique(split)) == {0.0, 1.0}  # the room lies on both sides of the light


@pytest.mark.gl
def test_errors_near_the_rim_are_reported_apart_over_the_comparisons_receivers(run_scene):
    # At size 64 a texel at the rim spans 1/32 radian: the seam's band holds receivers at 96x72.
    analysis = run_scene("point-room", (96, 72), dual_paraboloid={"size": 64})
    metrics = analysis.document["results"]["dual_paraboloid:bulb"]["metrics"]
    near = metrics["near_paraboloid_rim"]
    assert 0 < near < 0.1
    parts = near * metrics["misclassified_near_paraboloid_rim"] + (1 - near) * metrics["misclassified_away_from_paraboloid_rim"]
    assert parts == pytest.approx(metrics["misclassified"], abs=1e-12)  # the same receivers and errors as the error classes
    rim = analysis.layers[names.resource("dual_paraboloid", "rim_distance", "bulb")]
    classified = analysis.layers[names.resource("dual_paraboloid", "error_class", "bulb")] > 0
    assert np.all(rim[~classified] == 0) and np.all(rim[classified] > -1e-3)  # within the disk (float32 rounding)
    assert np.mean(rim[classified] < 1.0) == pytest.approx(near)


def _tessellated(scene, times, meshes):
    """``scene`` with the named meshes' triangles split in four ``times`` times: the same surfaces, shorter edges."""
    import trimesh

    out = []
    for mesh in scene.meshes:
        vertices, faces = mesh.vertices, mesh.faces
        for _ in range(times if mesh.name in meshes else 0):
            vertices, faces = trimesh.remesh.subdivide(vertices, faces)
        out.append(replace(mesh, vertices=np.asarray(vertices, dtype=np.float64), faces=np.asarray(faces, dtype=np.int64)))
    return replace(scene, meshes=tuple(out))


@pytest.mark.gl
def test_coarse_casters_err_at_least_four_times_as_much_as_the_same_casters_finely_tessellated(gl_ctx):
    """The per-vertex projection's error is the chord's distance from the arc, which falls with the square of an edge's length.

    Every box of point-room split twice (its edges 4 times shorter): the
    same surfaces, so the same truth, and 16 times smaller chord errors;
    measured 38 misclassified pixels coarse, 4 fine (pixel rounding along
    the edges keeps a floor).
    """
    from hybrid.pipeline.analysis import Settings, analyze, select_techniques
    from hybrid.scene.builtin import builtin_scene

    base = replace(builtin_scene("point-room").with_resolution(96, 72), techniques=("dual_paraboloid",))
    boxes = {mesh.name for mesh in base.meshes if mesh.name != "ball"}
    wrong = {}
    for times in (0, 2):
        scene = _tessellated(base, times, boxes)
        result = analyze(scene, select_techniques(scene), settings=Settings(seed=0), repeats=0).document["results"]["dual_paraboloid:bulb"]
        wrong[times] = result["metrics"]["misclassified_pixels"]
    assert wrong[0] >= 4 * wrong[2] and wrong[0] > 0, wrong


@pytest.mark.gl
def test_a_dual_paraboloid_map_is_offered_for_point_lights_only(run_scene):
    from hybrid.core.errors import HybridError

    with pytest.raises(HybridError, match="supports point lights"):
        run_scene("spot-room", (32, 24), dual_paraboloid={})
