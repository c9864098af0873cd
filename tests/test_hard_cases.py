"""The hard-case scenes (hybrid.scene.hard_cases): every technique runs on each, nothing turns into NaN, and each case is as hard as it says."""

import dataclasses
import math

import numpy as np
import pytest

from hybrid.core import metrics, names
from hybrid.core.results import DEFAULT_AO_RADIUS
from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene import hard_cases
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.scene_file import scene_from_dict
from hybrid.techniques import TECHNIQUES, registered
from hybrid.techniques.screen_space_ao.family import AOTechnique
from hybrid.truth.ambient_occlusion import TruthSampling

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


# -- scale and place ---------------------------------------------------------------

#: The hard cases of scale and place (issue 29): each scene scaled about the origin by 1e-4 and 1e4, its
#: AO radius with it, and moved by 1e6 (made camera-relative), against the untransformed scene; with the scale its lengths take.
#: translucent-panes is there for the deep shadow map's layers, which the other scenes' opaque casters leave empty.
TRANSFORMS = {"scaled-1e-4": ({"scale": 1e-4}, 1e-4), "scaled-1e4": ({"scale": 1e4}, 1e4), "moved-1e6": ({"offset": (1e6, -1e6, 1e6)}, 1.0)}
SCALED_SCENES = ("pillars", "spheres-under-area-light", "corner-room", "translucent-panes")
#: How near a transformed figure must be to the untransformed one (the issue's bound).
SAME_FIGURE = 1e-3
#: Small, and none of them a length, so the property is the same: a grid of 96 cells cost 5-18 s of libigl a scene.
SCALED_RESOLUTION, SCALED_GRID, SCALED_TRUTH = (64, 48), 24, TruthSampling(samples=64)
#: Statements about the truth's noise, not figures of a technique: the more-samples advice (a ratio of the noise to an
#: error near 0) and the share of pixels whose error is within the noise. Where all of a pixel's rays agree its error bar
#: is the Laplace one, and one ray that float32 rounding of the moved geometry makes graze flips it (hbao on
#: translucent-panes moved by 1e6: one pixel of 793, 0.91345 -> 0.91218).
TRUTH_NOISE = (metrics.MORE_SAMPLES, "unresolved_fraction")
#: The units of counts and costs, which a one-pixel flip or a tie moves by a whole unit: the shares they make are held instead.
COUNTS = {metrics.PIXELS, metrics.RAYS, metrics.PER_PIXEL, metrics.MESHES, "meshes", "edges", "triangles", "frames", "cells per axis", "bytes", "rays per second"}


def _applicable(scene):
    """Every technique that supports one of the scene's lights (AO supports every scene), whatever the scene's effects."""
    return tuple(cls.name for cls in registered() if any(cls.supports(light) for light in scene.lights))


def _analyse_at_scale(scene, scale):
    """Every applicable technique on ``scene`` with its length option, the AO radius, ``scale`` times the default; and {truth subject: the untransformed run's}."""
    options = {}
    for name in _applicable(scene):
        fields = {f.name for f in dataclasses.fields(TECHNIQUES[name].Options)}
        options[name] = {**({"radius": DEFAULT_AO_RADIUS * scale} if "radius" in fields else {}), **({"grid": SCALED_GRID} if "grid" in fields else {})}
    scene = dataclasses.replace(scene, techniques=tuple(options))
    techniques = select_techniques(scene, options)
    # An AO truth's subject names its radius (truth.ao.cosine-r0.0001): the same truth as truth.ao.cosine unscaled.
    definitions = [d for t in techniques.values() if isinstance(t, AOTechnique) for d in (t.definition(), t.definition().classic())]
    subjects = {d.truth: dataclasses.replace(d, radius=d.radius / scale).truth for d in definitions}
    return analyze(scene, techniques, settings=Settings(ao_truth=SCALED_TRUTH), repeats=0), subjects


def _figures(scene, scale):
    """{(result, metric, index): value} of every metric but counts and what the truth's noise decides (:data:`TRUTH_NOISE`), lengths in the untransformed scene's units."""
    analysis, subjects = _analyse_at_scale(scene, scale)
    out = {}
    for key, result in analysis.document["results"].items():
        for name, value in result.get("metrics", {}).items():
            metric = metrics.find(name)
            if metric is None or metric.unit in COUNTS or name.endswith(TRUTH_NOISE):
                continue
            name = next((base + name[len(s) :] for s, base in subjects.items() if name.startswith(s + ".")), name)
            for i, v in enumerate(value if isinstance(value, list) else [value]):
                number = isinstance(v, float | int) and not isinstance(v, bool)
                out[key, name, i] = v / scale if number and metric.unit == metrics.WORLD else v
    return out


