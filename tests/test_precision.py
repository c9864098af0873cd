"""Hard cases of scale: a scene far from the origin or far from unit size gives the same images and truth.

Positions are float32 on the GPU and in Embree, so a scene a million units
away would be rounded to 0.06 (hybrid works relative to the camera:
Scene.camera_relative), and the paper's ray-origin offset has an absolute
floor of 1/65536 that is a gap in a scene 1e-4 across (it scales with the
scene: reference.ray_offset.offset_scale).
"""

import numpy as np
import pytest

from hybrid.core import names
from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene.builtin import builtin_scene

pytestmark = pytest.mark.gl


def _run(scene):
    from dataclasses import replace

    scene = replace(scene, techniques=("shadow_map",))
    return analyze(scene, select_techniques(scene), settings=Settings(), repeats=0)


@pytest.fixture(scope="module")
def reference(gl_ctx):
    scene = builtin_scene("pillars").with_resolution(128, 96)
    return scene, _run(scene)


@pytest.mark.parametrize("change", [{"offset": (1e5,) * 3}, {"offset": (1e6, -1e6, 1e6)}, {"scale": 1e-5}, {"scale": 1e5}],
                         ids=["moved-1e5", "moved-1e6", "scaled-1e-5", "scaled-1e5"])  # fmt: skip
def test_moving_or_scaling_the_scene_keeps_coverage_primary_agreement_and_truth(reference, change):
    scene, before = reference
    after = _run(scene.transformed(**change))
    coverage = before.layers[names.COVERAGE] > 0.5
    assert np.array_equal(after.layers[names.COVERAGE] > 0.5, coverage)
    assert after.document["results"]["gbuffer"]["metrics"]["primary_agreement"] >= 0.999
    truth = names.truth_visibility("sun")
    agreement = np.mean(after.layers[truth][coverage] == before.layers[truth][coverage])
    assert agreement >= 0.999, agreement


def test_a_small_scene_scales_the_ray_offset_and_a_large_one_keeps_the_papers():
    from reference import TraceScene

    triangle = np.array([[0.0, 0, 0], [1, 0, 0], [0, 0, 1]])
    assert TraceScene(triangle * 10, [[0, 1, 2]]).offset_scale == 1.0
    assert TraceScene(triangle * 1e-4, [[0, 1, 2]]).offset_scale == 2.0**-16  # 1.4e-4 / 8 is nearest 2^-16
