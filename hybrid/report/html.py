"""index.html: one static page that shows a report folder to a person.

The page lists the scene, resolution, GL renderer and seed; a summary table
of every technique; per result its preview PNGs side by side (the
technique's image, the truth, the error map, the d map, and any other
preview of that result) with a table of all its metrics and timings; an
"accuracy vs time" section where a sweep left its ``pareto_<metric>.png`` charts
in the folder; and the reference results (truth, G-buffer).

Previews are matched to results by file name, following hybrid.report's
naming: the result key with ``:`` replaced by ``-`` is the file stem, so
``shadow_map-sun.d.png`` is the ``d`` preview of ``shadow_map:sun``;
``shadow_map.png`` is the image of technique ``shadow_map``, shared by all
its lights; ``ssao.png`` is the image of result ``ssao``. A preview that
matches no result is still shown, under "Other previews".

The page is static: inline CSS, no script, no network, relative links only.
Everything taken from data is HTML-escaped and every link is percent-encoded.
It is written atomically, like every report file.
"""

from __future__ import annotations

import html
from fnmatch import fnmatch
import json
import math
import os
import re
import struct
from collections.abc import Iterable, Mapping
from pathlib import Path
from urllib.parse import quote

from hybrid import names as names_  # `names` is a parameter name here
from hybrid.report.atomic import atomic_write_text
from hybrid.report.penumbra_plot import PENUMBRA_PNG

HTML_NAME = "index.html"
PARETO_PATTERN = "pareto_*.png"  # one chart per error metric, written by `hybrid sweep` (with an .svg twin)
PARETO_DATA = ("pareto.csv", "pareto.json")
LINKED_FILES = ("metrics.json", "report.exr")
REFERENCE_PREFIXES = ("truth", "gbuffer")  # results that are truth, not techniques

# Previews of a result, in page order, with their captions; other kinds follow.
KIND_CAPTIONS = {
    "image": "image",
    "truth": "truth",
    "error_class": "error classes",
    "d": "d: shadow-map texel size in screen pixels",
}
SUMMARY_METRICS = ("misclassified", "edge_aliasing", "bias_error", "d_median", "mae", "rmse")
FRACTION_METRICS = frozenset(
    {"false_shadow", "false_light", "edge_aliasing", "bias_error", "misclassified", "d_masked", "primary_agreement"}
)
FRACTION_SUFFIXES = ("_fraction", "_above_1", "_dominated")

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: Groups of a result's metrics table, in page order: (heading, does a metric name belong).
METRIC_GROUPS = (
    ("error", lambda n: n.startswith(("misclassified", "false_", "edge_aliasing", "bias_error", "light_bleeding", "mae", "rmse",
                                      "mean_error", "max_error", "large_error", "ssim", "flip", "flicker", "path_", "definitional"))),
    ("sampling error d", lambda n: n == "d" or n.startswith("d_")),
    ("cost", lambda n: n.startswith(("rays", "samples", "pilot", "memory", "setup", "build", "stderr"))),
    ("where", lambda n: True),  # receivers, region shares, exclusions: what the errors are shares of
)
#: One line per metric family, shown in the page's glossary where the page has one of its metrics (docs/design.md, *Metrics*, has the formulas).
GLOSSARY = {
    "misclassified": "share of receivers whose binary visibility differs from the truth (edge_aliasing + bias_error); misclassified_pixels counts them",
    "edge_aliasing": "misclassified receivers within edge_width pixels of a truth shadow boundary",
    "bias_error": "misclassified receivers away from every boundary: acne (false shadow) or a leak (false light)",
    "light_bleeding": "false light inside a shadow, away from its edges: a filterable map's bleeding between casters",
    "mae": "mean absolute error against the truth (AO, soft shadows: the truth's noise taken out, with a 95% interval)",
    "rmse": "root-mean-square error against the truth (as mae)",
    "mean_error": "signed mean error: > 0 too bright (too little occlusion or shadow)",
    "large_error": "share of receivers off by more than 0.05 (transmittance)",
    "ssim": "structural similarity of the technique's values to the truth's (1: the same structure)",
    "flip": "FLIP perceptual difference of the shaded previews (0: indistinguishable)",
    "d_median": "median sampling-error metric d: shadow-map texel size in screen pixels (> 1: under-sampled)",
    "flicker_total": "along the camera path: summed share of receivers whose visibility changed between frames",
    "receivers": "pixels the light can reach and the G-buffer check confirmed: what shares are of",
    "excluded_primary_disagreement": "receivers left out where Embree's primary hit disagrees with the G-buffer",
}

