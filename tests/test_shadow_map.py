"""The uniform shadow map against the closed-form and the ray-traced shadow of sphere-over-plane."""

import numpy as np
import pytest

from hybrid.compare.error_classes import shadow_boundary_distance

pytestmark = pytest.mark.gl

SPHERE_RADIUS = 1.0  # builtin sphere-over-plane: centre (0, 2, 0), under a vertical sun


def ground_pixels(layers):
    covered = layers["gbuffer.coverage"] > 0.5
    return covered & (layers["gbuffer.normal"][..., 1] > 0.999) & (np.abs(layers["gbuffer.position"][..., 1]) < 1e-4)


def test_truth_shadow_is_the_closed_form_disk_to_within_one_pixel(run_scene):
    layers = run_scene("sphere-over-plane", (256, 192), shadow_map={"size": 256}).layers
    ground = ground_pixels(layers)
    x, z = layers["gbuffer.position"][..., 0], layers["gbuffer.position"][..., 2]
    disk_lit = (x.astype(np.float64) ** 2 + z.astype(np.float64) ** 2 >= SPHERE_RADIUS**2).astype(np.float32)
    truth = layers["truth:sun.visibility"]
    assert (disk_lit[ground] == 0).sum() > 1000, "the disk should cover many pixels"
    mismatch = ground & (truth != disk_lit)
    distance = shadow_boundary_distance(disk_lit, ground)
    assert np.all(distance[mismatch] <= 1.0), f"{mismatch.sum()} mismatches, farthest {distance[mismatch].max()} px"


def misclassified(run_scene, size):
    analysis = run_scene("sphere-over-plane", (512, 384), shadow_map={"size": size})
    return analysis.document["results"]["shadow_map:sun"]["metrics"]["misclassified"]


def test_2048_map_with_default_bias_misclassifies_under_one_percent(run_scene):
    assert misclassified(run_scene, 2048) < 0.01


def test_misclassified_fraction_falls_as_the_map_grows(run_scene):
    fractions = [misclassified(run_scene, size) for size in (256, 512, 1024, 2048)]
    assert all(a > b for a, b in zip(fractions, fractions[1:])), fractions


def test_map_shadows_only_receivers_the_truth_shadows_far_from_edges(run_scene):
    """Away from shadow boundaries, a well-biased map agrees with the truth: no acne, no leaks."""
    analysis = run_scene("pillars", (200, 150), shadow_map={"size": 2048})
    metrics = analysis.document["results"]["shadow_map:sun"]["metrics"]
    assert metrics["bias_error"] < 0.002, metrics


def test_spot_light_map_agrees_with_truth(run_scene):
    analysis = run_scene("spot-room", (200, 150), shadow_map={"size": 1024})
    metrics = analysis.document["results"]["shadow_map:spot"]["metrics"]
    assert metrics["receivers"] > 5000
    assert metrics["misclassified"] < 0.01, metrics


def test_zero_bias_shows_acne_that_the_default_bias_removes(run_scene):
    """The bias options are live: without them a tilted receiver self-shadows."""
    acne = run_scene("pillars", (200, 150), shadow_map={"size": 1024, "constant_bias": 0.0, "slope_bias": 0.0})
    biased = run_scene("pillars", (200, 150), shadow_map={"size": 1024})
    bias_error = [a.document["results"]["shadow_map:sun"]["metrics"]["bias_error"] for a in (acne, biased)]
    assert bias_error[0] > 10 * max(bias_error[1], 1e-4), bias_error
