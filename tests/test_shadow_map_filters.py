"""Filtered lookups (PCF box, hardware bilinear compare, rotated Poisson disk) against binary truth."""

import numpy as np
import pytest

pytestmark = pytest.mark.gl

SCENE, RESOLUTION = "sphere-over-plane", (512, 384)


def metrics(run_techniques, **options):
    analysis = run_techniques(SCENE, RESOLUTION, {"shadow_map": {"size": 512, **options}})
    return analysis.document["results"]["shadow_map:sun"]["metrics"]


def test_a_one_texel_box_is_the_unfiltered_lookup(run_techniques):
    plain = run_techniques(SCENE, (128, 96), {"shadow_map": {"size": 512}}).layers["shadow_map:sun.visibility"]
    box = run_techniques(SCENE, (128, 96), {"shadow_map": {"size": 512, "filter": "pcf", "filter_width": 1}})
    np.testing.assert_array_equal(plain, box.layers["shadow_map:sun.visibility"])


def test_filtering_widens_the_edge_so_mae_against_binary_truth_grows_with_the_kernel(run_techniques):
    """A box of k texels turns a step into a ramp k texels wide: |error| integrates to k/4 texel
    per unit edge length, against 1/4 for the nearest texel. So against a *binary* truth PCF's MAE
    is not lower than the unfiltered map's (issue 3 expected it; this is why it is not)."""
    mae = [metrics(run_techniques)["mae"]] + [metrics(run_techniques, filter="pcf", filter_width=k)["mae"] for k in (3, 5)]
    assert mae[0] < mae[1] < mae[2], mae


def test_hardware_bilinear_compare_lowers_rmse_and_misclassification(run_techniques):
    """The 2x2 bilinear compare ramps over one texel: same k/4 = 1/4 MAE, but its squared error
    (k/12 per unit edge) and its 0.5-threshold edge beat the nearest texel's staircase."""
    plain, bilinear = metrics(run_techniques), metrics(run_techniques, filter="bilinear")
    assert bilinear["rmse"] < plain["rmse"] and bilinear["misclassified"] < plain["misclassified"]


def test_poisson_filter_is_bit_identical_for_a_seed_and_changes_with_it(run_techniques):
    options = {"shadow_map": {"size": 256, "filter": "poisson", "filter_width": 3, "samples": 8}}
    first, again, other = (run_techniques(SCENE, (96, 72), options, seed=s).layers["shadow_map:sun.visibility"] for s in (7, 7, 8))
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)


def test_filtered_visibility_on_a_flat_receiver_is_fractional_only_near_shadow_edges(run_techniques):
    """On the ground (tan(alpha) = 0) every tap sees the same depth; only edges blur. On the
    curved sphere the outer taps of a k-texel box lie deeper by up to (k-1)/sqrt(2) * tan(alpha)
    texels, which the slope bias of the centre tap does not cover (PCF needs a larger slope bias)."""
    from hybrid.compare.error_classes import shadow_boundary_distance

    layers = run_techniques(SCENE, (256, 192), {"shadow_map": {"size": 512, "filter": "pcf", "filter_width": 3}}).layers
    visibility = layers["shadow_map:sun.visibility"]
    ground = np.abs(layers["gbuffer.position"][..., 1]) < 1e-4
    receivers = (layers["shadow_map:sun.d_valid"] > 0.5) & ground
    fractional = receivers & (visibility > 0) & (visibility < 1)
    assert fractional.any()
    distance = shadow_boundary_distance(layers["truth:sun.visibility"], receivers)
    assert np.all(distance[fractional] <= 4), distance[fractional].max()


@pytest.mark.gl
def test_a_variance_map_bleeds_light_between_stacked_casters_and_exponential_moment_and_pcf_maps_do_not(run_scene):
    """stacked-casters: on the ground where the plate's and the slab's shadows meet, Chebyshev's bound lets light through."""
    bleeding = {}
    for kind in ("pcf", "vsm", "evsm", "msm"):
        analysis = run_scene("stacked-casters", (128, 96), shadow_map={"filter": kind, "size": 512, "filter_width": 9})
        bleeding[kind] = analysis.document["results"]["shadow_map:sun"]["metrics"]["light_bleeding"]
    assert bleeding["pcf"] == 0.0
    assert bleeding["vsm"] > 0.001
    assert bleeding["evsm"] < bleeding["vsm"] / 4 and bleeding["msm"] < bleeding["vsm"] / 4, bleeding


@pytest.mark.gl
@pytest.mark.parametrize("kind", ["vsm", "evsm", "msm"])
def test_a_moment_map_stays_as_close_to_the_truth_as_pcf_where_casters_do_not_stack(run_scene, kind):
    metrics = {k: run_scene("pillars", (128, 96), shadow_map={"filter": k}).document["results"]["shadow_map:sun"]["metrics"] for k in ("pcf", kind)}
    assert metrics[kind]["misclassified"] <= metrics["pcf"]["misclassified"] + 0.001
    assert metrics[kind]["light_bleeding"] == 0.0
