"""index.html: one static page that shows a report folder to a person.

The page lists the scene, resolution, GL renderer and seed; a summary table
of every technique, with a note for each scene light a technique leaves
unshadowed; per result its preview PNGs side by side (the technique's image,
the truth, the error maps, the d map, and any other preview of that result)
with a table of all its metrics and timings; an "accuracy vs time" section
where a sweep left its ``pareto_<metric>.png`` charts in the folder; the
reference results (truth, G-buffer); the settings the run chose where
neither the scene file nor an option did (the scene's defaults and what
the passes derived, metrics.json's ``notes`` and ``derived``); and a
glossary of the metrics the page shows, one line per family, from the
metric catalogue (:mod:`hybrid.core.metrics`).

Previews are matched to results by file name, following hybrid.report's
naming: the result key with ``:`` replaced by ``-`` is the file stem, so
``shadow_map-sun.d.png`` is the ``d`` preview of ``shadow_map:sun``;
``shadow_map.png`` is the image of technique ``shadow_map``, shared by all
its lights; ``ssao.png`` is the image of result ``ssao``. A preview that
matches no result is still shown, under "Other previews". A small frame's
maps are drawn at a whole zoom (recorded in their PNGs); the images beside
them, written pixel for pixel, are shown at that zoom too, so that a pixel
is the same size in every panel. A map's key is not in its pixels: its PNG
carries it as text (:func:`hybrid.report.previews.read_legend`, the crops'
captions), and the page writes it beneath the map: a class map's classes
with their colour, share and count, a heat map's colour bar with its scale
and ticks, what the grey pixels are.

This module decides what the page shows: which previews belong to which
result, their captions and sizes, the formatted metric values, the notes.
The Jinja2 templates in ``templates/`` decide how it looks:
``index.html.j2`` is the page, ``macros.html.j2`` the pieces it repeats
(a figure, a result, a metrics table), ``style.css`` its inline style
sheet. The templates autoescape every value, so everything taken from data
is HTML-escaped, and file links go through the ``url`` filter, so every link
is percent-encoded. The page is static: inline CSS, no script, no network,
relative links only. It is written atomically, like every report file.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from fnmatch import fnmatch
from pathlib import Path
from urllib.parse import quote

from jinja2 import Environment, PackageLoader, StrictUndefined
from PIL import Image, UnidentifiedImageError

from hybrid.core import names as names_  # `names` is a parameter name here
from hybrid.core.metrics import CATALOGUE, D_UNIT, INTERVAL, MORE_SAMPLES, Metric, find
from hybrid.report.atomic import atomic_write_text
from hybrid.report.crops import CAPTIONS_TEXT
from hybrid.report.penumbra_plot import PENUMBRA_PNG
from hybrid.report.previews import ZOOM_TEXT, read_legend
from hybrid.report.ranking import TECHNIQUE, costs, rank, role
from hybrid.report.units import is_d, is_fraction

HTML_NAME = "index.html"
PARETO_PATTERN = "pareto_*.png"  # one chart per error metric, written by `hybrid sweep` (with an .svg twin)
PARETO_DATA = ("pareto.csv", "pareto.json")
LINKED_FILES = ("metrics.json", "report.exr")

# Previews of a result, in page order, with their captions; other kinds follow, by name.
KIND_CAPTIONS = {
    "image": "image",
    "truth": "truth",
    "error_class": "error classes",
    "partial_class": "judged as soft: partial darkening and partial light the 0.5 threshold does not count",
    "abs_error": "absolute error, |technique − truth|",
    "error": "signed error, technique − truth",
    "crops": "largest error clusters, enlarged",
    "d": f"d: {D_UNIT}",
    "split": "split each pixel reads: cascade, cube face or hemisphere",
    "count": "shadow-volume count",
    "regions": "regions the AO metrics are split by",
    "stderr": "truth's standard error",
}
# Kinds written pixel for pixel; every other preview with a map records the zoom it was drawn at.
IMAGE_KINDS = frozenset({"image", "truth"})

#: Groups of a result's metrics table, in page order: (heading, does a metric name belong).
METRIC_GROUPS = (
    ("error", lambda n: n.startswith(("misclassified", "false_", "edge_aliasing", "bias_", "light_bleeding", "field_", "partial_", "mae", "rmse",
                                      "mean_error", "max_error", "large_error", "ssim", "flip", "flicker", "path_", "definitional"))),
    ("sampling error d", lambda n: n == "d" or n.startswith("d_")),
    ("cost", lambda n: n.startswith(("rays", "samples", "pilot", "memory", "setup", "build", "stderr"))),
    ("where", lambda n: True),  # receivers, region shares, exclusions: what the errors are shares of
)
#: Keys derived from a metric (hybrid.core.metrics.find): the glossary names them once per family.
DERIVED = (INTERVAL, MORE_SAMPLES)

# One environment for the process: it caches the compiled templates.
TEMPLATES = Environment(
    loader=PackageLoader("hybrid.report", "templates"),
    autoescape=True,  # scene, result and option names, and a renderer string, are data: any of them may hold markup
    undefined=StrictUndefined,  # a misspelt field fails the page instead of leaving a blank
    trim_blocks=True,
    lstrip_blocks=True,
)
TEMPLATES.filters["url"] = lambda name: quote(name, safe="")  # a file of the report folder as a relative link


@dataclass(frozen=True)
class Legend:
    """A map's key beneath it, from its PNG's text: a title; rows of (CSS colour or "", text); a colour bar's gradient and ticks; notes.

    ``ticks`` are (left in %, CSS transform, text): the end ticks are kept inside the bar.
    """

    title: str
    rows: list[tuple[str, str]]
    gradient: str = ""
    ticks: list[tuple[str, str, str]] = ()
    notes: list[str] = ()


@dataclass(frozen=True)
class Figure:
    """A PNG of the report folder as the page shows it, linked to itself; ``width`` and ``height`` are its displayed size; ``legend`` its key, if it has one."""

    name: str
    caption: str
    alt: str
    width: int
    height: int
    legend: Legend | None = None


@dataclass(frozen=True)
class GlanceMap:
    """A technique's error-class map in "At a glance", linked to its card: ``map_width`` is its map part, shown without the legend beside it."""

    anchor: str
    figure: Figure
    map_width: int


