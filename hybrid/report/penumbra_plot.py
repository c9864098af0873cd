"""The penumbra chart: each producer's 10-90% penumbra width against blocker height, beside the similar-triangles prediction.

Drawn from the ``penumbra_*`` metrics of :class:`hybrid.compare.penumbra.PenumbraPass`
(a scene with penumbra probes, such as ``spheres-under-area-light``): a
width that follows the prediction grows with the blocker's height as the
line does; a fixed filter kernel stays flat.
"""

import io

from .atomic import atomic_write_bytes
from .units import axis_label

PENUMBRA_PNG = "penumbra.png"


def penumbra_series(results):
    """{result key: (blocker heights, widths, predictions)} of every result that measured penumbrae."""
    series = {}
    for key, result in results.items():
        metrics = result.get("metrics", {})
        if "penumbra_width" in metrics:
            series[key] = (metrics["penumbra_blocker_height"], metrics["penumbra_width"], metrics["penumbra_predicted"])
    return series


def plot_penumbrae(path, results):
    """Write the chart to ``path`` (PNG) if any result measured penumbrae; returns whether it did."""
    series = penumbra_series(results)
    if not series:
        return False
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6, 4), dpi=110)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    heights, _, predicted = next(iter(series.values()))
    axes.plot(heights, predicted, "k--", label="similar triangles (10-90% share of the full width)")
    for key, (h, widths, _) in sorted(series.items()):
        shown = [(x, w) for x, w in zip(h, widths) if w is not None]  # a ramp that never crosses both levels has no width
        axes.plot([x for x, _ in shown], [w for _, w in shown], "o-", ms=4, label=key)
    axes.set_xlabel(axis_label("penumbra_blocker_height"))
    axes.set_ylabel(axis_label("penumbra_width"))
    axes.set_title("Penumbra width against blocker height")
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize=7)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    atomic_write_bytes(path, buffer.getvalue())
    return True
