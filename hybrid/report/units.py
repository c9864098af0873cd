"""What a metric's number is: a share of receivers, or a quantity with a unit.

The page shows a share as a percentage and every chart's axis names its
unit; both read it here, so that a metric is a share in one place.
"""

#: Metrics that are a share of receivers (or of the pixels their name says), in [0, 1].
FRACTION_METRICS = frozenset(
    {"false_shadow", "false_light", "edge_aliasing", "bias_error", "light_bleeding", "misclassified", "large_error", "d_masked", "primary_agreement"}
)
FRACTION_SUFFIXES = ("_fraction", "_above_1", "_dominated")

#: (metric family, unit): a metric is of a family when it is its name or starts with it and "_".
UNITS = (
    ("mae", "in AO or visibility (0 to 1)"),
    ("rmse", "in AO or visibility (0 to 1)"),
    ("mean_error", "in AO or visibility (-1 to 1)"),
    ("max_error", "in AO or visibility (0 to 1)"),
    ("d", "shadow-map texel size in screen pixels"),
    ("flicker", "share of receivers, summed over frames"),
    ("flip", "FLIP, 0 to 1"),
    ("ssim", "SSIM, -1 to 1"),
)


def is_fraction(name: str) -> bool:
    """True for a metric that is a share, in [0, 1]."""
    return name in FRACTION_METRICS or name.endswith(FRACTION_SUFFIXES)


def axis_label(metric: str) -> str:
    """A metric's name with its unit, for a chart's axis."""
    if is_fraction(metric):
        return f"{metric}, share of receivers"
    unit = next((unit for family, unit in UNITS if metric == family or metric.startswith(family + "_")), None)
    return metric if unit is None else f"{metric}, {unit}"