@dataclass(frozen=True)
class SummaryRow:
    """A technique result's line of an effect's table, linked to its card: its place ("" where not ranked) and cells."""

    place: str
    key: str
    anchor: str
    cells: list[str]  # the headline, its interval, then the effect's further metrics ("" where the result has none)
    wall: str


@dataclass(frozen=True)
class SummaryTable:
    """One effect's ranked table (:mod:`hybrid.report.ranking`) and the sentence that answers it."""

    title: str
    columns: list[str]
    rows: list[SummaryRow]
    verdict: str


@dataclass(frozen=True)
class Summary:
    """The summary: a ranked table per effect, the costs outside the techniques, and notes beneath."""

    tables: list[SummaryTable]
    costs: list[tuple[str, str, str]]  # (result, what, ms)
    notes: list[str]  # the scene lights a technique does not shadow


@dataclass(frozen=True)
class MetricGroup:
    """One heading of a metrics table: its (name, formatted value) rows and, for times, how they were measured."""

    heading: str
    rows: list[tuple[str, str]]
    note: str | None = None


@dataclass(frozen=True)
class ResultCard:
    """A result's section: its options as (name, value) text, its previews in page order, its metrics table."""

    key: str
    anchor: str
    options: list[tuple[str, str]]
    figures: list[Figure]
    table: list[MetricGroup]


def write_html_report(out_dir: str | os.PathLike, document: Mapping, previews: Iterable[str | os.PathLike], *, report_dir: str | os.PathLike | None = None) -> Path:
    """Write ``index.html`` into ``out_dir`` for a metrics.json ``document``; returns its path.

    ``previews`` are the preview PNGs of the report, files in ``report_dir``
    (default ``out_dir``; their names are what matters; all of the folder's
    ``*.png`` will do), where its other files are too. Pareto files are
    looked up in ``out_dir`` itself: a sweep stages its charts and the page
    apart from the report they join.
    """
    out = Path(out_dir)
    path = out / HTML_NAME
    atomic_write_text(path, render_page(Path(report_dir or out), document, [Path(p).name for p in previews], charts=out))
    return path


