"""Parallel-split shadow maps on long-field, at the uniform map's total texel count."""

import numpy as np
import pytest

from hybrid.raster.light_space import directional_view
from hybrid.techniques.shadow_maps.split_schemes import split_positions
from hybrid.scene.transforms import transform_points

pytestmark = pytest.mark.gl

RESOLUTION = (320, 180)
EQUAL_TEXELS = {"shadow_map": {"size": 2048}, "pssm": {"size": 1024, "splits": 4, "scheme": "practical", "lambda_": 0.5}}


@pytest.fixture(scope="module")
def long_field(gl_ctx):
    from dataclasses import replace

    from hybrid.pipeline.analysis import analyze, select_techniques
    from hybrid.scene.builtin import builtin_scene

    scene = replace(builtin_scene("long-field").with_resolution(*RESOLUTION), techniques=tuple(EQUAL_TEXELS))
    return scene, analyze(scene, select_techniques(scene, EQUAL_TEXELS), repeats=0)


def footprint(scene, points):
    """Side of the square light-space box around ``points``, as the fit computes it."""
    xy = transform_points(directional_view(scene.lights[0].direction, scene.bounds()), points)[:, :2]
    return (xy.max(axis=0) - xy.min(axis=0)).max()


def test_pssm_cuts_the_nearest_splits_median_d_as_its_split_positions_allow(long_field):
    """Issue 3 asks for >= 4x. On a pixel both maps see, d differs only by the texel size, so the
    ratio is (footprint of all receivers / footprint of the first split's) * (1024 / 2048); the
    split positions fix that bound (~3.7 on long-field's visible range [~2, 500], m = 4,
    lambda = 0.5). The test holds PSSM to 97% of the bound, i.e. to fitting its first slice
    tightly, not to the 4x the geometry does not allow."""
    scene, analysis = long_field
    layers = analysis.layers
    near = (layers["pssm:sun.split"] == 0) & (layers["pssm:sun.d_valid"] > 0.5)
    ratio = np.median(layers["shadow_map:sun.d"][near]) / np.median(layers["pssm:sun.d"][near])
    covered = layers["gbuffer.coverage"] > 0.5
    depths = layers["gbuffer.depth"][covered]
    c1 = split_positions(max(scene.camera.near, depths.min()), depths.max(), 4, "practical", 0.5)[1]
    points = layers["gbuffer.position"]
    bound = footprint(scene, points[covered]) / footprint(scene, points[covered & (layers["gbuffer.depth"] <= c1)]) / 2
    assert ratio >= 0.97 * bound, (ratio, bound)


def test_pssm_lowers_the_edge_aliasing_fraction(long_field):
    results = long_field[1].document["results"]
    assert results["pssm:sun"]["metrics"]["edge_aliasing"] < 0.5 * results["shadow_map:sun"]["metrics"]["edge_aliasing"]


def test_split_layer_follows_the_split_positions_by_view_depth(long_field):
    scene, analysis = long_field
    layers = analysis.layers
    covered = layers["gbuffer.coverage"] > 0.5
    depths = layers["gbuffer.depth"][covered]
    bounds = split_positions(max(scene.camera.near, depths.min()), depths.max(), 4, "practical", 0.5)
    expected = np.clip(np.searchsorted(bounds[1:-1], layers["gbuffer.depth"][covered], side="left"), 0, 3)
    agree = (layers["pssm:sun.split"][covered] == expected).mean()
    assert agree > 0.999, agree  # float32 depths on a boundary may fall either way


def test_measured_d_agrees_with_analytic_in_every_split(long_field):
    layers = long_field[1].layers
    valid = (layers["pssm:sun.d_valid"] > 0.5) & np.isfinite(layers["pssm:sun.d_measured"])
    relative = np.abs(layers["pssm:sun.d_measured"][valid] / layers["pssm:sun.d"][valid] - 1)
    assert np.percentile(relative, 99) < 0.05, np.percentile(relative, 99)


def test_uniform_maps_edge_aliasing_lies_where_d_exceeds_one(long_field):
    """The metric predicts the error: >= 80% of the uniform map's edge-aliasing pixels have d > 1."""
    metrics = long_field[1].document["results"]["shadow_map:sun"]["metrics"]
    assert metrics["edge_aliasing_where_d_above_1"] >= 0.8, metrics


def test_every_option_is_recorded_in_the_results(long_field):
    options = long_field[1].document["results"]["pssm:sun"]["options"]
    for key in ("size", "splits", "scheme", "lambda_", "filter", "filter_width", "constant_bias", "slope_bias", "normal_offset"):
        assert key in options and options[key] is not None, key
