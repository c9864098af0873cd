"""Error bars pooled over same-surface neighbours: what is pooled, what is not, and the tails it gives."""

import numpy as np

from hybrid.truth.pooled_error import SAME_SURFACE_COS, pooled_stderr

EYE = np.array([0.0, 10.0, 0.0])


def _plane(height, width):
    """A plane y = 0 seen from above: positions and normals (H, W, 3), a pixel 0.01 apart."""
    y, x = np.mgrid[0:height, 0:width] * 0.01
    positions = np.stack([x, np.zeros_like(x), y], axis=-1)
    normals = np.broadcast_to([0.0, 1.0, 0.0], (height, width, 3)).copy()
    return positions, normals


def test_an_error_bar_is_the_rms_of_its_3x3_same_surface_neighbours():
    positions, normals = _plane(3, 3)
    stderr = np.arange(1.0, 10.0)
    pooled = pooled_stderr(stderr, np.full(9, 64), np.ones((3, 3), bool), positions, normals, EYE)
    assert np.isclose(pooled[4], np.sqrt(np.mean(stderr**2)))  # the centre sees all nine
    assert np.isclose(pooled[0], np.sqrt(np.mean(np.array([1.0, 2.0, 4.0, 5.0]) ** 2)))  # a corner sees four


def test_neighbours_with_another_count_another_normal_or_far_away_are_not_pooled():
    positions, normals = _plane(1, 4)
    positions[0, 3] += [0.0, 5.0, 0.0]  # pixel 3 lies far off the plane (another surface behind)
    normals[0, 1] = [np.sqrt(1 - SAME_SURFACE_COS**2) * 1.5, SAME_SURFACE_COS - 0.1, 0.0]
    normals[0, 1] /= np.linalg.norm(normals[0, 1])
    stderr = np.array([1.0, 2.0, 3.0, 4.0])
    samples = np.array([64, 64, 128, 128])
    pooled = pooled_stderr(stderr, samples, np.ones((1, 4), bool), positions, normals, EYE)
    np.testing.assert_allclose(pooled, stderr)  # every pixel's neighbours differ in count, normal or surface


def test_pixels_outside_the_traced_mask_are_ignored():
    positions, normals = _plane(1, 3)
    traced = np.array([[True, False, True]])
    pooled = pooled_stderr(np.array([1.0, 5.0]), np.array([32, 32]), traced, positions, normals, EYE)
    np.testing.assert_allclose(pooled, [1.0, 5.0])  # the two are not neighbours of each other


def test_pooling_brings_3_sigma_coverage_of_16_replicate_error_bars_near_the_normal_one():
    # Every pixel has the same true standard error; its own estimate from 16 replicates
    # makes its error t-distributed (15 dof): 99.1% within 3. Pooled over 9 it is close
    # to the normal 99.73%.
    rng = np.random.default_rng(7)
    height, width, replicates = 200, 200, 16
    positions, normals = _plane(height, width)
    draws = rng.normal(size=(height * width, replicates))
    errors = draws.mean(axis=1)
    own = draws.std(axis=1, ddof=1) / np.sqrt(replicates)
    pooled = pooled_stderr(own, np.full(height * width, 64), np.ones((height, width), bool), positions, normals, EYE)
    own_within, pooled_within = (np.mean(np.abs(errors) <= 3 * s) for s in (own, pooled))
    assert own_within < 0.993 < pooled_within
    true = 1.0 / np.sqrt(replicates)
    assert abs(np.sqrt(np.mean(pooled**2)) / true - 1.0) < 0.01  # still calibrated


def test_no_traced_pixel_gives_no_error_bars_not_an_error():
    # a view of the sky alone: an AO or area-light truth has no receiver to pool over
    positions, normals = _plane(2, 3)
    untraced = np.zeros((2, 3), bool)
    assert pooled_stderr(np.empty(0), np.empty(0), untraced, positions, normals, EYE).shape == (0,)
    assert pooled_stderr(np.empty((2, 0)), np.empty(0), untraced, positions, normals, EYE).shape == (2, 0)