def render_page(out: Path, document: Mapping, names: list[str], *, charts: Path | None = None) -> str:
    """The whole page as a string: the report's files and previews in ``out``, a sweep's charts in ``charts`` (default ``out``)."""
    results = document["results"]
    previews = [name for name in names if not fnmatch(name, PARETO_PATTERN) and name != PENUMBRA_PNG]
    groups, unmatched = group_previews(results, previews)
    techniques = [key for key in results if role(key, results[key]) == TECHNIQUE]
    references = [key for key in results if key not in techniques]
    anchors = {key: f"result-{index}" for index, key in enumerate(results)}
    zoom = _frame_zoom(out, previews)
    cards = {
        key: _result(out, key, results[key], _with_truth(key, results[key], groups[key], previews), anchors[key], zoom)
        for key in results
    }
    figures, data = _pareto(charts or out)
    return TEMPLATES.get_template("index.html.j2").render(
        title=f"hybrid report: {document['scene']}",
        facts=_facts(document),
        files=[name for name in LINKED_FILES if (out / name).is_file()],
        summary=_summary(document, techniques, anchors),
        glance=_glance(out, document, techniques, groups, anchors, zoom),
        pareto_charts=figures,
        pareto_data=data,
        penumbra=_penumbra(out),
        techniques=[cards[key] for key in techniques],
        references=[cards[key] for key in references],
        others=[_figure(out, name, name, name) for name in unmatched],
        settings=[("default", note) for note in document.get("notes", [])] + [("derived", text) for text in document.get("derived", [])],
        glossary=_glossary(results),
    )


def group_previews(results: Iterable[str], names: Iterable[str]) -> tuple[dict[str, dict[str, str]], list[str]]:
    """Match preview file names to results: ``({key: {kind: name}}, unmatched names)``.

    ``kind`` is ``image`` for a result's (or its technique's) image, else the
    part of the file name after the result's stem, e.g. ``error_class``.
    """
    keys = list(results)
    stems = {names_.file_stem(key): key for key in keys}
    by_technique: dict[str, list[str]] = {}
    for key in keys:
        parsed = names_.parse(key)
        if parsed.light is not None:
            by_technique.setdefault(parsed.subject, []).append(key)
    groups: dict[str, dict[str, str]] = {key: {} for key in keys}
    unmatched = []
    for name in sorted(names):
        stem = name.removesuffix(".png")
        if stem in by_technique:
            for key in by_technique[stem]:
                groups[key]["image"] = name
        elif stem in stems:
            groups[stems[stem]]["image"] = name
        elif (owner := _longest_stem(stem, stems)) is not None:
            groups[stems[owner]][stem[len(owner) + 1 :]] = name
        else:
            unmatched.append(name)
    return groups, unmatched


def format_metric(name: str, value) -> str:
    """A metric value as text: fractions as %, d statistics to 3 significant digits; None as a dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "—" if math.isnan(value) else ("∞" if value > 0 else "−∞")
        if is_fraction(name):
            return f"{100.0 * value:.2f} %"
        if is_d(name):
            return f"{value:.3g}"
        return f"{value:,.0f}" if abs(value) >= 1e4 else f"{value:.4g}"
    if isinstance(value, list | tuple):
        return ", ".join(format_metric(name, item) for item in value) or "none"
    return str(value)


def metric_group(name: str) -> str:
    """The heading of the metrics-table group ``name`` belongs to (:data:`METRIC_GROUPS`)."""
    return next(heading for heading, belongs in METRIC_GROUPS if belongs(name))


def _longest_stem(stem: str, stems: Mapping[str, str]) -> str | None:
    """The longest result stem that ``stem`` extends with ``.KIND``, or None."""
    owners = [s for s in stems if stem.startswith(s + ".")]
    return max(owners, key=len, default=None)


def _with_truth(key: str, result: Mapping, previews: Mapping[str, str], names: list[str]) -> Mapping[str, str]:
    """A result's previews and, as kind ``truth``, the image of the truth it is measured against where the folder has it."""
    truth = _truth_subject(key, result)
    image = f"{truth}.png"  # an image is named by its subject, as hybrid.report.write names it
    return {**previews, "truth": image} if truth is not None and image in names else previews


