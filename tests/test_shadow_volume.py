"""Stencil shadow volumes (hybrid.techniques.shadow_volumes.shadow_volume) against Embree truth, and their geometry."""

from collections import Counter
from dataclasses import replace

import numpy as np
import pytest
from conftest import point_lit_scenes
import trimesh

from hybrid.scene.builtin import BUILTIN_SCENES, builtin_scene
from hybrid.compare.error_classes import shadow_boundary_distance
from hybrid.scene.model import DirectionalLight, Mesh, PointLight
from hybrid.scene.scene_file import scene_from_dict
from hybrid.techniques.shadow_volumes.silhouette import edge_adjacency, light_facing
from hybrid.techniques.shadow_volumes.shadow_volume import (
    ShadowVolumeOptions,
    build_volume,
    near_plane_may_be_shadowed,
)
from hybrid.truth.receivers import receivers

WIDTH = 160  # test images are 160 pixels wide, the height keeps each scene's aspect
MIN_AGREEMENT = 0.999  # issue 4: of receiver pixels
MAX_BOUNDARY_DISTANCE = 1.0  # pixels from a truth shadow boundary


def small(scene):
    camera = scene.camera
    return scene.with_resolution(WIDTH, max(1, round(WIDTH * camera.height / camera.width)))


def analyse(scene, **options):
    """Only shadow volumes (and their truth) on ``scene``."""
    from hybrid.pipeline.analysis import analyze, select_techniques

    scene = replace(scene, techniques=("shadow_volume",))
    return analyze(scene, select_techniques(scene, {"shadow_volume": options}), repeats=0)


def comparison(analysis, light):
    """(agreement over receivers, distances of the mismatches to a truth shadow boundary)."""
    layers = analysis.layers
    mask = receivers(light, layers["gbuffer.position"], layers["gbuffer.coverage"] > 0.5, layers["gbuffer.normal"])
    raster, truth = layers[f"shadow_volume:{light.name}.visibility"], layers[f"truth:{light.name}.visibility"]
    mismatch = mask & (raster != truth)
    assert mask.sum() > 1000, "too few receivers to measure agreement"
    return 1.0 - mismatch.sum() / mask.sum(), shadow_boundary_distance(truth, mask)[mismatch]


def metrics(analysis, light):
    return analysis.document["results"][f"shadow_volume:{light.name}"]["metrics"]


# --- against the truth --------------------------------------------------------


@pytest.mark.gl
@pytest.mark.parametrize("name", point_lit_scenes())
def test_agrees_with_truth_on_every_builtin_scene_except_at_shadow_boundaries(gl_ctx, name):
    scene = small(builtin_scene(name))
    analysis = analyse(scene)
    for light in scene.lights:
        agreement, distances = comparison(analysis, light)
        assert agreement >= MIN_AGREEMENT, (light.name, agreement)
        assert np.all(distances <= MAX_BOUNDARY_DISTANCE), (light.name, distances.max())


@pytest.mark.gl
@pytest.mark.parametrize("name", ["pillars", "spot-room"])
def test_zpass_zfail_silhouette_and_naive_volumes_give_the_same_pixels(gl_ctx, name):
    """Four ways to count one volume (a sun's and a spot's, whose dark caps are drawn): identical visibility."""
    scene = small(builtin_scene(name))
    light = scene.lights[0]
    results = {}
    for method in ("silhouette", "naive"):
        for mode in ("zpass", "zfail"):
            analysis = analyse(scene, method=method, mode=mode)
            assert metrics(analysis, light)["mode_used"] == mode
            results[method, mode] = analysis.layers[f"shadow_volume:{light.name}.visibility"]
    first = results["silhouette", "zpass"]
    for key, visibility in results.items():
        np.testing.assert_array_equal(visibility, first, err_msg=str(key))


def camera_in_the_sphere_shadow():
    """sphere-over-plane with the eye under the sphere, inside its shadow volume, looking out over the plane."""
    data = BUILTIN_SCENES["sphere-over-plane"][1]()
    data["camera"] = {"eye": [0.2, 0.5, 0.1], "target": [3, 0, -4], "fov": 60, "resolution": [WIDTH, 120], "near": 0.05, "far": 50}
    return scene_from_dict(data, source="test:camera-in-shadow")


