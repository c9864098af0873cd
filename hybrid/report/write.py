"""Writing an analysis to disk: report.exr, metrics.json, PNG previews and index.html.

Every file is written atomically (temp file + rename), after the whole
analysis has finished, so a failed or interrupted run never leaves a partial
or corrupt report behind.
"""

import json
from pathlib import Path

import numpy as np

from ..core import names
from ..core.metrics import D_UNIT
from ..compare.ambient_occlusion import REGION_LABELS
from ..compare.error_classes import CLASS_LABELS, MISCLASSIFIED, NOT_RECEIVER
from ..compare import partial_shadow
from ..compare.transmittance import LARGE_ERROR  # a pixel off by more than this is in an error cluster, as large_error counts
from .colours import LUTS, colour_index, hex_colour
from .crops import save_crops_png
from .exr import write_exr
from .html import write_html_report
from .metrics_json import write_metrics_json
from .penumbra_plot import PENUMBRA_PNG, plot_penumbrae
from .previews import save_class_map_png, save_heatmap_png, save_image_png

NOT_A_SURFACE = np.iinfo(np.int32).min  # the code of uncovered pixels in split and count maps: no split or count takes it

EXR_NAME = "report.exr"
METRICS_NAME = "metrics.json"


def write_report(analysis, out_dir, *, source, options, previews=True):
    """Write the report files into ``out_dir``; returns their paths.

    ``previews=False`` leaves out the PNG previews (and the penumbra chart):
    report.exr, metrics.json and index.html (its tables) alone, what a
    script or a batch of runs reads.
    """
    out = Path(out_dir)
    layers = analysis.layers
    document = analysis.document
    metadata = {
        "scene": document["scene"],
        "source": source,
        "origin": json.dumps(document.get("origin", [0.0, 0.0, 0.0])),
        "run": json.dumps(options, sort_keys=True),
        "options": json.dumps({key: r["options"] for key, r in document["results"].items()}, sort_keys=True),
        "error_classes": json.dumps({str(code): name for code, (name, _) in sorted(CLASS_LABELS.items())}),
        "versions": json.dumps(document["versions"], sort_keys=True),
        "time_ms": json.dumps({key: r["time_ms"] for key, r in document["results"].items()}, sort_keys=True),
    }
    written = [out / EXR_NAME, out / METRICS_NAME]
    camera = document.get("camera", {})
    matrices = {"worldToCamera": camera["world_to_camera"], "worldToNDC": camera["world_to_ndc"]} if camera else None
    write_exr(written[0], layers, metadata, rgb=default_rgb(layers), depth=names.DEPTH if names.DEPTH in layers else None, matrices=matrices)
    write_metrics_json(written[1], document)
    pngs = _previews(out, layers) if previews else []
    if previews and plot_penumbrae(out / PENUMBRA_PNG, document["results"]):
        pngs.append(out / PENUMBRA_PNG)
    written += pngs
    written.append(write_html_report(out, document, pngs))
    return written


def default_rgb(layers):
    """The layer a simple EXR viewer shows: the first producer's preview, else the truth's, else none."""
    images = [name for name in layers if names.parse(name).what == "image"]
    producers = [name for name in images if not names.is_truth(name)]
    return (producers or images or [None])[0]


def _previews(out, layers):
    """Every preview PNG of the layers, each written once; returns their paths."""
    coverage = layers[names.COVERAGE] > 0.5
    written = []
    for name, image in layers.items():
        parsed = names.parse(name)
        path = out / (f"{parsed.subject}.png" if parsed.what == "image" else f"{names.file_stem(name)}.png")
        write = _WRITERS.get(parsed.what)
        if write is not None:
            written += write(path, name, image, layers, coverage)
    return written


# Each writer saves the previews of one kind of layer at ``path`` (and beside it) and returns the paths it wrote.


def _image(path, name, image, layers, coverage):
    save_image_png(path, image)
    return [path]


def _error_classes(path, name, image, layers, coverage):
    classes = image.astype(np.int64)
    rgb = save_class_map_png(path, classes, CLASS_LABELS, receivers=classes != NOT_RECEIVER)
    return [path, *_crops(path, name, rgb, np.isin(classes, MISCLASSIFIED).astype(np.float64), weighted=False)]


def _partial_classes(path, name, image, layers, coverage):
    """A hard shadow judged as soft; only where the buffer is (some receiver partly darkened or lit)."""
    classes = image.astype(np.int64)
    if not np.isin(classes, partial_shadow.PARTIAL).any():
        return []
    save_class_map_png(path, classes, partial_shadow.CLASS_LABELS, receivers=classes != partial_shadow.NOT_RECEIVER)
    return [path]