def _truth_subject(key: str, result: Mapping) -> str | None:
    """The truth a technique is measured against: its ``truth`` option, else the shadow truth of a per-light result.

    The option names a subject, not a result: every AO definition's truth
    (``truth.ao.cosine``) reports to the one result ``truth.ao``.
    """
    if role(key, result) != TECHNIQUE:
        return None
    named = result.get("options", {}).get("truth")
    if isinstance(named, str):
        return named
    return names_.TRUTH if names_.parse(key).light is not None else None


# -- the page's parts, as the templates take them ------------------------------


def _facts(document: Mapping) -> list[tuple[str, str]]:
    """The header's (label, value) lines: what was rendered, on what, with which versions."""
    versions = document.get("versions", {})
    width, height = document["resolution"]
    return [
        ("scene", str(document["scene"])),
        ("resolution", f"{width} × {height} px"),
        ("renderer", str(versions.get("gl_renderer", "unknown"))),
        ("seed", str(document["seed"])),
        ("versions", ", ".join(f"{k} {v}" for k, v in sorted(versions.items()) if k != "gl_renderer")),
    ]


def _summary(document: Mapping, techniques: list[str], anchors: Mapping[str, str]) -> Summary | None:
    """The ranked tables of :func:`hybrid.report.ranking.rank`, the costs, the notes; None without techniques."""
    if not techniques:
        return None
    tables = [
        SummaryTable(
            f"{table.title}: ranked by {table.metric}",
            table.columns,
            [_summary_row(table, row, place, anchors) for place, row in enumerate(table.rows, 1)],
            table.verdict,
        )
        for table in rank(document)
    ]
    spent = [(cost.key, cost.what, _ms(cost.ms)) for cost in costs(document)]
    return Summary(tables, spent, _unshadowed_light_notes(document.get("lights", []), document["results"], techniques))


def _summary_row(table, row, place: int, anchors: Mapping[str, str]) -> SummaryRow:
    return SummaryRow(str(place) if row.value is not None else "", row.key, anchors[row.key], table.cells(row), _ms(row.wall_ms))


def _unshadowed_light_notes(lights: list[Mapping], results: Mapping, techniques: list[str]) -> list[str]:
    """A line for each scene light that a technique with per-light results has none for.

    A technique without per-light results (AO) shadows no light by design,
    so it gets no note; nor does a document without ``lights`` (a report
    written before metrics.json had them).
    """
    shadowed: dict[str, set[str]] = {}
    kinds: dict[str, tuple[str, ...]] = {}
    for key in techniques:
        parsed = names_.parse(key)
        if parsed.light is not None:
            shadowed.setdefault(parsed.subject, set()).add(parsed.light)
            kinds[parsed.subject] = tuple(results[key].get("light_kinds", ()))
    return [
        _unshadowed_light_note(technique, light, kinds[technique])
        for technique, lit in shadowed.items()
        for light in lights
        if light["name"] not in lit
    ]


def _unshadowed_light_note(technique: str, light: Mapping, kinds: tuple[str, ...]) -> str:
    """Why ``technique`` has no result for ``light``, where the light kinds it supports (metrics.json's ``light_kinds``) say so."""
    if light["kind"] in kinds or not kinds:  # no reason known: the technique's kinds are unknown, or include this one
        return f"{technique} does not shadow light '{light['name']}' ({light['kind']})"
    return f"{technique} does not shadow the {light['kind']} light '{light['name']}': it supports {', '.join(kinds)} lights"


def _glance(
    out: Path, document: Mapping, techniques: list[str], groups: Mapping, anchors: Mapping[str, str], zoom: int
) -> list[GlanceMap]:
    """Every technique's error-class map, to be shown side by side at its own pixels (the legend is in the technique's section)."""
    maps = []
    for key in techniques:
        name = groups[key].get("error_class")
        if name is None:
            continue
        share = document["results"][key]["metrics"].get("misclassified")
        caption = f"{key}: {format_metric('misclassified', share)} misclassified" if share is not None else key
        maps.append(GlanceMap(anchors[key], _figure(out, name, caption, f"error classes of {key}"), document["resolution"][0] * zoom))
    return maps


