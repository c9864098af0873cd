"""Hard-shadow error classes on synthetic images: each class where DESIGN.md puts it."""

import numpy as np

from hybrid.compare import error_classes as ec


def half_shadow(h=20, w=20):
    truth = np.ones((h, w), dtype=np.float32)
    truth[:, : w // 2] = 0.0  # boundary between columns 9 and 10
    return truth, np.ones((h, w), dtype=bool)


def test_correct_pixels_are_lit_or_shadowed():
    truth, receivers = half_shadow()
    classes = ec.classify(truth, truth, receivers)
    assert set(np.unique(classes)) == {ec.LIT, ec.SHADOWED}


def test_errors_near_the_truth_boundary_are_edge_aliasing_and_far_ones_bias():
    truth, receivers = half_shadow()
    raster = truth.copy()
    raster[5, 10] = 0.0  # false shadow beside the boundary
    raster[5, 19] = 0.0  # false shadow far from it (acne)
    raster[5, 9] = 1.0  # false light beside the boundary
    raster[5, 0] = 1.0  # false light far from it (leak)
    classes = ec.classify(raster, truth, receivers, edge_width=2)
    assert classes[5, 10] == ec.FALSE_SHADOW_EDGE and classes[5, 19] == ec.FALSE_SHADOW_BIAS
    assert classes[5, 9] == ec.FALSE_LIGHT_EDGE and classes[5, 0] == ec.FALSE_LIGHT_BIAS


def test_edge_width_option_moves_the_split():
    truth, receivers = half_shadow()
    raster = truth.copy()
    raster[5, 14] = 0.0  # 4 pixels right of the boundary pixel at column 10
    assert ec.classify(raster, truth, receivers, edge_width=2)[5, 14] == ec.FALSE_SHADOW_BIAS
    assert ec.classify(raster, truth, receivers, edge_width=4)[5, 14] == ec.FALSE_SHADOW_EDGE


def test_fractions_are_of_receiver_pixels_and_add_up():
    truth, receivers = half_shadow()
    receivers[:, :5] = False  # 300 receivers
    raster = truth.copy()
    raster[0:3, 19] = 0.0
    classes = ec.classify(raster, truth, receivers)
    m = ec.class_fractions(classes, raster, truth, receivers)
    assert m["receivers"] == 300
    assert np.isclose(m["false_shadow"], 3 / 300) and m["false_light"] == 0
    assert np.isclose(m["edge_aliasing"] + m["bias_error"], m["misclassified"])
    assert np.isclose(m["mae"], 3 / 300)


def test_non_receivers_are_never_counted_and_none_at_all_is_no_perfect_score():
    truth, receivers = half_shadow()
    receivers[:] = False
    classes = ec.classify(1 - truth, truth, receivers)
    assert np.all(classes == ec.NOT_RECEIVER)
    fractions = ec.class_fractions(classes, 1 - truth, truth, receivers)
    assert fractions["receivers"] == 0 and fractions["misclassified"] == ec.NO_RECEIVERS  # not 0.0: nothing was measured


def test_without_a_boundary_every_error_is_bias():
    truth = np.ones((6, 6), dtype=np.float32)
    assert np.isinf(ec.shadow_boundary_distance(truth, np.ones((6, 6), dtype=bool))).all()
