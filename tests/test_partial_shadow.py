"""A hard shadow judged as soft: partial darkening and partial light are seen where the 0.5 threshold sees nothing."""

import numpy as np
import pytest

from hybrid.compare import partial_shadow as ps


def half_shadow(h=8, w=8):
    truth = np.ones((h, w), dtype=np.float32)
    truth[:, : w // 2] = 0.0
    return truth, np.ones((h, w), dtype=bool)


def test_darkened_lit_and_lightened_shadowed_receivers_get_their_own_classes():
    truth, receivers = half_shadow()
    raster = truth.copy()
    raster[0, 6] = 0.6  # truly lit, darkened, still lit at 0.5
    raster[1, 1] = 0.3  # truly shadowed, lightened, still shadowed at 0.5
    raster[2, 6] = 0.97  # within tolerance
    raster[3, 6] = 0.2  # the wrong side of 0.5
    classes = ps.partial_classes(raster, truth, receivers)
    assert classes[0, 6] == ps.PARTIAL_DARKENING and classes[1, 1] == ps.PARTIAL_LIGHT
    assert classes[2, 6] == ps.WITHIN_TOLERANCE and classes[3, 6] == ps.MISCLASSIFIED
    fractions = ps.partial_fractions(classes, raster, receivers)
    assert fractions["partial_darkening"] == pytest.approx(1 / 64) and fractions["partial_light"] == pytest.approx(1 / 64)
    assert fractions["fractional"] == pytest.approx(3 / 64)


def test_a_binary_buffer_has_no_partial_pixels_and_no_fraction():
    truth, receivers = half_shadow()
    raster = truth.copy()
    raster[0, 0] = 1.0
    fractions = ps.partial_fractions(ps.partial_classes(raster, truth, receivers), raster, receivers)
    assert fractions == {"partial_darkening": 0.0, "partial_light": 0.0, "fractional": 0.0}


def test_no_receivers_is_nothing_measured_not_zero():
    truth, receivers = half_shadow()
    receivers[:] = False
    classes = ps.partial_classes(truth, truth, receivers)
    assert np.all(classes == ps.NOT_RECEIVER)
    assert ps.partial_fractions(classes, truth, receivers) == {"partial_darkening": None, "partial_light": None, "fractional": None}


def test_a_variance_shadow_maps_darkening_band_is_counted_and_mapped(run_scene):
    analysis = run_scene("pillars", (240, 180), shadow_map={"size": 512, "filter": "vsm", "filter_width": 9})
    metrics = analysis.document["results"]["shadow_map:sun"]["metrics"]
    assert metrics["partial_darkening"] > 3 * metrics["misclassified"] > 0  # most of its error is where the threshold looks away (4.6x)
    error = analysis.layers["shadow_map:sun.abs_error"]
    classes = analysis.layers["shadow_map:sun.partial_class"]
    darkened = classes == ps.PARTIAL_DARKENING
    assert np.all((error[darkened] > ps.TOLERANCE) & (error[darkened] <= 0.5))
