"""Pareto fronts of accuracy against time: which settings no other setting beats on both.

A configuration *dominates* another when its error and its time are both no
larger and at least one is smaller. The front is the set of configurations no
other dominates; exact duplicates do not dominate each other, so both stay.
The metric catalogue says which way an error is better (:func:`hybrid.report.units.badness`):
lower, higher (SSIM), or nearer zero (a mean error).

Each point is a configuration's median wall time; its horizontal bar spans
the fastest to the slowest timed repeat (``time_ms.wall_min``/``wall_max``),
so a reader sees which orderings in time the noise could swap. A metric
whose values equal another's on every configuration (for hard shadows,
``mae`` is ``misclassified``) gets no chart of its own: the first chart
names it.

Only measured values are charted and listed: a configuration whose metric is
masked (None), NaN or ``"unresolved"`` (:mod:`hybrid.compare.noisy_truth`) is
left off, and the chart's title counts the unresolved ones. A metric no
configuration measured gets no chart (:func:`measured_metrics`).
"""

import csv
import io
import json
import math

import numpy as np

from ..compare.noisy_truth import UNRESOLVED
from .atomic import atomic_write_bytes, atomic_write_text
from .units import axis_label, badness


def pareto_front(errors, times):
    """Indices of the non-dominated points, sorted by time then error."""
    errors, times = np.asarray(errors, dtype=np.float64), np.asarray(times, dtype=np.float64)
    keep = []
    for i in range(len(errors)):
        no_worse = (errors <= errors[i]) & (times <= times[i])
        better = (errors < errors[i]) | (times < times[i])
        if not np.any(no_worse & better):
            keep.append(i)
    return sorted(keep, key=lambda i: (times[i], errors[i]))


def fronts(records, metric):
    """{result key [scene variant]: (all records of it, the front's records)} for one error metric; records lacking it are left out.

    A sweep over the scene (``light.disk.radius``) gives one front per
    result and variant: a smaller light is another problem, not a cheaper
    setting.
    """
    grouped = {}
    for record in records:
        if is_number(record["metrics"].get(metric)):  # None (inf) and "unresolved" have no place on a chart
            grouped.setdefault(group_label(record), []).append(record)
    out = {}
    for key, group in grouped.items():
        front = pareto_front([badness(metric, r["metrics"][metric]) for r in group], [r["time_ms"]["wall"] for r in group])
        out[key] = (group, [group[i] for i in front])
    return out


def group_label(record):
    """``pcss:disk``, or ``pcss:disk [light.disk.radius=0.5]`` for a record of a scene variant."""
    variant = variant_label(record)
    return record["result"] + (f" [{variant}]" if variant else "")


def variant_label(record):
    """The scene variant a sweep record was measured in (``light.disk.radius=0.5``), or "" for the scene as it is."""
    from ..scene.variants import describe

    return describe((record.get("scene") or {}).items())


def is_number(value):
    """True for a measured error: not None (masked), not a string (unresolved), not a bool, not NaN or infinite."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def measured_metrics(records):
    """The metrics some record measured (a number), sorted: the ones a chart can show."""
    return sorted({name for record in records for name, value in record["metrics"].items() if is_number(value)})


def unresolved(records, metric):
    """How many records have ``metric`` unresolved: measured, but not told apart from zero by the truth's noise."""
    return sum(record["metrics"].get(metric) == UNRESOLVED for record in records)


def coinciding(records, metrics):
    """{metric to chart: [later metrics equal to it on every record]}, in the order given; equal means within 1e-9 relative."""
    charted = {}
    for metric in metrics:
        twin = next((kept for kept in charted if _same_values(records, kept, metric)), None)
        if twin is None:
            charted[metric] = []
        else:
            charted[twin].append(metric)
    return charted


def _same_values(records, a, b):
    """True when ``a`` and ``b`` are measured on the same records and are equal on each."""
    values = [(r["metrics"].get(a), r["metrics"].get(b)) for r in records]
    measured = [(x, y) for x, y in values if is_number(x) or is_number(y)]
    return bool(measured) and all(is_number(x) and is_number(y) and math.isclose(x, y, rel_tol=1e-9) for x, y in measured)


