"""Truth passes: the G-buffer agrees with Embree's primary hits; shadow truth at the G-buffer points."""

import numpy as np
import pytest
from conftest import point_lit_scenes


pytestmark = pytest.mark.gl


@pytest.mark.parametrize("scene_name", point_lit_scenes())
def test_gbuffer_agrees_with_embree_primary_hits_on_995_permille(run_scene, scene_name):
    analysis = run_scene(scene_name, (200, 150), shadow_volume={})  # the one technique every point-like light has
    agreement = analysis.document["results"]["gbuffer"]["metrics"]["primary_agreement"]
    assert agreement >= 0.995, agreement


def test_truth_visibility_is_binary_and_zero_off_receivers(run_scene):
    layers = run_scene("pillars", (120, 90), shadow_map={"size": 256}).layers
    truth = layers["truth:sun.visibility"]
    assert set(np.unique(truth)) <= {0.0, 1.0}
    assert np.all(truth[layers["gbuffer.coverage"] < 0.5] == 0)
    covered = layers["gbuffer.coverage"] > 0.5
    assert 0.05 < truth[covered].mean() < 0.95  # the scene has both light and shadow


def test_spot_truth_is_zero_outside_the_cone(run_scene):
    from hybrid.scene.builtin import builtin_scene

    light = builtin_scene("spot-room").lights[0]
    layers = run_scene("spot-room", (120, 90), shadow_map={"size": 256}).layers
    covered = layers["gbuffer.coverage"] > 0.5
    outside = np.zeros_like(covered)
    outside[covered] = ~light.illuminates(layers["gbuffer.position"][covered].astype(np.float64))
    assert outside.any() and np.all(layers["truth:spot.visibility"][outside] == 0)


@pytest.mark.parametrize("scene_name", ["spheres-under-area-light", "long-light-room"])
def test_gbuffer_agrees_with_embree_on_the_area_light_scenes_too(run_techniques, scene_name):
    analysis = run_techniques(scene_name, (200, 150), {"pcss": {"size": 512}})
    assert analysis.document["results"]["gbuffer"]["metrics"]["primary_agreement"] >= 0.995
