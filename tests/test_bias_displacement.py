"""Errors a bias explains: a shadow moved by a normal or depth offset is bias displacement, not edge aliasing; jaggies are not."""

import numpy as np
import pytest

from hybrid.compare import bias_displacement, error_classes as ec
from hybrid.truth.displaced import FAMILIES, LADDER, DisplacedTruth


def disk_shadow(h=64, w=64, centre=(32.0, 32.0), radius=14.0):
    """A lit plane with a disk of shadow, (H, W) in {0, 1}."""
    rows, cols = np.indices((h, w)) + 0.5
    return (np.hypot(rows - centre[0], cols - centre[1]) > radius).astype(np.float32)


def stack_of(rung_shadows):
    """A DisplacedTruth (unit 1) whose normal family's rung k is ``rung_shadows[k]`` and whose depth family is the plain truth."""
    plain = rung_shadows[0]
    visibility = np.stack([np.stack(rung_shadows), np.stack([plain] * len(LADDER))]).astype(np.float32)
    return DisplacedTruth(visibility, 1.0)


def moved_truths(truth_centre=(32.0, 32.0)):
    """Each rung's truth: the disk translated by the rung's offset (in pixels), as a normal bias moves a shadow on a plane."""
    return [disk_shadow(centre=(truth_centre[0], truth_centre[1] + offset)) for offset in LADDER]


def test_a_shadow_moved_by_a_normal_offset_is_fitted_to_that_offset_and_classed_as_displacement():
    truth, receivers = disk_shadow(), np.ones((64, 64), dtype=bool)
    rung = 5
    raster = moved_truths()[rung]  # the technique's shadow is the truth moved by LADDER[5] pixels
    fit = bias_displacement.fit(raster, truth, stack_of(moved_truths()), receivers)
    assert fit is not None and fit.family == "normal" and fit.offset == pytest.approx(LADDER[rung])
    classes = ec.classify(raster, truth, receivers, displaced=fit.explained)
    wrong = (raster >= 0.5) != (truth >= 0.5)
    assert np.all(classes[wrong] == ec.BIAS_DISPLACEMENT)
    fractions = ec.class_fractions(classes, raster, truth, receivers)
    assert fractions["bias_displacement"] == pytest.approx(fractions["misclassified"]) and fractions["edge_aliasing"] == 0.0
    assert fractions["false_light"] > 0 and fractions["false_shadow"] > 0  # one side lit, the other shadowed: still counted by side


def test_jaggies_on_both_sides_of_an_edge_are_explained_by_no_displacement():
    truth, receivers = disk_shadow(), np.ones((64, 64), dtype=bool)
    boundary = ec.shadow_boundary_distance(truth, receivers) <= 1
    raster = truth.copy()
    flips = boundary & (np.random.default_rng(7).random(truth.shape) < 0.5)
    raster[flips] = 1.0 - raster[flips]  # sampling errors: as often inside the shadow as outside
    assert bias_displacement.fit(raster, truth, stack_of(moved_truths()), receivers) is None


def test_a_handful_of_errors_is_too_few_to_call_a_bias():
    truth, receivers = disk_shadow(), np.ones((64, 64), dtype=bool)
    moved = moved_truths()
    raster = truth.copy()
    wrong = np.argwhere((moved[0] >= 0.5) != (truth >= 0.5))[:3]  # three pixels the smallest rung would explain
    raster[tuple(wrong.T)] = moved[0][tuple(wrong.T)]
    assert bias_displacement.fit(raster, truth, stack_of(moved), receivers) is None


def test_the_ladder_follows_the_pixel_footprint_from_half_a_pixel_to_sixty_four():
    assert LADDER[0] == pytest.approx(0.5) and LADDER[-1] == pytest.approx(64.0)
    assert np.allclose(np.diff(np.log2(LADDER)), 0.5) and FAMILIES == ("normal", "depth")


def _metrics(run_scene, **options):
    analysis = run_scene("pillars", (240, 180), shadow_map={"size": 1024, **options})
    return analysis.document["results"]["shadow_map:sun"]["metrics"]


def test_a_shadow_map_with_a_large_normal_offset_errs_by_displacement_at_the_offset_it_was_given(run_scene):
    small, large = (_metrics(run_scene, normal_offset=offset) for offset in (4.0, 12.0))
    for metrics in (small, large):
        assert metrics["bias_displacement"] > 0.5 * metrics["misclassified"] > 0
        assert metrics["depth_bias_offset"] == 0.0
    ratio = large["normal_bias_offset"] / small["normal_bias_offset"]
    assert 3 / np.sqrt(2) <= ratio <= 3 * np.sqrt(2)  # the fit follows the offset, to the ladder's step


def test_a_shadow_map_with_a_large_depth_bias_errs_by_displacement_not_edge_aliasing(run_scene):
    metrics = _metrics(run_scene, constant_bias=60.0)
    assert metrics["bias_displacement"] > 0.5 * metrics["misclassified"] > 0
    # Under a sun from above, lifting the ground and moving it toward the light look alike: one of the two is fitted.
    assert (metrics["depth_bias_offset"] > 0) != (metrics["normal_bias_offset"] > 0)


def test_exact_shadow_volumes_are_not_called_displaced(run_scene):
    metrics = run_scene("pillars", (240, 180), shadow_volume={}).document["results"]["shadow_volume:sun"]["metrics"]
    assert metrics["bias_displacement"] == 0.0 and metrics["normal_bias_offset"] == 0.0 == metrics["depth_bias_offset"]
