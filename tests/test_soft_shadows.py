"""Soft shadows of area lights: penumbrae against similar triangles, and techniques against the sampled truth."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hybrid.errors import HybridError
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.scene_file import scene_from_dict

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from penumbra_width import widths  # noqa: E402


@pytest.fixture(scope="module")
def penumbrae(gl_ctx):
    return widths((320, 240), tolerance=0.02)


def _slope(values, predicted):
    return np.polyfit(predicted, values, 1)[0]


def test_the_truths_penumbra_grows_with_blocker_height_as_similar_triangles_predict(penumbrae):
    measured, predicted = penumbrae
    ratios = np.array(measured["truth"]) / np.array(predicted)
    assert ratios.max() / ratios.min() <= 1.10, ratios  # one share of the full width at every height


def test_pcss_follows_the_truths_penumbra_and_a_fixed_pcf_kernel_does_not(penumbrae):
    measured, predicted = penumbrae
    truth = _slope(measured["truth"], predicted)
    assert _slope(measured["pcss"], predicted) == pytest.approx(truth, rel=0.25)
    assert abs(_slope(measured["pcf_soft"], predicted)) < 0.25 * truth


def test_ray_traced_soft_shadows_approach_the_truth_as_the_ray_budget_grows(run_techniques):
    errors = []
    for rays in (1, 4, 16, 64):
        analysis = run_techniques("spheres-under-area-light", (96, 72), {"rt_soft": {"rays": rays}})
        metrics = analysis.document["results"]["rt_soft:disk"]["metrics"]
        errors.append(metrics["rmse_penumbra"])
        assert metrics["rmse_penumbra_interval"][0] <= metrics["rmse_penumbra"] <= metrics["rmse_penumbra_interval"][1]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors


def test_flip_of_the_shaded_penumbra_ranks_ray_tracing_above_pcss_above_a_fixed_pcf_kernel(run_techniques):
    results = run_techniques("spheres-under-area-light", (160, 120), {"pcf_soft": {}, "pcss": {}, "rt_soft": {"rays": 64}}).document["results"]
    flip = [results[f"{name}:disk"]["metrics"]["flip_penumbra"] for name in ("rt_soft", "pcss", "pcf_soft")]
    assert flip[0] < flip[1] < flip[2], flip


def test_every_soft_shadow_technique_is_compared_per_region_with_intervals(run_techniques):
    results = run_techniques("long-light-room", (64, 48), {"pcf_soft": {}, "pcss": {}, "rt_soft": {}}).document["results"]
    for key in ("pcf_soft:panel", "pcss:panel", "rt_soft:panel"):
        metrics = results[key]["metrics"]
        for region in ("", "_umbra", "_penumbra", "_lit"):
            assert f"mae{region}" in metrics and f"rmse{region}_interval" in metrics
        assert 0.0 <= metrics["ssim"] <= 1.0
        assert all(0.0 <= metrics[f"flip{region}"] <= 1.0 for region in ("", "_umbra", "_penumbra", "_lit", "_visibility"))
    assert "irradiance" not in results  # the truth's irradiance is a layer, not a result
    assert results["truth:panel"]["metrics"]["rays"] > 0


@pytest.mark.parametrize(
    "light, named",
    [
        ({"shape": "rect", "size": [0.0, 1.0], "position": [0, 3, 0], "normal": [0, -1, 0]}, "size"),
        ({"shape": "disk", "position": [0, 3, 0], "normal": [0, -1, 0]}, "radius"),
        ({"shape": "disk", "radius": 0.5, "position": [0, 3, 0]}, "normal"),
        ({"shape": "rect", "size": [1, 1], "position": [0, 3, 0], "normal": [0, -1, 0], "tangent": [0, 1, 0]}, "tangent"),
    ],
)
def test_a_bad_area_light_is_one_line_naming_the_key(light, named):
    data = {"camera": {"eye": [0, 2, 5], "target": [0, 0, 0]}, "mesh": [{"shape": "box"}], "light": [{"name": "a", "type": "area", **light}]}
    with pytest.raises(HybridError, match=rf"light\[0\]\.{named}"):
        scene_from_dict(data, source="test")


def test_an_area_light_scene_calls_for_soft_shadows_only():
    assert builtin_scene("spheres-under-area-light").effects == ("soft_shadows",)
    data = {"camera": {"eye": [0, 2, 5], "target": [0, 0, 0]}, "mesh": [{"shape": "box"}],
            "light": [{"name": "a", "type": "area", "shape": "sphere", "radius": 0.2, "position": [0, 3, 0]}]}  # fmt: skip
    assert scene_from_dict(data, source="test").effects == ("soft_shadows",)