def spread(record):
    """(fastest, slowest) timed repeat of a record's wall time; the median twice where the record has no spread (stored before it was kept)."""
    time = record["time_ms"]
    return time.get("wall_min", time["wall"]), time.get("wall_max", time["wall"])


def write_front_files(out_dir, records, metrics):
    """pareto.csv and pareto.json: every configuration with, per metric, whether it is on the front."""
    rows = []
    for metric in metrics:
        for key, (group, front) in fronts(records, metric).items():
            on_front = {id(r) for r in front}
            for record in group:
                fastest, slowest = spread(record)
                rows.append(
                    {
                        "result": key,
                        "metric": metric,
                        "error": record["metrics"][metric],
                        "time_ms": record["time_ms"]["wall"],
                        "time_min_ms": fastest,
                        "time_max_ms": slowest,
                        "on_front": id(record) in on_front,
                        "options": json.dumps(record["options"], sort_keys=True),
                    }
                )
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=["result", "metric", "error", "time_ms", "time_min_ms", "time_max_ms", "on_front", "options"])
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out_dir / "pareto.csv", buffer.getvalue())
    atomic_write_text(out_dir / "pareto.json", json.dumps(rows, indent=2, sort_keys=True) + "\n")


def plot_fronts(out_dir, records, metric, *, renderer, title="", same=()):
    """One chart (PNG and SVG) with every technique's configurations and Pareto front for ``metric``; ``same``: the metrics equal to it, named in its title.

    ValueError where no record measured ``metric``: an empty chart is never written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    groups = fronts(records, metric)
    if not groups:
        raise ValueError(f"{metric}: no configuration measured it, so there is nothing to chart")
    figure = Figure(figsize=(7, 4.5), dpi=110)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for key, (group, front) in sorted(groups.items()):
        times = np.array([r["time_ms"]["wall"] for r in group])
        errors = [r["metrics"][metric] for r in group]
        low, high = np.array([spread(r) for r in group]).T
        points = axes.scatter(times, errors, alpha=0.35, s=18)
        axes.errorbar(times, errors, xerr=[times - low, high - times], fmt="none", ecolor=points.get_facecolor()[0][:3], alpha=0.35, lw=0.8)
        axes.plot([r["time_ms"]["wall"] for r in front], [r["metrics"][metric] for r in front], "-o", color=points.get_facecolor()[0][:3], label=key, ms=4)
        for r in front:
            axes.annotate(_label(r["options"], group), (r["time_ms"]["wall"], r["metrics"][metric]), fontsize=6, alpha=0.8, xytext=(3, 3), textcoords="offset points")
    axes.set_xscale("log")
    axes.set_xlabel(f"time per frame, ms (median; bars: fastest to slowest repeat)\nwall after ctx.finish() on {renderer}", fontsize=8)
    axes.set_ylabel(axis_label(metric))
    named = metric + "".join(f" (= {other})" for other in same)
    left_off = unresolved(records, metric)
    note = f"; {left_off} unresolved, not shown" if left_off else ""
    axes.set_title(f"{named} against time\nPareto fronts {title}{note}".strip(), fontsize=10)
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    stem = f"pareto_{metric}"
    for extension in ("png", "svg"):
        buffer = io.BytesIO()
        figure.savefig(buffer, format=extension)
        atomic_write_bytes(out_dir / f"{stem}.{extension}", buffer.getvalue())
    return stem


def remove_other_charts(out_dir, stems):
    """Remove the ``pareto_*`` charts not among ``stems``: those of an earlier sweep's metrics would contradict pareto.csv."""
    for path in [*out_dir.glob("pareto_*.png"), *out_dir.glob("pareto_*.svg")]:
        if path.stem not in stems:
            path.unlink(missing_ok=True)


def _label(options, group):
    """The options that vary within the group, e.g. ``size=1024``."""
    varying = [k for k in options if len({json.dumps(r["options"].get(k)) for r in group}) > 1]
    return ", ".join(f"{k}={options[k]}" for k in varying)
