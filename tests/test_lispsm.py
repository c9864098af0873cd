"""Light-space perspective shadow maps: the warp lowers d where a uniform map undersamples."""

import numpy as np
import pytest

from hybrid.scene.builtin import builtin_scene
from hybrid.techniques.shadow_maps.perspective_warp import MIN_SIN_GAMMA, fit_lispsm

pytestmark = pytest.mark.gl


def test_lispsm_lowers_the_95th_percentile_of_d_on_long_field(run_techniques):
    analysis = run_techniques("long-field", (320, 180), {"shadow_map": {"size": 2048}, "lispsm": {"size": 2048}})
    results = analysis.document["results"]
    uniform, warped = results["shadow_map:sun"]["metrics"], results["lispsm:sun"]["metrics"]
    # the warped map's texel size varies over the map: judge it by the measured d
    assert warped["d_measured_p95"] < 0.5 * uniform["d_measured_p95"], (warped, uniform)
    assert warped["edge_aliasing"] < uniform["edge_aliasing"]


def test_lispsm_measured_d_agrees_with_its_local_texel_size(run_techniques):
    layers = run_techniques("long-field", (240, 135), {"lispsm": {"size": 1024}}).layers
    valid = (layers["lispsm:sun.d_valid"] > 0.5) & np.isfinite(layers["lispsm:sun.d_measured"])
    relative = np.abs(layers["lispsm:sun.d_measured"][valid] / layers["lispsm:sun.d"][valid] - 1)
    assert np.percentile(relative, 99) < 0.05, np.percentile(relative, 99)


def test_warped_map_keeps_every_receiver_inside(gl_ctx):
    scene = builtin_scene("long-field")
    rng = np.random.default_rng(1)
    receivers = np.column_stack([rng.uniform(-200, 200, 2000), np.zeros(2000), -rng.uniform(2, 450, 2000)])
    frustum = fit_lispsm(scene.lights[0].direction, scene.camera, receivers, scene.bounds(), 512)
    uv = frustum.texel_coordinates(receivers)
    assert np.all((uv >= 0) & (uv <= 512))


def test_light_along_the_view_falls_back_to_the_uniform_map():
    scene = builtin_scene("long-field")
    receivers = np.array([[0.0, 0, -5], [3.0, 0, -100]])
    along_view = scene.camera.forward + np.array([0.0, 0.0, 0.0])
    frustum = fit_lispsm(along_view, scene.camera, receivers, scene.bounds(), 256)
    assert np.allclose(frustum.projection[3], [0, 0, 0, 1])  # orthographic: no warp
    assert MIN_SIN_GAMMA > 0
