"""Preflight: refuse, before any work, runs that cannot fit in memory or whose camera is inside a closed mesh."""

import numpy as np
import pytest

from hybrid.scene.builtin import builtin_scene
from hybrid.core.errors import HybridError
from hybrid.scene.preflight import BYTES_PER_PIXEL, BYTES_PER_TEXEL, available_memory, check_camera_outside, check_memory
from hybrid.scene.scene_file import scene_from_dict

GiB = 2**30


def scene_with_eye(eye, *, box_size=(4.0, 4.0, 4.0)):
    return scene_from_dict(
        {
            "name": "crate-scene",
            "camera": {"eye": list(eye), "target": [0, 0, -1] if list(eye) == [0, 0, 0] else [0, 0, 0], "resolution": [64, 48]},
            "mesh": [{"name": "crate", "shape": "box", "size": list(box_size)}],
            "light": [{"name": "sun", "type": "directional", "direction": [0, -1, 0]}],
        },
        source="crate.toml",
    )


def test_check_memory_refuses_a_run_larger_than_the_available_memory():
    scene = builtin_scene("pillars").with_resolution(640, 480)
    need = 640 * 480 * BYTES_PER_PIXEL + 2048**2 * BYTES_PER_TEXEL
    with pytest.raises(HybridError, match=r"640x480.*GiB.*smaller resolution") as caught:
        check_memory(scene, [2048], available=need - 1)
    assert caught.value.fields == ("resolution", "shadow_map_size")  # the CLI names its options for these


def test_check_memory_accepts_a_run_that_fits():
    scene = builtin_scene("pillars").with_resolution(640, 480)
    need = 640 * 480 * BYTES_PER_PIXEL + 2048**2 * BYTES_PER_TEXEL
    check_memory(scene, [2048], available=need)
    check_memory(scene, [2048], available=64 * GiB)


def test_check_memory_counts_the_shadow_maps():
    scene = builtin_scene("pillars").with_resolution(64, 48)
    available = 64 * 48 * BYTES_PER_PIXEL + 1024**2 * BYTES_PER_TEXEL
    check_memory(scene, [1024], available=available)
    with pytest.raises(HybridError, match=r"with shadow maps 1024x1024, 1024x1024.*shadow-map size"):
        check_memory(scene, [1024, 1024], available=available)


def test_check_memory_error_is_one_line_naming_the_source():
    scene = builtin_scene("pillars").with_resolution(64, 48)
    with pytest.raises(HybridError) as caught:
        check_memory(scene, [256], available=1, source="my.toml")
    assert str(caught.value).startswith("my.toml: ") and "\n" not in str(caught.value)


def test_available_memory_is_a_positive_byte_count():
    have = available_memory()
    assert isinstance(have, int) and have > 0


def test_check_camera_outside_refuses_an_eye_inside_a_closed_box():
    with pytest.raises(HybridError, match=r"crate\.toml: camera\.eye \(0, 0, 0\) is inside the closed mesh 'crate'"):
        check_camera_outside(scene_with_eye([0, 0, 0]), source="crate.toml")


def test_check_camera_outside_accepts_an_eye_outside_the_box():
    check_camera_outside(scene_with_eye([0, 1, 10]))
    check_camera_outside(scene_with_eye([0, 1, 2.5]))  # inside the box's x/z range, outside its faces


def test_check_camera_outside_accepts_every_builtin_camera():
    for name in ("pillars", "sphere-over-plane", "spot-room"):
        check_camera_outside(builtin_scene(name))


def test_check_camera_outside_ignores_an_open_mesh_around_the_eye():
    scene = scene_with_eye([0, 0, 0])
    crate = scene.meshes[0]
    open_crate = type(crate)(crate.name, crate.vertices, crate.faces[:-2])  # one side missing
    check_camera_outside(type(scene)(scene.name, (open_crate,), scene.camera, scene.lights))
    assert np.all(np.abs(scene.camera.eye) < 2.0)


def test_a_scene_built_in_code_is_refused_where_its_camera_looks_nowhere_as_a_files_is():
    from dataclasses import replace

    from hybrid import api

    scene = scene_with_eye([0, 2, 5])
    with pytest.raises(HybridError, match=r"camera: the eye equals the target"):
        api.load_scene(replace(scene, camera=replace(scene.camera, target=scene.camera.eye.copy())))
    with pytest.raises(HybridError, match=r"camera: the up vector is parallel"):
        api.load_scene(replace(scene, camera=replace(scene.camera, up=scene.camera.target - scene.camera.eye)))


def test_coordinates_past_float32s_reach_are_refused_and_those_within_kept():
    from hybrid.scene.preflight import MAX_COORDINATE, check_coordinates

    check_coordinates([[MAX_COORDINATE, -MAX_COORDINATE, 0.0]], "mesh 'm'")
    with pytest.raises(HybridError, match=r"mesh 'm': a coordinate of 1e\+13 is past 1e\+12"):
        check_coordinates([[0.0, 1e13, 0.0]], "mesh 'm'")
    with pytest.raises(HybridError, match=r"NaN or infinite"):
        check_coordinates([[0.0, np.inf, 0.0]], "mesh 'm'")
