"""glTF scenes (hybrid.scene.gltf): the file's camera and KHR_lights_punctual lights, node transforms, defaults with notes."""

import json
import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from hybrid.scene.gltf import load_gltf
from hybrid.scene.scene_file import SceneError
from hybrid.scene.source import load_scene

EXAMPLE = Path(__file__).parents[1] / "examples" / "gltf" / "courtyard.glb"
HYBRID = Path(sys.executable).parent / "hybrid"


def _glb(path, nodes=(), change=None, **document_keys):
    """A box on a ground slab as GLB, with extra ``nodes`` (appended to the scene) and top-level keys, then ``change(document)``."""
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box(extents=(4.0, 0.2, 4.0)), node_name="ground")
    scene.add_geometry(trimesh.creation.box(extents=(1.0, 1.0, 1.0)), node_name="box", transform=trimesh.transformations.translation_matrix([0, 1, 0]))
    glb = scene.export(file_type="glb")
    length, _ = struct.unpack_from("<II", glb, 12)
    document, binary = json.loads(glb[20 : 20 + length]), glb[20 + length :]
    first = len(document["nodes"])
    document["nodes"] += list(nodes)
    document["scenes"][0]["nodes"] += [first + i for i, node in enumerate(nodes) if not node.get("child")]
    for node in document["nodes"]:
        node.pop("child", None)
    document.update(document_keys)
    if change is not None:
        change(document)
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 20 + len(text) + len(binary)) + struct.pack("<II", len(text), 0x4E4F534A) + text + binary)
    return path


def test_the_example_brings_its_camera_and_spot_light_with_no_note():
    scene = load_gltf(EXAMPLE)
    camera = scene.camera
    np.testing.assert_allclose(camera.eye, [4.0, 4.0, 8.0], atol=1e-9)
    forward = np.subtract([0.0, 0.8, -0.5], camera.eye)
    np.testing.assert_allclose(camera.forward, forward / np.linalg.norm(forward), atol=1e-9)
    assert (camera.fov_y, camera.near, camera.far, camera.width, camera.height) == pytest.approx((45.0, 0.1, 60.0, 640, 480))
    (lamp,) = scene.lights
    assert lamp.kind == "spot" and lamp.name == "lamp" and lamp.fov == pytest.approx(math.degrees(1.4))
    np.testing.assert_allclose(lamp.position, [2.5, 5.0, 3.0], atol=1e-9)
    assert scene.notes == ()


