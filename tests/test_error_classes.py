"""Hard-shadow error classes on synthetic images: each class where docs/design.md ("Hard shadows: error classes") puts it."""

import numpy as np

from hybrid.compare import error_classes as ec
from hybrid.compare.same_plane import same_plane_neighbours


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


def two_casters(h=20, w=30):
    """A shadow over rows 2-17 of a flat receiver: columns 0-14 under a near caster (mesh 1, 1 away), 15-29 under a far one (mesh 2, 5 away)."""
    truth = np.ones((h, w), dtype=np.float32)
    truth[2:18] = 0.0
    occluder = np.full((h, w), -1)
    occluder[2:18, :15], occluder[2:18, 15:] = 1, 2
    distance = np.where(occluder == 1, 1.0, np.where(occluder == 2, 5.0, np.inf))
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    positions = np.stack([x, y, np.zeros_like(x)], axis=-1)
    normals = np.broadcast_to(np.float32([0, 0, 1]), positions.shape)
    same_plane = same_plane_neighbours(positions, normals, np.ones((h, w), dtype=bool))
    return truth, np.ones((h, w), dtype=bool), distance, occluder, same_plane


def test_a_caster_seam_is_the_near_casters_side_of_a_step_to_another_caster():
    _, _, distance, occluder, same_plane = two_casters()
    seams = ec.caster_seams(distance, occluder, same_plane)
    assert seams[2:18, 14].all() and seams.sum() == 16
    assert not ec.caster_seams(distance, np.where(occluder > 0, 1, -1), same_plane).any()  # one caster: no seam
    assert not ec.caster_seams(distance, occluder, np.zeros_like(same_plane)).any()  # across a crease: no seam
    assert not ec.caster_seams(np.where(occluder > 0, 1.0, np.inf), occluder, same_plane).any()  # two casters at one depth


def test_false_light_beside_a_seam_on_the_near_side_is_bleeding_and_elsewhere_a_leak():
    truth, receivers, distance, occluder, same_plane = two_casters()
    seams = ec.caster_seams(distance, occluder, same_plane)
    raster = truth.copy()
    raster[7:13, 10:14] = 1.0  # near side, 1-4 px from the seam, 5 or more from the shadow's boundary
    raster[7:13, 16:20] = 1.0  # the same band across the seam, under the far caster
    raster[5:7, 2:6] = 1.0  # near the boundary, far from the seam
    classes = ec.classify(raster, truth, receivers, occluder=occluder, seams=seams)
    assert (classes[7:13, 10:14] == ec.LIGHT_BLEEDING).all()
    assert (classes[7:13, 16:20] == ec.FALSE_LIGHT_BIAS).all() and (classes[5:7, 2:6] == ec.FALSE_LIGHT_BIAS).all()
    without = ec.classify(raster, truth, receivers)
    assert not (without == ec.LIGHT_BLEEDING).any() and (without[7:13, 10:14] == ec.FALSE_LIGHT_BIAS).all()


def test_a_cluster_is_called_bleeding_only_if_most_of_it_lies_beside_the_seam():
    truth, receivers, distance, occluder, same_plane = two_casters()
    seams = ec.caster_seams(distance, occluder, same_plane)
    raster = truth.copy()
    raster[9:11, 1:14] = 1.0  # one cluster 7 px from the boundary: 6 of its 13 columns (8-13) nearer the seam
    classes = ec.classify(raster, truth, receivers, occluder=occluder, seams=seams)
    assert (classes[9:11, 1:14] == ec.FALSE_LIGHT_BIAS).all()
    raster[9:11, 1] = 0.0  # now 6 of 12
    classes = ec.classify(raster, truth, receivers, occluder=occluder, seams=seams)
    assert (classes[9:11, 2:14] == ec.FALSE_LIGHT_BIAS).all()
    raster[9:11, 2] = 0.0  # 6 of 11: most of it
    classes = ec.classify(raster, truth, receivers, occluder=occluder, seams=seams)
    assert (classes[9:11, 3:14] == ec.LIGHT_BLEEDING).all()


def test_bleeding_is_false_light_apart_from_edges_and_bias_and_counts_as_misclassified():
    truth, receivers, distance, occluder, same_plane = two_casters()
    seams = ec.caster_seams(distance, occluder, same_plane)
    raster = truth.copy()
    raster[7:13, 10:14] = 1.0  # 24 px of bleeding
    raster[5, 2] = 1.0  # 1 px of leak
    classes = ec.classify(raster, truth, receivers, occluder=occluder, seams=seams)
    m = ec.class_fractions(classes, raster, truth, receivers)
    assert np.isclose(m["light_bleeding"] * m["receivers"], 24) and np.isclose(m["bias_error"] * m["receivers"], 1)
    assert np.isclose(m["false_light"], m["light_bleeding"] + m["bias_error"])
    assert np.isclose(m["edge_aliasing"] + m["bias_error"] + m["light_bleeding"], m["misclassified"])