STYLE = """
:root { color-scheme: light; --ink: #1d2430; --muted: #5d6878; --line: #dde2ea; --panel: #f5f7fa; --accent: #2456a6; }
* { box-sizing: border-box; }
body { margin: 0; font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       color: var(--ink); background: #fff; }
header { background: var(--panel); border-bottom: 1px solid var(--line); }
header > div, main { max-width: 1360px; margin: 0 auto; padding: 18px 28px; }
h1 { font-size: 24px; margin: 0 0 10px; }
h2 { font-size: 20px; margin: 32px 0 12px; padding-bottom: 4px; border-bottom: 2px solid var(--line); }
main > h2:first-child { margin-top: 8px; }
h3 { font-size: 17px; margin: 0 0 10px; font-family: ui-monospace, "DejaVu Sans Mono", monospace; }
a { color: var(--accent); }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 18px; margin: 0; }
dl.facts dt { color: var(--muted); }
dl.facts dd { margin: 0; }
p.note { color: var(--muted); margin: 6px 0 0; font-size: 13px; }
table { border-collapse: collapse; font-size: 13.5px; }
th, td { padding: 3px 10px; border-bottom: 1px solid var(--line); text-align: left; vertical-align: top; }
th { background: var(--panel); font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.source { color: var(--muted); font-size: 12px; }
section.result { border: 1px solid var(--line); border-radius: 8px; padding: 16px; margin: 0 0 20px; }
.result-body { display: grid; grid-template-columns: minmax(0, 1fr) 360px; gap: 20px; align-items: start; }
/* Every image at its own size, never resampled (a map's pixel is a pixel); a figure wider than the page scrolls inside itself. */
.figures, .glance { display: flex; flex-wrap: wrap; gap: 14px; align-items: flex-start; }
figure { margin: 0; max-width: 100%; overflow-x: auto; }
figure img { display: block; max-width: none; height: auto; image-rendering: pixelated; border: 1px solid var(--line); background: var(--panel); }
.map-only { overflow: hidden; }  /* an error map's left part: the map itself, without its legend */
.scroll { max-width: 100%; overflow-x: auto; }
figcaption { font-size: 13px; color: var(--muted); margin-top: 3px; }
p.options { font-size: 12.5px; color: var(--muted); margin: 0 0 12px; display: flex; flex-wrap: wrap; gap: 4px; }
p.options code { background: var(--panel); border-radius: 3px; padding: 0 4px; margin-right: 4px; white-space: nowrap; }
.charts { display: grid; grid-template-columns: repeat(auto-fill, minmax(420px, 1fr)); gap: 14px; }
@media (max-width: 1500px) { .result-body { grid-template-columns: minmax(0, 1fr); } }
"""


def write_html_report(out_dir: str | os.PathLike, document: Mapping, previews: Iterable[str | os.PathLike]) -> Path:
    """Write ``index.html`` into ``out_dir`` for a metrics.json ``document``; returns its path.

    ``previews`` are the preview PNGs of the report, files in ``out_dir``
    (their names are what matters; all of the folder's ``*.png`` will do).
    Pareto files are looked up in ``out_dir`` itself.
    """
    out = Path(out_dir)
    path = out / HTML_NAME
    atomic_write_text(path, render_page(out, document, [Path(p).name for p in previews]))
    return path