@pytest.mark.gl
def test_camera_inside_a_shadow_volume_zfail_agrees_and_zpass_fails(gl_ctx):
    """z-pass counts the volume faces between the eye and the surface. With the eye inside the sphere's
    volume the near plane has cut that volume open: no face is crossed on the way in, so every count is
    one too low, 0 (lit) on the plane in the shadow and -1 outside it. The shadow disappears.
    z-fail counts the faces behind the surface, out to the dark cap at infinity, and never meets the eye."""
    scene = camera_in_the_sphere_shadow()
    light = scene.lights[0]
    zfail = analyse(scene, mode="zfail")
    agreement, distances = comparison(zfail, light)
    assert agreement >= MIN_AGREEMENT and np.all(distances <= MAX_BOUNDARY_DISTANCE)

    zpass = analyse(scene, mode="zpass")
    agreement, _ = comparison(zpass, light)
    assert agreement < 0.9, agreement
    layers = zpass.layers
    in_shadow = receivers(light, layers["gbuffer.position"], layers["gbuffer.coverage"] > 0.5, layers["gbuffer.normal"])
    in_shadow &= layers["truth:sun.visibility"] == 0
    assert in_shadow.sum() > 1000
    assert np.all(layers["shadow_volume:sun.visibility"][in_shadow] == 1.0), "z-pass should lose the whole shadow"
    assert set(np.unique(layers["shadow_volume:sun.count"])) == {-1.0, 0.0}


@pytest.mark.gl
def test_auto_mode_runs_zfail_where_the_camera_is_in_shadow_and_zpass_elsewhere(gl_ctx):
    for scene, expected in ((camera_in_the_sphere_shadow(), "zfail"), (small(builtin_scene("sphere-over-plane")), "zpass")):
        assert metrics(analyse(scene), scene.lights[0])["mode_used"] == expected, scene.name


def ground_quad_and_lights():
    """An open mesh: a one-sided square over the ground, wound to face up or down; a sun and a lamp."""
    data = {
        "name": "open-quads",
        "camera": {"eye": [0, 5, 7], "target": [0, 0.5, 0], "fov": 45, "resolution": [WIDTH, 120], "near": 0.1, "far": 50},
        "mesh": [{"name": "ground", "shape": "box", "size": [10, 0.2, 10], "translate": [0, -0.1, 0]}],
        "light": [
            {"name": "sun", "type": "directional", "direction": [0.3, -1.0, 0.2]},
            {"name": "lamp", "type": "point", "position": [-1.0, 4.0, 1.0]},
        ],
    }
    scene = scene_from_dict(data, source="test:open-quads")
    corners = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], dtype=np.float64)
    up, down = np.array([[0, 2, 1], [0, 3, 2]]), np.array([[0, 1, 2], [0, 2, 3]])
    quads = (Mesh("up", corners + [-1.5, 1.2, 0], up), Mesh("down", corners + [1.5, 1.5, -0.5], down))
    return replace(scene, meshes=scene.meshes + quads)


@pytest.mark.gl
@pytest.mark.parametrize("mode", ["zpass", "zfail"])
def test_open_meshes_fall_back_to_per_triangle_volumes_that_agree_with_truth(gl_ctx, mode):
    """Open meshes have no silhouette volume; each triangle, turned to the light, gets its own.

    In z-fail the quad wound away from the light is its own light cap drawn in
    its own vertex order (to match the z-fill) and counted with the opposite sign.
    """
    scene = ground_quad_and_lights()
    analysis = analyse(scene, mode=mode)
    expected = ["mesh 'up' has 4 open edges", "mesh 'down' has 4 open edges"]
    assert analysis.document["results"]["shadow_volume"]["metrics"]["meshes_not_closed"] == expected
    for light in scene.lights:
        assert metrics(analysis, light)["per_triangle_meshes"] == expected
        agreement, distances = comparison(analysis, light)
        assert agreement >= MIN_AGREEMENT and np.all(distances <= MAX_BOUNDARY_DISTANCE), light.name


@pytest.mark.gl
def test_each_light_is_counted_apart_and_shading_adds_them_like_the_truth(gl_ctx):
    """A sun and a point lamp over the pillars: each visibility agrees, and where both agree the images are equal."""
    scene = small(builtin_scene("pillars"))
    scene = replace(scene, lights=scene.lights + (PointLight("lamp", np.array([2.0, 6.0, 3.0]), 0.5),))
    analysis = analyse(scene, mode="zfail")
    agree_everywhere = np.ones(analysis.layers["gbuffer.coverage"].shape, dtype=bool)
    for light in scene.lights:
        agreement, distances = comparison(analysis, light)
        assert agreement >= MIN_AGREEMENT and np.all(distances <= MAX_BOUNDARY_DISTANCE), light.name
        layers = analysis.layers
        agree_everywhere &= layers[f"shadow_volume:{light.name}.visibility"] == layers[f"truth:{light.name}.visibility"]
    difference = np.abs(analysis.layers["shadow_volume.image"] - analysis.layers["truth.image"]).max(axis=-1)
    assert np.all(difference[agree_everywhere] == 0.0)


@pytest.mark.gl
def test_visibility_is_binary_and_zero_off_the_receivers(gl_ctx):
    scene = small(builtin_scene("spot-room"))
    analysis = analyse(scene)
    layers = analysis.layers
    light = scene.lights[0]
    visibility = layers["shadow_volume:spot.visibility"]
    mask = receivers(light, layers["gbuffer.position"], layers["gbuffer.coverage"] > 0.5, layers["gbuffer.normal"])
    assert visibility.dtype == np.float32 and set(np.unique(visibility)) <= {0.0, 1.0}
    assert np.all(visibility[~mask] == 0.0)
    count = layers["shadow_volume:spot.count"]
    assert np.array_equal(count, np.round(count))


