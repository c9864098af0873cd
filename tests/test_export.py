"""hybrid export: another renderer gets hybrid's exact view, and the exported scene rebuilds the same G-buffer."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid.core import names
from hybrid.core.errors import HybridError
from hybrid.core.graph import run_pass
from hybrid.external.export import FILES, export_scene
from hybrid.pipeline.frame import Frame
from hybrid.raster.gbuffer import GBufferPass
from hybrid.report.report_set import MANIFEST
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.gltf import load_gltf
from hybrid.scene.scene_file import load_scene_file
from hybrid.scene.transforms import look_at, normalize, orthographic, perspective
from hybrid.techniques import TECHNIQUES, load_all
from hybrid.techniques.shadow_maps.family import ShadowMapFitPass
from hybrid.truth.receivers import receivers

HYBRID = Path(sys.executable).with_name("hybrid")
FLOAT32 = np.finfo(np.float32).eps


def _gbuffer(scene):
    return run_pass(GBufferPass(), Frame(scene), {})


def _exported(scene_name, folder, resolution=(80, 60)):
    """(scene, its G-buffer, camera.json) of a built-in scene exported into ``folder``."""
    scene = builtin_scene(scene_name).with_resolution(*resolution)
    gbuffer = _gbuffer(scene)
    export_scene(scene, folder, gbuffer)
    return scene, gbuffer, json.loads((folder / "camera.json").read_text())


@pytest.mark.parametrize("scene_name", ["sphere-over-plane", "spot-room", "long-light-room"])
def test_the_exported_scene_rebuilds_the_g_buffer_bit_for_bit(gl_ctx, tmp_path, scene_name):
    scene, original, _ = _exported(scene_name, tmp_path / "export")
    rebuilt = _gbuffer(load_scene_file(tmp_path / "export" / "scene.toml"))
    for layer in (names.POSITION, names.NORMAL, names.DEPTH, names.COVERAGE, names.TRIANGLE):
        np.testing.assert_array_equal(rebuilt[layer], original[layer], err_msg=layer)


def test_camera_json_projects_each_g_buffer_point_to_its_own_pixel_centre(gl_ctx, tmp_path):
    """The documented conventions hold: clip = P V p, row 0 at the top, centres at +0.5."""
    _, gbuffer, camera = _exported("sphere-over-plane", tmp_path / "export", (64, 48))
    width, height = camera["resolution"]
    covered = gbuffer[names.COVERAGE]
    points = gbuffer[names.POSITION][covered].astype(np.float64)
    clip = np.c_[points, np.ones(len(points))] @ (np.array(camera["projection"]) @ np.array(camera["view"])).T
    ndc = clip[:, :2] / clip[:, 3:]
    x = (ndc[:, 0] + 1) / 2 * width
    y = (1 - ndc[:, 1]) / 2 * height
    rows, cols = np.nonzero(covered)
    np.testing.assert_allclose(x, cols + 0.5, atol=1e-3)
    np.testing.assert_allclose(y, rows + 0.5, atol=1e-3)


def _normal_tolerance(scene):
    """(F,): how far each face's unit normal may turn when its corners are rounded to float32, as glTF stores them.

    hybrid computes a face's normal from its corners; moving each by up to
    d (float32's spacing at the face) turns it by about d over the face's
    smallest altitude, with a margin of 4.
    """
    vertices, faces = scene.triangles()
    corners = vertices[faces]
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)
    area = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1) / 2
    altitude = 2 * area / edges.max(axis=1)
    return 4 * FLOAT32 * np.abs(corners).max(axis=(1, 2)) / altitude + FLOAT32


def _light_parameters(light):
    """What hybrid computes with of a light: its kind, name, intensity and geometry (directions as unit vectors)."""
    values = {"kind": light.kind, "name": light.name, "intensity": light.intensity}
    if light.kind == "directional":
        values["direction"] = normalize(light.direction)
    else:
        values["position"] = light.position
    if light.kind == "spot":
        values.update(axis=light.axis, fov=light.fov)
    if light.kind == "area":
        values.update(shape=light.shape, size=np.array(light.size), normal=light.normal, tangent=light.tangent)
    return values


# A sun (pillars), a spot, a point light, a rect and a disk area light, and a scene a million units from the origin.
ROUND_TRIPS = ["pillars", "spot-room", "point-room", "long-light-room", "spheres-under-area-light", "pillars-far"]


@pytest.mark.parametrize("scene_name", ROUND_TRIPS)
def test_the_exported_glb_gives_the_same_g_buffer_lights_camera_and_meshes(gl_ctx, tmp_path, scene_name):
    scene, original, _ = _exported(scene_name, tmp_path / "export")
    loaded = load_gltf(tmp_path / "export" / "scene.glb")  # as `hybrid analyze scene.glb` loads it
    again = _gbuffer(loaded)
    np.testing.assert_allclose(loaded.origin, scene.origin, rtol=0, atol=FLOAT32 * np.abs(scene.origin).max(initial=0.0))
    np.testing.assert_array_equal(again[names.COVERAGE], original[names.COVERAGE])
    np.testing.assert_array_equal(again[names.TRIANGLE], original[names.TRIANGLE])
    covered = original[names.COVERAGE]
    size = float(np.linalg.norm(np.subtract(*scene.bounds())))
    np.testing.assert_allclose(again[names.POSITION][covered], original[names.POSITION][covered], rtol=0, atol=8 * FLOAT32 * size)
    turned = np.abs(again[names.NORMAL][covered] - original[names.NORMAL][covered]).max(axis=1)
    assert (turned <= _normal_tolerance(scene)[original[names.TRIANGLE][covered]]).all()
    np.testing.assert_allclose(again[names.DEPTH][covered], original[names.DEPTH][covered], rtol=8 * FLOAT32)
    for before, after in zip(scene.lights, loaded.lights, strict=True):
        expected, got = _light_parameters(before), _light_parameters(after)
        assert got.keys() == expected.keys()
        for key, value in expected.items():
            if isinstance(value, str):
                assert got[key] == value, key
            else:
                np.testing.assert_allclose(got[key], value, rtol=FLOAT32, atol=FLOAT32, err_msg=key)
    for key in ("eye", "forward", "fov_y", "near", "far", "width", "height"):
        np.testing.assert_allclose(getattr(loaded.camera, key), getattr(scene.camera, key), rtol=FLOAT32, atol=FLOAT32, err_msg=key)
    assert [(m.name, len(m.faces), m.opacity) for m in loaded.meshes] == [(m.name, len(m.faces), m.opacity) for m in scene.meshes]
    assert loaded.effects == scene.effects and loaded.notes == ()


def test_the_glb_has_one_node_per_mesh_flat_normals_the_camera_and_punctual_lights(gl_ctx, tmp_path):
    scene, _, _ = _exported("many-lights", tmp_path / "export")
    raw = (tmp_path / "export" / "scene.glb").read_bytes()
    length = int.from_bytes(raw[12:16], "little")
    document = json.loads(raw[20 : 20 + length])
    meshes = [node for node in document["nodes"] if "mesh" in node]
    assert [node["name"] for node in meshes] == [document["meshes"][node["mesh"]]["name"] for node in meshes] == [m.name for m in scene.meshes]
    lens = document["cameras"][0]["perspective"]
    assert (lens["yfov"], lens["aspectRatio"], lens["znear"], lens["zfar"]) == (np.radians(scene.camera.fov_y), 80 / 60, scene.camera.near, scene.camera.far)
    camera_node = next(node for node in document["nodes"] if "camera" in node)
    world = np.array(camera_node["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(world, np.linalg.inv(scene.camera.view_matrix()), atol=1e-12)  # it looks down its -Z, +Y up
    kinds = [light["type"] for light in document["extensions"]["KHR_lights_punctual"]["lights"]]
    assert kinds == [light.kind for light in scene.lights]
    spot = next(light for light in document["extensions"]["KHR_lights_punctual"]["lights"] if light["type"] == "spot")
    assert spot["spot"]["outerConeAngle"] == pytest.approx(np.radians(scene.light(spot["name"]).fov) / 2)
    # Flat: each face's three vertices carry the face's own normal.
    box = load_gltf(tmp_path / "export" / "scene.glb").meshes[0]
    bin_start = 20 + length + 8
    primitive = document["meshes"][0]["primitives"][0]
    accessor = document["accessors"][primitive["attributes"]["NORMAL"]]
    view = document["bufferViews"][accessor["bufferView"]]
    normals = np.frombuffer(raw[bin_start + view["byteOffset"] : bin_start + view["byteOffset"] + view["byteLength"]], dtype="<f4").reshape(-1, 3)
    index_view = document["bufferViews"][document["accessors"][primitive["indices"]]["bufferView"]]
    faces = np.frombuffer(raw[bin_start + index_view["byteOffset"] : bin_start + index_view["byteOffset"] + index_view["byteLength"]], dtype="<u4").reshape(-1, 3)
    corners = box.vertices[box.faces]
    face_normals = normalize(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]))
    for corner in range(3):
        np.testing.assert_allclose(normals[faces[:, corner]], face_normals, atol=1e-6)


# Each light kind and the built-in technique whose fit camera.json holds.
FITS = {"pillars": "shadow_map", "spot-room": "shadow_map", "spheres-under-area-light": "pcf_soft", "point-room": "cube_map"}


@pytest.mark.parametrize("scene_name", list(FITS))
def test_camera_json_holds_the_frustum_the_technique_fits_and_it_holds_the_receivers(gl_ctx, tmp_path, scene_name):
    scene, gbuffer, camera = _exported(scene_name, tmp_path / "export")
    load_all()
    (light,) = scene.lights
    fit = ShadowMapFitPass(TECHNIQUES[FITS[scene_name]].with_options(), light)
    fitted, _ = run_pass(fit, Frame(scene), gbuffer)[fit.outputs[0]]
    written = camera["lights"][0]["shadow_map"]
    entries = written["faces"] if light.kind == "point" else [written]
    assert len(entries) == len(fitted)
    for entry, frustum in zip(entries, fitted):
        np.testing.assert_array_equal(entry["view"], frustum.view)
        np.testing.assert_array_equal(entry["projection"], frustum.projection)
        np.testing.assert_allclose(look_at(entry["eye"], entry["target"], entry["up"]), frustum.view, atol=1e-9)
        if "orthographic" in entry:
            np.testing.assert_allclose(orthographic(**entry["orthographic"]), frustum.projection, rtol=1e-12, atol=1e-12)
        else:
            lens = entry["perspective"]
            np.testing.assert_allclose(perspective(lens["fov_y_degrees"], lens["aspect"], lens["near"], lens["far"]), frustum.projection, rtol=1e-12, atol=1e-12)
    mask = receivers(light, gbuffer[names.POSITION], gbuffer[names.COVERAGE], gbuffer[names.NORMAL])
    points = np.c_[gbuffer[names.POSITION][mask].astype(np.float64), np.ones(mask.sum())]
    inside = np.zeros(len(points), dtype=bool)
    for entry in entries:
        clip = points @ (np.array(entry["projection"]) @ np.array(entry["view"])).T
        ndc = clip[:, :3] / clip[:, 3:]
        inside |= (clip[:, 3] > 0) & (np.abs(ndc) <= 1.0 + 1e-9).all(axis=1)
    assert mask.sum() > 100 and inside.all()


def test_a_rerun_leaves_no_temporary_or_staged_file_of_a_killed_export(gl_ctx, tmp_path):
    out = tmp_path / "export"
    scene, gbuffer, _ = _exported("sphere-over-plane", out, (32, 24))
    (out / ".scene.0123456789abcdef.tmp.ply").write_bytes(b"ply\n")  # what an atomic write killed in place leaves
    staged = tmp_path / ".export.new-deadbeef"  # what an export killed while staging leaves
    staged.mkdir()
    (staged / ".camera.0123456789abcdef.tmp.json").write_text("{")
    export_scene(scene, out, gbuffer)
    assert sorted(os.listdir(out)) == sorted([*FILES, MANIFEST])
    assert sorted(os.listdir(tmp_path)) == ["export"]  # and no lock: a run removes its own


def test_an_export_never_replaces_a_folder_holding_files_of_its_own(gl_ctx, tmp_path):
    scene = builtin_scene("sphere-over-plane").with_resolution(32, 24)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "engine_shadow.exr").write_bytes(b"mine")
    with pytest.raises(HybridError, match="holds engine_shadow.exr"):
        export_scene(scene, tmp_path / "mine", _gbuffer(scene))
    assert os.listdir(tmp_path / "mine") == ["engine_shadow.exr"] and os.listdir(tmp_path) == ["mine"]


@pytest.mark.gl
def test_hybrid_export_prints_the_files_it_wrote(tmp_path, gl_ctx):
    done = subprocess.run([str(HYBRID), "export", "spot-room", "--resolution", "32x24", "--out", "view"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == [f"view/{name}" for name in FILES]