def render_page(out: Path, document: Mapping, names: list[str]) -> str:
    """The whole page as a string."""
    results = document["results"]
    groups, unmatched = group_previews(results, [name for name in names if not fnmatch(name, PARETO_PATTERN) and name != PENUMBRA_PNG])
    techniques = [key for key in results if not _is_reference(key)]
    references = [key for key in results if _is_reference(key)]
    anchors = {key: f"result-{index}" for index, key in enumerate(results)}
    body = [
        _summary(results, techniques, anchors),
        _glance(out, document, techniques, groups, anchors),
        _pareto(out),
        _penumbra(out),
        _section("Techniques", [_result(out, key, results, groups, anchors) for key in techniques]),
        _section("Reference", [_result(out, key, results, groups, anchors) for key in references]),
        _section("Other previews", [_figures(out, [(name, name, name) for name in unmatched])] if unmatched else []),
        _glossary(results),
    ]
    title = f"hybrid report: {document['scene']}"
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        '<link rel="icon" href="data:,">\n'  # no favicon request, so no console error for it
        f"<title>{_e(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
        f"{_header(out, document, title)}\n<main>\n{''.join(body)}</main>\n</body>\n</html>\n"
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
        if _is_fraction(name):
            return f"{100.0 * value:.2f} %"
        if name == "d" or name.startswith("d_"):
            return f"{value:.3g}"
        return f"{value:,.0f}" if abs(value) >= 1e4 else f"{value:.4g}"
    if isinstance(value, list | tuple):
        return ", ".join(format_metric(name, item) for item in value) or "none"
    return str(value)


def _longest_stem(stem: str, stems: Mapping[str, str]) -> str | None:
    """The longest result stem that ``stem`` extends with ``.KIND``, or None."""
    owners = [s for s in stems if stem.startswith(s + ".")]
    return max(owners, key=len, default=None)


def _is_reference(key: str) -> bool:
    return re.split(r"[:.]", key, maxsplit=1)[0] in REFERENCE_PREFIXES


def _is_fraction(name: str) -> bool:
    return name in FRACTION_METRICS or name.endswith(FRACTION_SUFFIXES)


def _truth_key(key: str, result: Mapping, results: Mapping) -> str | None:
    """The result a technique is measured against: its ``truth`` option, else ``truth:LIGHT``."""
    if _is_reference(key):
        return None
    named = result.get("options", {}).get("truth")
    if isinstance(named, str) and named in results:
        return named
    light = names_.parse(key).light
    candidate = names_.result_key(names_.TRUTH, light)
    return candidate if light is not None and candidate in results else None


def _header(out: Path, document: Mapping, title: str) -> str:
    versions = document.get("versions", {})
    width, height = document["resolution"]
    facts = [
        ("scene", _e(document["scene"])),
        ("resolution", f"{_e(width)} × {_e(height)} px"),
        ("renderer", _e(versions.get("gl_renderer", "unknown"))),
        ("seed", _e(document["seed"])),
        ("versions", _e(", ".join(f"{k} {v}" for k, v in sorted(versions.items()) if k != "gl_renderer"))),
    ]
    files = [_link(name) for name in LINKED_FILES if (out / name).is_file()]
    if files:
        facts.append(("files", ", ".join(files)))
    rows = "".join(f"<dt>{label}</dt><dd>{value}</dd>" for label, value in facts)
    return (
        f'<header><div>\n<h1>{_e(title)}</h1>\n<dl class="facts">{rows}</dl>\n'
        '<p class="note">Times are measured on the renderer above; compare them only with times from the same renderer.</p>\n'
        "</div></header>"
    )


def _summary(results: Mapping, techniques: list[str], anchors: Mapping[str, str]) -> str:
    if not techniques:
        return ""
    columns = [m for m in SUMMARY_METRICS if any(m in results[key]["metrics"] for key in techniques)]
    head = "".join(f"<th>{_e(name)}</th>" for name in ["result", *columns, "wall time"])
    rows = []
    for key in techniques:
        metrics = results[key]["metrics"]
        cells = "".join(
            f'<td class="num">{_e(format_metric(m, metrics[m])) if m in metrics else ""}</td>' for m in columns
        )
        wall = results[key]["time_ms"].get("wall")
        rows.append(
            f'<tr><td><a href="#{anchors[key]}">{_e(key)}</a></td>{cells}<td class="num">{_e(_ms(wall))}</td></tr>'
        )
    return _section("Summary", [f'<div class="scroll"><table><thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table></div>'])