def test_a_lights_node_transform_is_the_product_of_its_ancestors(tmp_path):
    turn = [0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)]  # 90 degrees about +y
    tilt = [-math.sin(math.pi / 8), 0.0, 0.0, math.cos(math.pi / 8)]  # -45 degrees about +x
    lights = {"KHR_lights_punctual": {"lights": [{"type": "directional"}, {"type": "point", "name": "bulb!"}]}}
    nodes = [
        {"rotation": turn, "translation": [1.0, 2.0, 0.0], "children": [3, 4]},
        {"child": True, "rotation": tilt, "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"child": True, "translation": [0.0, 0.0, 2.0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
    ]
    path = _glb(tmp_path / "lit.glb", nodes, extensions=lights)
    scene = load_gltf(path)
    sun, bulb = scene.lights
    # -Z tilted 45 degrees down about x, then turned 90 degrees about y: toward -x and down
    np.testing.assert_allclose(sun.direction, [-math.sqrt(0.5), -math.sqrt(0.5), 0.0], atol=1e-9)
    np.testing.assert_allclose(bulb.position, [1.0 + 2.0, 2.0, 0.0], atol=1e-9)  # +z turned to +x
    assert bulb.name == "bulb"


def test_without_camera_or_light_the_defaults_are_used_and_said(tmp_path):
    scene = load_gltf(_glb(tmp_path / "bare.glb"))
    assert [light.name for light in scene.lights] == ["sun"]
    assert any("no perspective camera" in note for note in scene.notes)
    assert any("no KHR_lights_punctual light" in note for note in scene.notes)
    lo, hi = scene.bounds()
    assert np.all(scene.camera.target == pytest.approx((lo + hi) / 2))


@pytest.mark.parametrize("content", [b"", b"glTF\x02\x00\x00\x00", b"not json at all"])
def test_an_unreadable_file_is_one_line_naming_it(tmp_path, content):
    path = tmp_path / "broken.glb"
    path.write_bytes(content)
    with pytest.raises(SceneError, match="broken.glb") as caught:
        load_gltf(path)
    assert "\n" not in str(caught.value)


def test_a_light_of_an_unknown_type_is_one_line(tmp_path):
    lights = {"KHR_lights_punctual": {"lights": [{"type": "laser"}]}}
    path = _glb(tmp_path / "laser.glb", [{"extensions": {"KHR_lights_punctual": {"light": 0}}}], extensions=lights)
    with pytest.raises(SceneError, match="laser"):
        load_gltf(path)


@pytest.mark.gl
def test_hybrid_analyze_runs_on_the_example_glb(tmp_path, gl_ctx):
    done = subprocess.run([str(HYBRID), "analyze", str(EXAMPLE), "--resolution", "160x120", "-t", "shadow_map", "--out", str(tmp_path / "r"), "-q"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert metrics["results"]["shadow_map:lamp"]["metrics"]["misclassified"] < 0.01


def test_each_node_with_a_mesh_is_a_scene_mesh_named_as_the_node_and_placed_by_it(tmp_path):
    scene = load_gltf(_glb(tmp_path / "two.glb"))
    ground, box = scene.meshes
    assert (ground.name, box.name) == ("ground", "box")
    np.testing.assert_allclose(box.vertices.mean(axis=0), [0.0, 1.0, 0.0], atol=1e-9)  # its node's translation
    assert len(box.faces) == 12 and box.faces.max() < len(box.vertices)


def test_a_mirroring_node_turns_the_winding_so_faces_still_face_out(tmp_path):
    def mirror(document):
        document["nodes"][0]["scale"] = [-1.0, 1.0, 1.0]

    box = load_gltf(_glb(tmp_path / "mirrored.glb", change=mirror)).meshes[0]
    corners = box.vertices[box.faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    outward = np.einsum("ij,ij->i", normals, corners.mean(axis=1) - box.vertices.mean(axis=0))
    assert (outward > 0).all()


def test_the_cameras_extras_give_the_resolution_and_resolution_overrides_them(tmp_path):
    cameras = [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 2.0, "znear": 0.1, "zfar": 50.0}, "extras": {"hybrid": {"resolution": [200, 100]}}}]
    path = _glb(tmp_path / "sized.glb", [{"camera": 0, "translation": [0.0, 1.0, 6.0]}], cameras=cameras)
    assert (load_gltf(path).camera.width, load_gltf(path).camera.height) == (200, 100)
    assert (load_scene(str(path), "64x32").camera.width, load_scene(str(path), "64x32").camera.height) == (64, 32)


def test_an_area_lights_extras_and_node_give_it_back_exactly(tmp_path):
    rect = {"type": "spot", "spot": {"outerConeAngle": math.pi / 2}, "extras": {"hybrid": {"type": "area", "shape": "rect", "size": [2.0, 0.5], "intensity": 3.0}}}
    lights = {"KHR_lights_punctual": {"lights": [rect]}}
    down = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 4.0, 0.0, 1.0]  # columns: x +x (the tangent), z +y (-z the normal), at (0.5, 4, 0)
    path = _glb(tmp_path / "panel.glb", [{"matrix": down, "extensions": {"KHR_lights_punctual": {"light": 0}}}], extensions=lights)
    (panel,) = load_gltf(path).lights
    assert (panel.kind, panel.shape, panel.size, panel.intensity) == ("area", "rect", (2.0, 0.5), 3.0)
    np.testing.assert_array_equal(panel.position, [0.5, 4.0, 0.0])
    np.testing.assert_array_equal(panel.normal, [0.0, -1.0, 0.0])
    np.testing.assert_array_equal(panel.tangent, [1.0, 0.0, 0.0])


def _set(path, value):
    """A change to the document that sets the key at ``path`` (a tuple of keys and indices) to ``value``."""

    def change(document):
        target = document
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change


BROKEN = {
    "a scene root past the nodes": (_set(("scenes", 0, "nodes"), [0, 9]), "node 9 is out of range"),
    "a child past the nodes": (_set(("nodes", 0, "children"), [7]), "node 0: node 7 is out of range"),
    "a mesh past the meshes": (_set(("nodes", 1, "mesh"), 5), "mesh 5 is out of range"),
    "a position accessor past the accessors": (_set(("meshes", 0, "primitives", 0, "attributes", "POSITION"), 40), "accessor 40 is out of range"),
    "an indices accessor past the accessors": (_set(("meshes", 0, "primitives", 0, "indices"), 40), "accessor 40 is out of range"),
    "a buffer view past the views": (_set(("accessors", 1, "bufferView"), 30), "bufferView 30 is out of range"),
    "an accessor past its buffer view": (_set(("accessors", 1, "count"), 999), "lie outside its bufferView"),
    "a vertex index past the vertices": (_set(("accessors", 1, "count"), 4), "index 7 is out of range (it has 4 vertices)"),
    "a matrix with infinity": (_set(("nodes", 0, "translation"), [float("inf"), 0.0, 0.0]), "node 0: its translation must be 3 finite numbers"),
    "a singular matrix": (_set(("nodes", 0, "scale"), [1.0, 0.0, 1.0]), "node 0: its world matrix is singular"),
    "a matrix that is not affine": (_set(("nodes", 1, "matrix"), [1.0] * 16), "node 1: its matrix is not an affine transform"),
    "a camera past the cameras": (_set(("nodes", 1, "camera"), 2), "camera 2 is out of range"),
    "sparse geometry": (_set(("accessors", 1, "sparse"), {"count": 1}), "sparse accessors are not read"),
    "compressed geometry": (_set(("extensionsUsed",), ["KHR_draco_mesh_compression"]), "KHR_draco_mesh_compression"),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_a_broken_index_or_matrix_is_one_line_naming_the_file_and_the_fault(tmp_path, case):
    change, words = BROKEN[case]
    with pytest.raises(SceneError) as caught:
        load_gltf(_glb(tmp_path / "broken.glb", change=change))
    message = str(caught.value)
    assert "\n" not in message and message.startswith(str(tmp_path / "broken.glb")) and words in message, message
