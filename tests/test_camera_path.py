"""Temporal stability along a camera path (hybrid.techniques.shadow_maps.camera_path, hybrid.scene.model.CameraPath) and stable cascades."""

import numpy as np
import pytest

from hybrid.raster.light_space import directional_view, fit_directional_stable, frustum_slice_corners
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.model import CameraPath
from hybrid.scene.scene_file import SceneError, scene_from_dict


def test_a_path_starts_and_ends_at_its_keyframes_and_moves_linearly_between():
    camera = builtin_scene("pillars").camera
    path = CameraPath(((np.zeros(3), np.array([0.0, 0, -1])), (np.array([3.0, 0, 0]), np.array([3.0, 0, -1]))), 4)
    eyes = np.array([c.eye for c in path.cameras(camera)])
    np.testing.assert_allclose(eyes[:, 0], [0.0, 1.0, 2.0, 3.0])
    assert all(c.width == camera.width and c.fov_y == camera.fov_y for c in path.cameras(camera))


def test_a_stable_fit_keeps_its_size_and_moves_in_whole_texels_as_the_camera_moves():
    scene = builtin_scene("long-field")
    camera, direction, bounds, size = scene.camera, scene.lights[0].direction, scene.bounds(), 1024
    view = directional_view(direction, bounds)
    path = CameraPath(((camera.eye, camera.target), (camera.eye + [0.37, 0.0, -1.3], camera.target + [2.9, 0.0, -1.3])), 9)
    widths, offsets = [], []
    for moved in path.cameras(camera):
        frustum = fit_directional_stable(direction, frustum_slice_corners(moved, 2.0, 20.0), bounds, size)
        np.testing.assert_allclose(frustum.view, view)  # the light's view does not follow the camera
        left, right = -(frustum.projection[0, 3] + 1) / frustum.projection[0, 0], (1 - frustum.projection[0, 3]) / frustum.projection[0, 0]
        widths.append(right - left)
        offsets.append((left + right) / 2)
    texel = widths[0] / size
    np.testing.assert_allclose(widths, widths[0], rtol=1e-9)  # a bounding sphere's square: the same size from every pose
    steps = np.diff(offsets) / texel
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)  # whole texels
    assert np.abs(steps).max() >= 1  # it did move


def test_a_scene_file_takes_a_camera_path_and_refuses_one_keyframe():
    spec = {"camera": {"eye": [0, 2, 6], "target": [0, 0, 0]}, "mesh": [{"shape": "box"}], "light": [{"name": "sun", "type": "directional", "direction": [0, -1, 0]}]}
    path = {"frames": 5, "keyframes": [{"eye": [0, 2, 6], "target": [0, 0, 0]}, {"eye": [1, 2, 6], "target": [1, 0, 0]}]}
    scene = scene_from_dict({**spec, "camera_path": path}, source="s.toml")
    assert scene.camera_path.frames == 5 and len(scene.camera_path.cameras(scene.camera)) == 5
    with pytest.raises(SceneError, match=r"s.toml: camera_path.keyframes"):
        scene_from_dict({**spec, "camera_path": {"frames": 5, "keyframes": path["keyframes"][:1]}}, source="s.toml")


def test_a_far_scene_moves_its_path_with_its_camera():
    scene = builtin_scene("long-field-walk")
    far = scene.transformed(offset=(1e6, 0.0, 0.0))
    assert np.abs(far.camera_path.keyframes[0][0] - far.camera.eye).max() < 1e-6  # camera-relative, both


@pytest.mark.gl
def test_stable_cascades_flicker_at_least_five_times_less_along_the_path(run_scene):
    flicker = {}
    for stable in (False, True):
        metrics = run_scene("long-field-walk", (160, 90), pssm={"stabilize": stable}).document["results"]["pssm:sun"]["metrics"]
        flicker[stable] = metrics["flicker_total"]
        assert 0.0 <= metrics["path_misclassified_mean"] < 0.2
    assert flicker[False] > 0.02  # a fit that follows the camera shimmers
    assert flicker[True] <= flicker[False] / 5, flicker


@pytest.mark.gl
def test_a_stable_uniform_map_flickers_at_least_five_times_less_along_the_path(run_scene):
    flicker = {}
    for stable in (False, True):
        metrics = run_scene("long-field-walk", (160, 90), shadow_map={"stabilize": stable}).document["results"]["shadow_map:sun"]["metrics"]
        flicker[stable] = metrics["flicker_total"]
        assert 0.0 <= metrics["path_misclassified_mean"] < 0.2
    assert flicker[False] > 0.02
    assert flicker[True] <= flicker[False] / 5, flicker
