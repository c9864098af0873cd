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

EXAMPLE = Path(__file__).parents[1] / "examples" / "gltf" / "courtyard.glb"
HYBRID = Path(sys.executable).parent / "hybrid"


def _glb(path, nodes=(), **document_keys):
    """A box on a ground slab as GLB, with extra ``nodes`` (appended to the scene) and top-level keys."""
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