# --- volume geometry (no GL) --------------------------------------------------


def finite(triangles, light, apex, reach=50.0):
    """Homogeneous triangles with their points at infinity brought in to a finite distance.

    For a point light, ``(p - L, 0)`` becomes ``L + reach (p - L)``: the volume
    cut off far away. For a directional light every point at infinity is the
    same ``(d, 0)``; it becomes ``apex + reach d``, the tip of a cone.
    """
    points = triangles[..., :3].astype(np.float64)
    at_infinity = triangles[..., 3] == 0
    origin = apex if light.kind == "directional" else light.position
    points[at_infinity] = origin + reach * points[at_infinity]
    return points


def closed_and_outward(volume, light, apex):
    """(every directed edge cancels, signed volume) of a volume brought in to a finite distance."""
    inward_turned_out = finite(volume.inward, light, apex)[:, ::-1]
    triangles = np.concatenate([finite(volume.outward, light, apex), inward_turned_out])
    balance = Counter()
    for triangle in triangles:
        for i in range(3):
            a, b = tuple(triangle[i]), tuple(triangle[(i + 1) % 3])
            balance[a, b] += 1
            balance[b, a] -= 1
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    signed_volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    return all(v == 0 for v in balance.values()), signed_volume


BALL_CENTER = np.array([0.0, 2.0, 0.0])
_ICOSPHERE = trimesh.creation.icosphere(subdivisions=2)
BALL = Mesh("ball", np.asarray(_ICOSPHERE.vertices) + BALL_CENTER, np.asarray(_ICOSPHERE.faces))
LIGHTS = [DirectionalLight("sun", np.array([0.3, -1.0, 0.2])), PointLight("lamp", np.array([0.5, 6.0, 0.4]))]


@pytest.mark.parametrize("method", ["silhouette", "naive"])
@pytest.mark.parametrize("light", LIGHTS, ids=["directional", "point"])
def test_zfail_volume_is_closed_and_wound_outward(method, light):
    """Sides, light cap and dark cap bound the volume: each edge is used once each way, and it encloses a positive volume."""
    volume = build_volume([edge_adjacency(BALL)], light, method=method, zfail=True)
    closed, signed_volume = closed_and_outward(volume, light, apex=BALL_CENTER)
    assert closed
    assert signed_volume > 0.0


@pytest.mark.parametrize("light, triangles_per_quad", list(zip(LIGHTS, (1, 2))), ids=["directional", "point"])
def test_naive_volume_is_three_quads_per_light_facing_triangle(light, triangles_per_quad):
    """A directional light's quads are triangles (their far edge is one point at infinity)."""
    adjacency = edge_adjacency(BALL)
    facing = int(light_facing(adjacency, light).sum())
    naive = build_volume([adjacency], light, method="naive", zfail=False)
    assert naive.triangle_count == 3 * triangles_per_quad * facing
    silhouette = build_volume([adjacency], light, method="silhouette", zfail=False)
    assert silhouette.triangle_count == triangles_per_quad * silhouette.silhouette_edges < naive.triangle_count / 10


def camera_at(eye, target):
    data = {
        "camera": {"eye": eye, "target": target, "fov": 45, "resolution": [64, 48], "near": 0.1, "far": 50},
        "mesh": [{"name": "crate", "shape": "box", "size": [1, 1, 1], "translate": [0, 3, 0]}],
        "light": [{"name": "sun", "type": "directional", "direction": [0, -1, 0]}],
    }
    return scene_from_dict(data, source="test:near-plane")


@pytest.mark.parametrize(
    "eye, light, shadowed",
    [
        ([0, 0.5, 0], DirectionalLight("sun", np.array([0.0, -1.0, 0.0])), True),  # under the crate, sun overhead
        ([4, 0.5, 0], DirectionalLight("sun", np.array([0.0, -1.0, 0.0])), False),  # beside it
        ([0, 0.5, 0], PointLight("lamp", np.array([0.0, 6.0, 0.0])), True),  # the crate between eye and lamp
        ([0, 0.5, 0], PointLight("lamp", np.array([0.0, 2.0, 0.0])), False),  # the lamp below the crate
    ],
)
def test_near_plane_test_finds_meshes_between_the_near_plane_and_the_light(eye, light, shadowed):
    scene = camera_at(eye, [eye[0], eye[1], eye[2] - 1.0])
    assert near_plane_may_be_shadowed(scene.camera, light, scene.meshes, scene.bounds()) == shadowed


@pytest.mark.parametrize("values", [{"method": "silhouettes"}, {"mode": "z-fail"}])
def test_unknown_method_or_mode_is_refused_by_name(values):
    with pytest.raises(ValueError, match=next(iter(values))):
        ShadowVolumeOptions(**values)
