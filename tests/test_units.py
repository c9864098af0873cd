"""A metric is a share or a quantity with its unit, as the metric catalogue declares it, for the page and the charts."""

from hybrid.report.units import axis_label, badness, is_d, is_fraction


def test_shares_are_named_as_shares_of_their_region_and_quantities_by_their_unit():
    assert is_fraction("misclassified") and is_fraction("halo_fraction") and is_fraction("flicker_total") and not is_fraction("mae_occluded")
    assert axis_label("misclassified") == "misclassified, share of receivers"
    assert axis_label("mae_occluded") == "mae_occluded, in AO or visibility (0 to 1)"
    assert axis_label("d_median") == "d_median, shadow-map texel size in screen pixels"
    assert axis_label("definitional_bias_mae") == "definitional_bias_mae, in AO or visibility (0 to 1)"
    assert axis_label("rmse_penumbra_interval") == "rmse_penumbra_interval, in AO or visibility (0 to 1)"  # a derived key keeps its metric's unit


def test_d_is_told_by_its_unit_not_its_name():
    assert is_d("d_median") and is_d("d_measured_p95")
    assert not is_d("d_masked") and not is_d("d_measured_rel_error_p95")  # a share and a relative error


def test_a_metric_the_catalogue_does_not_know_keeps_its_bare_name():
    assert axis_label("dx") == "dx" and not is_fraction("dx") and not is_d("dx")


def test_badness_is_lower_for_the_better_value():
    assert badness("misclassified", 0.1) < badness("misclassified", 0.2)
    assert badness("ssim", 0.9) < badness("ssim", 0.8)  # higher is better
    assert badness("mean_error", -0.01) < badness("mean_error", 0.02)  # nearer zero is better