def _pareto(out: Path) -> tuple[list[Figure], list[str]]:
    """A sweep's charts, and the files to link beside them: each chart's SVG twin and the front's data."""
    charts = sorted(path.name for path in out.glob(PARETO_PATTERN))
    caption = "error against wall time of each configuration; the line is the front no other configuration beats on both"
    figures = [
        _figure(out, name, f"{name.removeprefix('pareto_').removesuffix('.png')}: {caption}", "Pareto chart of accuracy against time")
        for name in charts
    ]
    vectors = [name.replace(".png", ".svg") for name in charts]
    return figures, [name for name in [*vectors, *PARETO_DATA] if (out / name).is_file()]


def _penumbra(out: Path) -> Figure | None:
    if not (out / PENUMBRA_PNG).is_file():
        return None
    caption = "10-90% penumbra width of each round blocker's soft shadow against its height; the dashed line is the similar-triangles prediction"
    return _figure(out, PENUMBRA_PNG, caption, "penumbra width against blocker height")


def _result(out: Path, key: str, result: Mapping, previews: Mapping[str, str], anchor: str, zoom: int) -> ResultCard:
    """One result's card: its options, its previews ``{kind: file name}`` in page order, its metrics table."""
    figures = []
    for kind in sorted(previews, key=_kind_order):
        caption = KIND_CAPTIONS.get(kind, kind)
        # A map is drawn at the zoom of a small frame; an image beside it is shown at that zoom too, so their pixels line up.
        figures.append(_figure(out, previews[kind], caption, f"{key}: {caption}", zoom if kind in IMAGE_KINDS else 1))
    options = [(name, _option_value(value)) for name, value in _flatten(result.get("options", {}))]
    return ResultCard(key, anchor, options, figures, _metrics_table(result))


def _kind_order(kind: str) -> tuple[int, str]:
    """A preview's place among its result's: :data:`KIND_CAPTIONS`' order, then other kinds by name."""
    order = list(KIND_CAPTIONS)
    return (order.index(kind) if kind in KIND_CAPTIONS else len(order), kind)


def _option_value(value) -> str:
    """An option as it was given: strings bare, everything else as JSON (``true``, ``2048``, ``[1, 2]``)."""
    return value if isinstance(value, str) else json.dumps(value, default=str)


def _flatten(mapping: Mapping, prefix: str = "") -> list[tuple[str, object]]:
    """``{"a": {"b": 1}}`` -> ``[("a.b", 1)]``, sorted by name."""
    flat = []
    for name, value in sorted(mapping.items()):
        if isinstance(value, Mapping):
            flat += _flatten(value, f"{prefix}{name}.")
        else:
            flat.append((f"{prefix}{name}", value))
    return flat


def _metrics_table(result: Mapping) -> list[MetricGroup]:
    """Every metric under its :data:`METRIC_GROUPS` heading, the times under "cost"; headings without a row left out."""
    rows: dict[str, list[tuple[str, str]]] = {heading: [] for heading, _ in METRIC_GROUPS}
    for name, value in sorted(result["metrics"].items()):
        rows[metric_group(name)].append((name, format_metric(name, value)))
    time_ms = result["time_ms"]
    rows["cost"] += _time_rows(time_ms)
    source = f"timing: {time_ms['source']}" if "source" in time_ms else None
    groups = [MetricGroup(heading, lines, source if heading == "cost" else None) for heading, lines in rows.items()]
    return [group for group in groups if group.rows or group.note]


def _time_rows(time_ms: Mapping) -> list[tuple[str, str]]:
    """Rows for wall, cpu and gpu time, the wall time's spread over the repeats, and the repeat count."""
    rows = [(f"{kind} time", _ms(time_ms[kind])) for kind in ("wall", "cpu", "gpu") if kind in time_ms]
    if "wall_min" in time_ms and "wall_max" in time_ms:
        rows.append(("wall time, fastest to slowest repeat", f"{_ms(time_ms['wall_min'])} to {_ms(time_ms['wall_max'])}"))
    if "repeats" in time_ms:
        rows.append(("timed repeats", str(time_ms["repeats"])))
    return rows


def _glossary(results: Mapping) -> list[tuple[str, str]]:
    """The meaning of every metric the page shows, one line per family (:mod:`hybrid.core.metrics`), in the catalogue's order."""
    shown: dict[str, set[str]] = {}
    for name in {name for result in results.values() for name in result["metrics"]}:
        metric = find(name)
        if metric is not None:
            shown.setdefault(metric.root, set()).add(name)
    return [(root, _gloss(CATALOGUE[root], shown[root])) for root in CATALOGUE if root in shown]


