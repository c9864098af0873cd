"""Regression baseline: the restructuring into producers and comparisons changed no figure.

``tests/data/metrics_before_restructure.json`` was recorded by the code
before techniques and comparisons were split (commit 397a067), on every
built-in scene at 96x72 with every technique that supports its lights, seed
0, AO truth at tolerance 0.03 / 256 samples; timing fields and rays_per_s
are left out. The same run today must give the same metrics and options, for every result
whose truth is unchanged since: the hard-shadow results (and the G-buffer
check), but for the split of edge aliasing and bias error by bias
displacement (issue 28), whose sum is held instead. The AO truth's estimator was replaced on purpose afterwards (16
independent replicates, counts from a discarded pilot: issue 10), so AO
results no longer match that recording; closed forms hold them instead
(tests/test_ambient_occlusion_truth.py).
"""

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest

from hybrid.core.names import AO_TRUTH
from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene.builtin import builtin_scene
from hybrid.techniques import registered
from hybrid.truth.ambient_occlusion import TruthSampling

BASELINE = json.loads((Path(__file__).parent / "data" / "metrics_before_restructure.json").read_text())
SETTINGS = Settings(ao_truth=TruthSampling(tolerance=0.03, max_samples=256))
# The techniques there were when the baseline was recorded (later ones have no recorded figures).
RECORDED = {"shadow_map", "pssm", "lispsm", "shadow_volume", "ssao", "hbao", "gtao"}
# Metrics added since the recording (the G-buffer check's exclusions: issue 10; errors at a map's edge: issue 15;
# bias displacement and the soft judgement: issue 28).
ADDED = {"misclassified_pixels", "caster_seam_pixels", "occluder_rays", "excluded_primary_disagreement", "light_bleeding", "near_map_edge", "misclassified_near_map_edge", "misclassified_away_from_map_edge",
         "bias_displacement", "normal_bias_offset", "depth_bias_offset", "displaced_rays", "partial_darkening", "partial_light", "fractional"}
# Options added since the recording (the moment maps' parameters and stable cascades: issue 15), which the recorded runs did not have.
ADDED_OPTIONS = {"displacement_gain", "tolerance", "ladder_footprints", "families", "seam_step", "evsm_positive", "evsm_negative", "min_variance", "moment_bias", "stabilize"}
# Options renamed since the baseline was recorded (one name per meaning).
RENAMED = {"kernel": {"shadow_map": "filter_width", "pssm": "filter_width", "lispsm": "filter_width", "ssao": "kernel_shape"}}


# Classes split since the recording (issue 28): errors a bias's displacement explains left edge aliasing and bias error
# for bias_displacement; the three together are what the two were. Where none is displaced, all stay as they were.
SPLIT = {"edge_aliasing", "bias_error"}
OF_THE_SPLIT = SPLIT | {"edge_aliasing_where_d_above_1"}  # d's share of the edge-aliasing class


def _split_sum(metrics):
    return sum(metrics.get(name, 0.0) for name in (*SPLIT, "bias_displacement"))


def _renamed(key, options):
    technique = key.split(":")[0].split(".")[0]
    return {RENAMED.get(name, {}).get(technique, name): value for name, value in options.items()}


def _uses_ao_truth(key):
    """AO techniques and AO truths: their numbers come from the AO truth."""
    return key.startswith(AO_TRUTH) or key in {"ssao", "hbao", "gtao"}


def _same(now, before, name):
    """Equal; numbers to 1e-12 relative (the computation is the same, only its wiring moved).

    A relative error ``|x - 1|`` (``*_rel_error_*``) is compared to 1e-12
    absolute instead: it carries the rounding of the ratio x (about 1e-16)
    as an absolute error, so the texel size summed in another order (d's
    scene-only part hoisted out of the sweep) moves a value of 1e-5 by 3e-11
    of itself.
    """
    if isinstance(before, float) and isinstance(now, (int, float)):
        tolerance = {"rel": 0, "abs": 1e-12} if "_rel_error_" in name else {"rel": 1e-12, "abs": 0}
        return now == pytest.approx(before, **tolerance) or (math.isinf(before) and now == before)
    return now == before


@pytest.mark.parametrize("scene_name", list(BASELINE))  # the scenes that existed then
def test_every_metric_of_every_builtin_scene_is_unchanged(gl_ctx, scene_name):
    scene = builtin_scene(scene_name).with_resolution(96, 72)
    every = tuple(cls.name for cls in registered() if cls.name in RECORDED and any(cls.supports(light) for light in scene.lights))
    scene = replace(scene, techniques=every)
    results = analyze(scene, select_techniques(scene), settings=SETTINGS, repeats=0).document["results"]
    expected = {key: entry for key, entry in BASELINE[scene_name].items() if not _uses_ao_truth(key)}
    assert sorted(key for key in results if not _uses_ao_truth(key)) == sorted(expected)
    for key, entry in expected.items():
        metrics = {k: v for k, v in results[key]["metrics"].items() if k != "rays_per_s"}
        assert set(entry["metrics"]) <= set(metrics) and set(metrics) - set(entry["metrics"]) <= ADDED, key
        for name, value in entry["metrics"].items():
            if name not in OF_THE_SPLIT or not metrics.get("bias_displacement"):
                assert _same(metrics[name], value, name), f"{key}: {name} was {value}, now {metrics[name]}"
        if "bias_displacement" in metrics:
            assert _split_sum(metrics) == pytest.approx(_split_sum(entry["metrics"]), rel=1e-12), key
        options = {name: value for name, value in results[key]["options"].items() if name not in ADDED_OPTIONS}
        assert options == _renamed(key, entry["options"]), key
