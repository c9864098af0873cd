"""Opacity and deep shadow maps (hybrid.techniques.shadow_maps.deep_shadow_map) against the ray-traced transmittance."""

import numpy as np
import pytest

from hybrid.core import names

PANES = "translucent-panes"
RESOLUTION = (240, 180)


def _metrics(analysis, technique):
    return analysis.document["results"][f"{technique}:sun"]["metrics"]


@pytest.mark.gl
def test_the_deep_maps_error_falls_with_its_layer_count_and_approaches_the_truth(run_techniques):
    mae = {}
    for layers in (1, 3, 6):
        analysis = run_techniques(PANES, RESOLUTION, {"deep_shadow_map": {"layers": layers, "size": 2048}})
        mae[layers] = _metrics(analysis, "deep_shadow_map")["mae_translucent"]
    # A pane's top under k surfaces is right from k + 1 layers on: each pane is two surfaces.
    assert mae[1] > 4 * mae[3] > 0.0, mae
    assert mae[6] <= mae[3] and mae[6] < 0.005, mae


@pytest.mark.gl
def test_the_opacity_map_is_the_deep_map_with_one_layer(run_techniques):
    analysis = run_techniques(PANES, RESOLUTION, {"opacity_shadow_map": {}, "deep_shadow_map": {"layers": 1}})
    opacity, deep = (analysis.layers[names.resource(t, "visibility", "sun")] for t in ("opacity_shadow_map", "deep_shadow_map"))
    np.testing.assert_array_equal(opacity, deep)
    assert _metrics(analysis, "opacity_shadow_map")["large_error_translucent"] > 0.05  # what one layer gets wrong


@pytest.mark.gl
def test_without_translucent_casters_the_deep_map_is_the_uniform_shadow_map(run_techniques):
    options = {"size": 1024}
    analysis = run_techniques("pillars", (160, 120), {"shadow_map": options, "deep_shadow_map": options})
    shadow, deep = (analysis.layers[names.resource(t, "visibility", "sun")] for t in ("shadow_map", "deep_shadow_map"))
    np.testing.assert_array_equal(shadow, deep)
    metrics = _metrics(analysis, "deep_shadow_map")
    assert metrics["fraction_translucent"] == 0.0 and metrics["mae"] < 0.01


@pytest.mark.gl
def test_the_translucent_truth_shades_the_truths_preview(run_techniques):
    analysis = run_techniques(PANES, RESOLUTION, {"deep_shadow_map": {}})
    truth = analysis.layers[names.truth_transmittance("sun")]
    assert np.any((truth > 0.0) & (truth < 1.0))  # light through the panes, which the binary truth cannot show
    image = analysis.layers[names.image(names.TRUTH)]
    grey = np.unique(np.round(image[..., 0], 3))
    assert len(grey) > 20


@pytest.mark.parametrize(("options", "message"), [({"filter": "vsm"}, "filters with"), ({"layers": 0}, "layers must"), ({"layers": 9}, "layers must")])
def test_options_a_layered_map_cannot_honour_are_refused(options, message):
    from hybrid.techniques import TECHNIQUES, load_all

    load_all()
    with pytest.raises(ValueError, match=message):
        TECHNIQUES["deep_shadow_map"].with_options(**options)
