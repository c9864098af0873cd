"""A metric is a share or a quantity with its unit, named in one place for the page and the charts."""

from hybrid.report.units import axis_label, is_fraction


def test_shares_are_named_as_shares_of_receivers_and_quantities_by_their_unit():
    assert is_fraction("misclassified") and is_fraction("halo_fraction") and not is_fraction("mae_occluded")
    assert axis_label("misclassified") == "misclassified, share of receivers"
    assert axis_label("mae_occluded") == "mae_occluded, in AO or visibility (0 to 1)"
    assert axis_label("d_median") == "d_median, shadow-map texel size in screen pixels"


def test_a_metric_of_no_known_family_keeps_its_bare_name():
    assert axis_label("definitional_bias_mae") == "definitional_bias_mae"
    assert axis_label("dx") == "dx"  # "d" is a family only as "d" or "d_..."