def _glance(out: Path, document: Mapping, techniques: list[str], groups: Mapping, anchors: Mapping[str, str]) -> str:
    """Every technique's error map side by side, each at its own pixels (the legend is in the technique's section)."""
    from hybrid.report.previews import map_zoom

    width, height = document["resolution"]
    zoom = map_zoom(width)
    figures = []
    for key in techniques:
        name = groups[key].get("error_class")
        if name is None:
            continue
        share = document["results"][key]["metrics"].get("misclassified")
        caption = f"{key}: {format_metric('misclassified', share)} misclassified" if share is not None else key
        png_width, png_height = _image_size(out / name)
        figures.append(
            f'<figure><a href="#{anchors[key]}"><div class="map-only" style="width:{width * zoom + 2}px">'
            f'<img src="{_url(name)}" alt="{_e("error classes of " + key)}" width="{png_width}" height="{png_height}"></div></a>'
            f"<figcaption>{_e(caption)}</figcaption></figure>"
        )
    if not figures:
        return ""
    note = ('<p class="note">Where each technique is wrong, pixel for pixel: red false shadow (dark: bias, light: edge aliasing), '
            "blue false light, greys correct; each section below has the legend with every class's share of receivers.</p>")  # fmt: skip
    return _section("At a glance", [note, f'<div class="glance">{"".join(figures)}</div>'])


def _pareto(out: Path) -> str:
    charts = sorted(path.name for path in out.glob(PARETO_PATTERN))
    data = [name for name in PARETO_DATA if (out / name).is_file()]
    if not charts and not data:
        return ""
    caption = "error against wall time of each configuration; the line is the front no other configuration beats on both"
    figures = [_figure(out, name, f"{name.removeprefix('pareto_').removesuffix('.png')}: {caption}", "Pareto chart of accuracy against time") for name in charts]
    parts = [f'<div class="charts">{"".join(figures)}</div>'] if figures else []
    vectors = [name.replace(".png", ".svg") for name in charts if (out / name.replace(".png", ".svg")).is_file()]
    links = [_link(name) for name in [*vectors, *data]]
    if links:
        parts.append(f'<p>Data: {", ".join(links)}</p>')
    return _section("Accuracy vs time", parts)


def _penumbra(out: Path) -> str:
    if not (out / PENUMBRA_PNG).is_file():
        return ""
    caption = "10-90% penumbra width of each round blocker's soft shadow against its height; the dashed line is the similar-triangles prediction"
    return _section("Penumbra width", [f'<div class="charts">{_figure(out, PENUMBRA_PNG, caption, "penumbra width against blocker height")}</div>'])


def _result(out: Path, key: str, results: Mapping, groups: Mapping, anchors: Mapping[str, str]) -> str:
    result = results[key]
    previews = dict(groups[key])
    truth = _truth_key(key, result, results)
    if truth is not None and "image" in groups[truth]:
        previews["truth"] = groups[truth]["image"]
    order = [*KIND_CAPTIONS, *sorted(set(previews) - set(KIND_CAPTIONS))]
    captions = {kind: KIND_CAPTIONS.get(kind, kind) for kind in order}
    figures = [(previews[kind], captions[kind], f"{captions[kind]} of {key}") for kind in order if kind in previews]
    options = _options(result.get("options", {}))
    return (
        f'<section class="result" id="{anchors[key]}">\n<h3>{_e(key)}</h3>\n{options}'
        f'<div class="result-body">{_figures(out, figures)}{_metrics_table(result)}</div>\n</section>\n'
    )


