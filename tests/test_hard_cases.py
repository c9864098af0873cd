"""The hard-case scenes (hybrid.scene.hard_cases): every technique runs on each, nothing turns into NaN, and each case is as hard as it says."""

import math

import numpy as np
import pytest

from hybrid.core import names
from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene import hard_cases
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.scene_file import scene_from_dict

pytestmark = pytest.mark.gl

RESOLUTION = (64, 48)


def _analyse(scene, techniques=None):
    from dataclasses import replace

    if techniques is not None:
        scene = replace(scene, techniques=tuple(techniques))
    return analyze(scene, select_techniques(scene, techniques), settings=Settings(), repeats=0)


def _numbers(tree, path=""):
    """Every float in a JSON-like tree, with its path."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from _numbers(value, f"{path}.{key}")
    elif isinstance(tree, (list, tuple)):
        for i, value in enumerate(tree):
            yield from _numbers(value, f"{path}[{i}]")
    elif isinstance(tree, float):
        yield path, tree


def _receivers(analysis, scene, light):
    """The pixels ``light`` can reach, from the analysis' G-buffer (hybrid.truth.receivers)."""
    from hybrid.truth.receivers import receivers

    layers = analysis.layers
    return receivers(scene.light(light), layers[names.POSITION], layers[names.COVERAGE] > 0.5, layers[names.NORMAL])


def _may_be_infinite(layer):
    """The layers the design lets hold +inf where they are masked: depth off the geometry, d off the valid receivers."""
    leaf = layer.rsplit(".", 1)[-1]
    return leaf == "depth" or leaf == "d" or leaf.startswith("d_")


@pytest.mark.parametrize("name", list(hard_cases.HARD_CASES))
def test_every_technique_runs_on_each_hard_case_and_every_output_is_finite(gl_ctx, name):
    analysis = _analyse(builtin_scene(name).with_resolution(*RESOLUTION))
    for layer, values in analysis.layers.items():
        values = np.asarray(values)
        if np.issubdtype(values.dtype, np.floating):
            assert not np.isnan(values).any(), f"{layer} holds NaN"
            if not _may_be_infinite(layer):
                assert np.isfinite(values).all(), f"{layer} holds inf"
            assert not np.isneginf(values).any(), f"{layer} holds -inf"
    for path, value in _numbers(analysis.document):
        assert not math.isnan(value), f"{path} is NaN"
        if math.isinf(value):
            assert path.rsplit(".", 1)[-1].startswith("d_"), f"{path} is infinite (only a d statistic over no valid receiver may be)"
    for key, result in analysis.document["results"].items():
        share = result["metrics"].get("misclassified")
        assert share is None or share == "no receivers" or 0.0 <= share <= 1.0, (key, share)


def test_no_receivers_is_reported_as_such_not_as_a_perfect_score(gl_ctx):
    analysis = _analyse(builtin_scene("no-receivers").with_resolution(*RESOLUTION), {"shadow_map": {}, "shadow_volume": {}})
    shares = {key: r["metrics"]["misclassified"] for key, r in analysis.document["results"].items() if "misclassified" in r["metrics"]}
    assert shares and set(shares.values()) == {"no receivers"}, shares


def test_a_camera_inside_a_shadow_volume_inverts_z_pass_and_not_z_fail(gl_ctx):
    scene = builtin_scene("camera-in-shadow").with_resolution(*RESOLUTION)
    share = {mode: _analyse(scene, {"shadow_volume": {"mode": mode}}).document["results"]["shadow_volume:sun"]["metrics"]["misclassified"] for mode in ("zpass", "auto")}
    assert share["zpass"] > 0.3  # the hard case is hard
    assert share["auto"] == 0.0  # and the default counts from behind (Carmack's reverse)


def test_a_light_inside_a_closed_object_lights_nothing_outside_it(gl_ctx):
    scene = builtin_scene("light-inside-object").with_resolution(*RESOLUTION)
    analysis = _analyse(scene, {"shadow_volume": {}})
    receivers = _receivers(analysis, scene, "bulb")
    assert receivers.any()
    assert not analysis.layers[names.truth_visibility("bulb")][receivers].any()


def test_a_clamped_slope_bias_floods_a_grazing_light_with_acne_and_an_unclamped_one_does_not(gl_ctx):
    scene = builtin_scene("grazing-light").with_resolution(*RESOLUTION)
    share = {clamp: _analyse(scene, {"shadow_map": {"max_slope": clamp}}).document["results"]["shadow_map:sun"]["metrics"]["false_shadow"] for clamp in (10.0, 200.0)}
    assert share[10.0] > 0.1 > 0.03 > share[200.0]  # tan(alpha) is 115 at half a degree


def test_small_changes_of_a_grazing_light_change_the_truth_and_the_errors_a_little(gl_ctx):
    """Elevations 0.50 to 0.56 degrees in steps of 0.02: no jump in the lit share of receivers, nor in any technique's error."""
    lit, errors = [], []
    for elevation in (0.50, 0.52, 0.54, 0.56):
        spec = hard_cases.grazing_light()
        spec["light"][0]["direction"] = hard_cases.sun(elevation)
        scene = scene_from_dict(spec, source="test").with_resolution(*RESOLUTION)
        analysis = _analyse(scene, {"shadow_map": {}, "shadow_volume": {}})
        receivers = _receivers(analysis, scene, "sun")
        lit.append(analysis.layers[names.truth_visibility("sun")][receivers].mean())
        errors.append([analysis.document["results"][f"{t}:sun"]["metrics"]["misclassified"] for t in ("shadow_map", "shadow_volume")])
    assert np.abs(np.diff(lit)).max() <= 0.01, lit
    steps = np.abs(np.diff(np.array(errors), axis=0))
    assert steps[:, 0].max() <= 0.02 and steps[:, 1].max() <= 1e-3, errors