def _is_mae_low_end(figure):
    """The low end of a technique's MAE interval: it stepped where a value moved off exactly 0 or 1 (the test below)."""
    _, name, index = figure
    return index == 0 and name.endswith(metrics.INTERVAL) and metrics.find(name).root == "mae"


@pytest.fixture(scope="module")
def scaled_figures(gl_ctx):
    """``figures(name, change)``: each scene's figures untransformed (change None) or under one of TRANSFORMS, each computed once."""
    cache = {}

    def figures(name, change=None):
        if (name, change) not in cache:
            transform, scale = TRANSFORMS[change] if change else ({}, 1.0)
            cache[name, change] = _figures(builtin_scene(name).with_resolution(*SCALED_RESOLUTION).transformed(**transform), scale)
        return cache[name, change]

    return figures


def _differences(before, after):
    """{figure: (before, after)} of the figures that differ: numbers by more than SAME_FIGURE, anything else (a null width, "no receivers") at all."""
    out = {}
    for key, was in before.items():
        now = after.get(key, "missing")
        numbers = all(isinstance(v, float | int) and not isinstance(v, bool) for v in (was, now))
        if (not abs(now - was) <= SAME_FIGURE) if numbers else now != was:
            out[key] = (was, now)
    return out


@pytest.mark.parametrize("change", TRANSFORMS)
@pytest.mark.parametrize("name", SCALED_SCENES)
def test_a_scene_scaled_or_moved_with_its_lengths_gives_every_figure_of_every_technique_within_1e_3(scaled_figures, name, change):
    """Every figure of every applicable technique and truth (474 to 537 a scene) within 1e-3 of the untransformed scene's, the MAE intervals' low ends too (the test below).

    Measured at 64x48, the largest differences: 8.4e-5 scaled (voxel_ao's
    rmse_occluded, corner-room at 1e-4), 7.4e-4 moved (rt_soft's flip_umbra
    on spheres-under-area-light), all float32 rounding. Before, at 1e-4:
    the AO truth took every miss for a hit (its float64 cut-off lay above
    the float32 distance a miss returns), so every AO technique's MAE went
    to about 0.9 (df_ao's 0.035 -> 0.93 on pillars at 96x72); df_shadow's
    penumbra floor of 1e-4 world units blurred every shadow edge (MAE
    0.019 -> 0.201); and the deep shadow map's depth-peeling floor of 1e-5
    world units merged both faces of each pane of translucent-panes
    (mae_translucent 0.0039 -> 0.0026). The shadow volume's counts, not
    held, differ by one: a sphere face the sun grazes (n.l ~ 1e-16) turns
    by float rounding, and under a scale that is not a power of two one
    pixel on a shadow edge of pillars flips (2.5e-4 of its receivers at 96x72).
    """
    before, after = scaled_figures(name), scaled_figures(name, change)
    assert len(before) > 400 and after.keys() == before.keys(), sorted(set(before) ^ set(after))[:10]
    differences = _differences(before, after)
    assert not differences, sorted(differences.items())[:10]


def test_the_low_end_of_an_mae_interval_does_not_step_when_rounding_moves_a_value_off_exactly_1(scaled_figures):
    """spheres-under-area-light at 1e-4: df_ao reads its open ground as exactly 1 on 1956 of 3072 pixels unscaled and 44 scaled (1914 a hair below: 1 - 6e-8 mostly, at most 1 - 7.5e-6).

    The truth is 1 there (every ray escaped): a value below it, by any
    amount, lies on the side a part the rays missed could hide. The low end
    gave up that part's whole bound, 2 / (e n) a pixel at n rays: at 64
    rays df_ao's mae_interval low end fell 7.5e-3 (mae_interior 7.8e-3;
    corner-room 2.6e-3 at 1e-4 and 1e4, pillars 1.2e-3 moved) while its MAE
    moved 7e-8. Now a pixel gives up at most its own |d| (noisy_truth: |e| >= 0).
    """
    before, after = scaled_figures("spheres-under-area-light"), scaled_figures("spheres-under-area-light", "scaled-1e-4")
    assert not {figure: pair for figure, pair in _differences(before, after).items() if _is_mae_low_end(figure)}
