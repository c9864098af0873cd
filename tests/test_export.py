"""hybrid export: another renderer gets hybrid's exact view, and the exported scene rebuilds the same G-buffer."""

import json

import numpy as np
import pytest

from hybrid.core import names
from hybrid.external.export import export_scene
from hybrid.pipeline.frame import Frame
from hybrid.core.graph import run_pass
from hybrid.raster.gbuffer import GBufferPass
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.scene_file import load_scene_file


def _gbuffer(scene):
    return run_pass(GBufferPass(), Frame(scene), {})


@pytest.mark.parametrize("scene_name", ["sphere-over-plane", "spot-room", "long-light-room"])
def test_the_exported_scene_rebuilds_the_g_buffer_bit_for_bit(gl_ctx, tmp_path, scene_name):
    scene = builtin_scene(scene_name).with_resolution(80, 60)
    original = _gbuffer(scene)
    export_scene(scene, tmp_path, original)
    rebuilt = _gbuffer(load_scene_file(tmp_path / "scene.toml"))
    for layer in (names.POSITION, names.NORMAL, names.DEPTH, names.COVERAGE, names.TRIANGLE):
        np.testing.assert_array_equal(rebuilt[layer], original[layer], err_msg=layer)


def test_camera_json_projects_each_g_buffer_point_to_its_own_pixel_centre(gl_ctx, tmp_path):
    """The documented conventions hold: clip = P V p, row 0 at the top, centres at +0.5."""
    scene = builtin_scene("sphere-over-plane").with_resolution(64, 48)
    gbuffer = _gbuffer(scene)
    export_scene(scene, tmp_path, gbuffer)
    camera = json.loads((tmp_path / "camera.json").read_text())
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