def _gloss(metric: Metric, shown: set[str]) -> str:
    """A family's line: its definition, unit, which way is better and region; then the members the page shows, with their regions."""
    better = f"{metric.better} is better" if metric.better else ""
    if metric.is_share:  # a share's definition continues "share of <region>" (hybrid.core.metrics)
        head = f"share of {metric.region} {metric.definition}" + (f" ({better})" if better else "")
    else:
        head = f"{metric.definition} ({metric.unit}, over {metric.region}" + (f"; {better})" if better else ")")
    order = {name: index for index, name in enumerate(CATALOGUE)}
    members = sorted((name for name in shown - {metric.name} if not name.endswith(DERIVED)), key=lambda name: (order.get(name, len(order)), name))
    regions = "".join(f"; {name}: over {find(name).region}" for name in members)
    derived = "".join(f"; {metric.name}{suffix}: {find(metric.name + suffix).definition}" for suffix in DERIVED if any(n.endswith(suffix) for n in shown))
    return f"{head}{regions}{derived}"


# -- images ---------------------------------------------------------------------


def _figure(out: Path, name: str, caption: str, alt: str, zoom: int = 1) -> Figure:
    """A PNG of the folder shown ``zoom`` times its size (a whole factor: the CSS keeps every pixel square), with the key its text holds."""
    width, height, text = _png_header(out / name)
    return Figure(name, caption, alt, width * zoom, height * zoom, _legend(text))


def _legend(text: Mapping[str, str]) -> Legend | None:
    """The key a preview's PNG text holds (a map's ``Legend``, the crops' ``Captions``), as the page shows it; None without one."""
    if CAPTIONS_TEXT in text:
        return Legend("", [("", caption) for caption in json.loads(text[CAPTIONS_TEXT])])
    legend = read_legend(text)
    if legend is None:
        return None
    if legend["kind"] == "classes":
        return Legend(legend["title"], [(entry["colour"], entry["text"]) for entry in legend["entries"]])
    colours = legend["colours"]
    stops = ", ".join(f"{colour} {100.0 * i / (len(colours) - 1):.4g}%" for i, colour in enumerate(colours))
    ticks = [(f"{100.0 * position:.4g}", _tick_shift(position), label) for position, label in legend["ticks"]]
    scale = f"{legend['scale']} scale, {format_metric('', legend['low'])} to {format_metric('', legend['high'])}"
    beyond = {"min": "; values below it in its first colour", "max": "; values above it in its last colour",
              "both": "; values beyond it in its end colours"}.get(legend["beyond"], "")  # fmt: skip
    return Legend(legend["label"], [], f"linear-gradient(to right, {stops})", ticks, [scale + beyond, legend["grey"]])


def _tick_shift(position: float) -> str:
    """The CSS transform that centres a tick's label on it, or keeps an end tick's label inside the bar."""
    return "none" if position < 0.06 else "translateX(-100%)" if position > 0.94 else "translateX(-50%)"


def _frame_zoom(out: Path, names: list[str]) -> int:
    """The zoom the report's maps were drawn at, as their PNGs record it; 1 without a map.

    Every map of a report is of the one frame, so all record the same zoom
    (hybrid.report.previews.map_zoom of its width). It is read, not
    recomputed, so the page always matches the files it shows.
    """
    return max((int(_png_header(out / name)[2].get(ZOOM_TEXT, 1)) for name in names), default=1)


def _png_header(path: Path) -> tuple[int, int, dict[str, str]]:
    """A PNG's (width, height, text): its size and the text chunks before its pixels, where previews write theirs; the pixels are not decoded."""
    try:
        with Image.open(path) as image:
            if image.format == "PNG":
                return (*image.size, {key: value for key, value in image.info.items() if isinstance(value, str)})
    except UnidentifiedImageError:
        pass
    raise ValueError(f"{path}: not a PNG file")


def _ms(value) -> str:
    if value is None:
        return "—"
    return f"{value:.3g} ms" if abs(value) < 1000 else f"{value:,.0f} ms"