def _absolute_error(path, name, image, layers, coverage):
    """|technique - truth| of a hard shadow; only where it is not just the misclassified pixels (a fractional buffer)."""
    parsed = names.parse(name)
    classes = layers[names.resource(parsed.subject, "partial_class", parsed.light)]
    if not np.isin(classes, partial_shadow.PARTIAL).any():
        return []
    save_heatmap_png(path, image, classes != partial_shadow.NOT_RECEIVER, label="visibility error, |technique - truth|", log=False, vmin=0.0, vmax=1.0)
    return [path]


def _signed_error(path, name, image, layers, coverage):
    """AO, soft shadows, transmittance: technique - truth, 0 off the compared pixels."""
    rgb = save_heatmap_png(path, image, coverage, label=f"{_quantity(name)} error, technique - truth", log=False, center=0.0)
    magnitude = np.abs(image.astype(np.float64))
    return [path, *_crops(path, name, rgb, np.where(magnitude > LARGE_ERROR, magnitude, 0.0), weighted=True)]


def _truth_stderr(path, name, image, layers, coverage):
    if not names.is_truth(name):
        return []
    save_heatmap_png(path, image, coverage & (image > 0), label=f"truth's standard error ({_quantity(name)})", log=True)
    return [path]


def _sampling_error(path, name, image, layers, coverage):
    parsed = names.parse(name)
    valid = layers.get(names.resource(parsed.subject, "d_valid", parsed.light), coverage) > 0.5
    save_heatmap_png(path, image, valid, label=f"d: {D_UNIT}", log=True, center=1.0)
    return [path]


def _splits(path, name, image, layers, coverage):
    """The split (PSSM cascade, cube face) each pixel reads; only where there is more than one."""
    splits = np.where(coverage, np.round(image).astype(np.int64), NOT_A_SURFACE)
    used = np.unique(splits[coverage]).tolist()
    if len(used) < 2:
        return []
    colours = LUTS["tab10"]  # matplotlib's tab10
    labels = {NOT_A_SURFACE: ("not a surface", "#303030"), **{k: (f"split {k}", hex_colour(colours[k % 10])) for k in used}}
    save_class_map_png(path, splits, labels, receivers=coverage, noun="covered pixels")
    return [path]


def _volume_counts(path, name, image, layers, coverage):
    """The shadow-volume count of each pixel: lit at 0 or less, a negative count a miscount."""
    counts = np.where(coverage, np.round(image).astype(np.int64), NOT_A_SURFACE)
    labels = {NOT_A_SURFACE: ("not a surface", "#303030"), **{k: _count_label(k) for k in np.unique(counts[coverage]).tolist()}}
    save_class_map_png(path, counts, labels, receivers=coverage, noun="covered pixels")
    return [path]


def _count_label(count):
    """(name, colour) of a shadow-volume count: light grey lit, darker the more volumes, blue a miscount."""
    if count == 0:
        return "count 0: lit", "#d9d9d9"
    if count < 0:
        return f"count {count}: lit, miscounted", "#1f77b4"
    return f"count {count}: shadow", hex_colour(LUTS["Greys"][colour_index(np.array([min(0.35 + 0.15 * count, 1.0)]))[0]])  # matplotlib's Greys


def _ao_regions(path, name, image, layers, coverage):
    save_class_map_png(path, image.astype(np.int64), REGION_LABELS, receivers=coverage, noun="covered pixels")
    return [path]


def _crops(path, name, rgb, weight, *, weighted):
    """The crops of an error map's largest clusters, the result's ``crops`` preview (``shadow_map-sun.crops.png``)."""
    parsed = names.parse(name)
    crops = path.with_name(f"{names.file_stem(names.result_key(parsed.subject, parsed.light))}.crops.png")
    return [crops] if save_crops_png(crops, rgb, weight, weighted=weighted) else []


# The preview of each kind of layer (the part of its name after the result: ``shadow_map:sun.error_class``).
_WRITERS = {
    "image": _image,
    "error_class": _error_classes,
    "partial_class": _partial_classes,
    "abs_error": _absolute_error,
    "error": _signed_error,
    "stderr": _truth_stderr,
    "d": _sampling_error,
    "split": _splits,
    "count": _volume_counts,
    "regions": _ao_regions,
}


def _quantity(name):
    """What an error or error-bar layer measures, in its own units: AO or visibility (both in [0, 1])."""
    return "visibility" if names.parse(name).light is not None else "AO"