def _options(options: Mapping) -> str:
    flat = _flatten(options)
    if not flat:
        return ""
    chips = "".join(f"<code>{_e(name)}={_e(_option_value(value))}</code>" for name, value in flat)
    return f'<p class="options">options: {chips}</p>\n'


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


def metric_group(name: str) -> str:
    """The heading of the metrics-table group ``name`` belongs to (:data:`METRIC_GROUPS`)."""
    return next(heading for heading, belongs in METRIC_GROUPS if belongs(name))


def _metrics_table(result: Mapping) -> str:
    grouped: dict[str, list[str]] = {heading: [] for heading, _ in METRIC_GROUPS}
    for name, value in sorted(result["metrics"].items()):
        grouped[metric_group(name)].append(f'<tr><td>{_e(name)}</td><td class="num">{_e(format_metric(name, value))}</td></tr>')
    grouped["cost"] += _time_rows(result["time_ms"])
    rows = [f'<tr><th colspan="2">{_e(heading)}</th></tr>{"".join(lines)}' for heading, lines in grouped.items() if lines]
    return f"<table><tbody>{''.join(rows)}</tbody></table>"


def _glossary(results: Mapping) -> str:
    """The meaning of every metric family the page shows."""
    shown = {name for result in results.values() for name in result["metrics"]}
    entries = [f"<dt><code>{_e(name)}</code></dt><dd>{_e(text)}</dd>" for name, text in GLOSSARY.items() if any(m == name or m.startswith(name + "_") for m in shown)]
    if not entries:
        return ""
    note = '<p class="note">Formulas, regions and units: docs/design.md, section <em>Metrics</em>, in the hybrid repository.</p>'
    return _section("Glossary", [f'<dl class="facts">{"".join(entries)}</dl>{note}'])


def _time_rows(time_ms: Mapping) -> list[str]:
    """Rows for wall, cpu and gpu time, the repeat count and the label saying how time was measured."""
    rows = []
    for kind in ("wall", "cpu", "gpu"):
        if kind in time_ms:
            rows.append(f'<tr><td>{kind} time</td><td class="num">{_e(_ms(time_ms[kind]))}</td></tr>')
    if "repeats" in time_ms:
        rows.append(f'<tr><td>timed repeats</td><td class="num">{_e(time_ms["repeats"])}</td></tr>')
    if "source" in time_ms:
        rows.append(f'<tr><td colspan="2" class="source">timing: {_e(time_ms["source"])}</td></tr>')
    return rows


def _figures(out: Path, figures: list[tuple[str, str, str]]) -> str:
    """Figures side by side, from (file name, caption, alt text)."""
    if not figures:
        return "<div></div>"
    return f'<div class="figures">{"".join(_figure(out, *figure) for figure in figures)}</div>'


def _figure(out: Path, name: str, caption: str, alt: str) -> str:
    """A linked image (opening it at full size) with its caption; alt text and size always set."""
    width, height = _image_size(out / name)
    return (
        f'<figure><a href="{_url(name)}"><img src="{_url(name)}" alt="{_e(alt)}" '
        f'width="{width}" height="{height}"></a><figcaption>{_e(caption)}</figcaption></figure>'
    )


def _image_size(path: Path) -> tuple[int, int]:
    """(width, height) in pixels of a PNG, from its header."""
    with open(path, "rb") as handle:
        header = handle.read(24)
    if header[:8] != PNG_SIGNATURE or header[12:16] != b"IHDR":
        raise ValueError(f"{path}: not a PNG file")
    return struct.unpack(">II", header[16:24])


def _section(title: str, parts: list[str]) -> str:
    if not parts:
        return ""
    return f"<h2>{_e(title)}</h2>\n{''.join(parts)}\n"


def _ms(value) -> str:
    return "—" if value is None else f"{value:.3g} ms"


def _link(name: str) -> str:
    return f'<a href="{_url(name)}">{_e(name)}</a>'


def _url(name: str) -> str:
    """A relative link to a file of the report folder, percent-encoded and escaped."""
    return _e(quote(name, safe=""))


def _e(value) -> str:
    return html.escape(str(value), quote=True)
