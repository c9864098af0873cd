"""Soft shadows of area lights: penumbrae against similar triangles, and techniques against the sampled truth."""

import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid.compare.penumbra import disk_ramp_share
from hybrid.core.errors import HybridError
from hybrid.report.penumbra_plot import penumbra_series
from hybrid.report.ranking import rank
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.scene_file import scene_from_dict

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from penumbra_width import widths  # noqa: E402


@pytest.fixture(scope="module")
def penumbrae(gl_ctx):
    return widths((320, 240), tolerance=0.02)


def _slope(values, predicted):
    return np.polyfit(predicted, values, 1)[0]


def test_the_truths_penumbra_is_the_similar_triangles_width_within_10_percent_at_every_height(penumbrae):
    measured, predicted = penumbrae
    ratios = np.array(measured["truth"]) / np.array(predicted)
    assert np.all(np.abs(ratios - 1.0) <= 0.10), ratios


def test_the_truths_penumbra_width_is_the_same_in_a_scene_scaled_by_1e_minus_4_or_1e4(gl_ctx):
    from dataclasses import replace

    from hybrid.core import names
    from hybrid.pipeline.analysis import Settings, analyze

    scene = replace(builtin_scene("spheres-under-area-light").with_resolution(160, 120), techniques=("truth",))

    def widths_at(scale):
        scaled = scene.transformed(scale=scale)
        return np.array(analyze(scaled, {}, settings=Settings(), repeats=0).document["results"][names.result_key("truth", "disk")]["metrics"]["penumbra_width"], float) / scale

    unscaled = widths_at(1.0)
    assert np.isfinite(unscaled).all()
    for scale in (1e-4, 1e4):  # fixed world-unit bands found no profile at either
        np.testing.assert_allclose(widths_at(scale), unscaled, rtol=1e-3)


def test_a_disk_lights_10_to_90_percent_ramp_is_0_687_of_its_full_penumbra():
    # The circular segment's area reaches 10% and 90% of the disk at depths 0.3130 and 1.6870 radii.
    assert disk_ramp_share() == pytest.approx((1.6870488 - 0.3129512) / 2.0, abs=1e-6)
    assert disk_ramp_share(0.0, 1.0) == pytest.approx(1.0)


def test_the_report_plots_every_producers_penumbra_against_the_prediction(tmp_path, run_techniques):
    from hybrid.report.write import write_report

    analysis = run_techniques("spheres-under-area-light", (96, 72), {"pcf_soft": {}, "pcss": {}})
    write_report(analysis, tmp_path, source="spheres-under-area-light", options={})
    series = penumbra_series(analysis.document["results"])
    assert set(series) == {"pcf_soft:disk", "pcss:disk", "truth:disk"}
    assert (tmp_path / "penumbra.png").is_file() and "Penumbra width" in (tmp_path / "index.html").read_text()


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


def test_on_spheres_under_area_light_every_overall_mae_resolves_ranks_the_techniques_and_is_its_regions_weighted(run_techniques):
    """The headline a user reads first: pcf_soft worst, then pcss, rt_soft best, each a number (not "unresolved")."""
    analysis = run_techniques("spheres-under-area-light", (96, 72), {"pcf_soft": {}, "pcss": {}, "rt_soft": {}})
    results = analysis.document["results"]
    mae = {}
    for name in ("pcf_soft", "pcss", "rt_soft"):
        metrics = results[f"{name}:disk"]["metrics"]
        assert isinstance(metrics["mae"], float), (name, metrics["mae"], metrics["mae_interval"])
        mae[name] = metrics["mae"]
        for end in (0, 1):
            weighted = sum(metrics[f"fraction_{r}"] * metrics[f"mae_{r}_interval"][end] for r in ("umbra", "penumbra", "lit"))
            assert metrics["mae_interval"][end] == pytest.approx(weighted, rel=1e-9)
    assert mae["pcf_soft"] > mae["pcss"] > mae["rt_soft"], mae
    (table,) = rank(analysis.document)  # the summary ranks by the penumbra's RMSE, and agrees
    assert [row.key for row in table.rows] == ["rt_soft:disk", "pcss:disk", "pcf_soft:disk"]
    assert {key: results[key]["role"] for key in ("gbuffer", "truth:disk", "pcss:disk")} == {"gbuffer": "scene", "truth:disk": "truth", "pcss:disk": "technique"}
    for what in ("stderr", "spread", "samples", "selection", "irradiance_stderr"):  # the truth's error bars reach report.exr
        assert f"truth:disk.{what}" in analysis.layers, what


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


@pytest.mark.parametrize(
    "probe, named",
    [
        ({"light": "sun", "blocker": [0, 1, 0]}, r"penumbra_probe\[0\]\.light: must name a disk area light"),
        ({"light": "nowhere", "blocker": [0, 1, 0]}, r"penumbra_probe\[0\]\.light"),
        ({"light": "disk", "blocker": [0, 4, 0]}, r"penumbra_probe\[0\]\.blocker: must lie between"),
        ({"light": "disk", "blocker": [0, 1, 0], "plane": 2.0}, r"penumbra_probe\[0\]\.blocker"),
        ({"light": "disk", "blocker": [0, float("nan"), 0]}, r"penumbra_probe\[0\]\.blocker"),
    ],
)
def test_a_bad_penumbra_probe_is_one_line_naming_the_key(probe, named):
    lights = [{"name": "disk", "type": "area", "shape": "disk", "radius": 0.5, "position": [0, 3, 0], "normal": [0, -1, 0]},
              {"name": "sun", "type": "directional", "direction": [0, -1, 0]}]  # fmt: skip
    data = {"camera": {"eye": [0, 2, 5], "target": [0, 0, 0]}, "mesh": [{"shape": "box"}], "light": lights, "penumbra_probe": [probe]}
    with pytest.raises(HybridError, match=named):
        scene_from_dict(data, source="test")


def test_the_builtin_sphere_scene_probes_each_of_its_spheres():
    scene = builtin_scene("spheres-under-area-light")
    assert [probe.blocker[1] for probe in scene.penumbra_probes] == [0.6, 1.2, 1.8]
