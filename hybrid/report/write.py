"""Writing an analysis to disk: report.exr, metrics.json, PNG previews and index.html.

Every file is written atomically (temp file + rename), after the whole
analysis has finished, so a failed or interrupted run never leaves a partial
or corrupt report behind.
"""

import json
from pathlib import Path

import numpy as np

from .. import names
from ..compare.error_classes import CLASS_LABELS, NOT_RECEIVER
from .exr import write_exr
from .html import write_html_report
from .metrics_json import write_metrics_json
from .penumbra_plot import PENUMBRA_PNG, plot_penumbrae
from .previews import save_error_class_png, save_heatmap_png, save_image_png

EXR_NAME = "report.exr"
METRICS_NAME = "metrics.json"


def write_report(analysis, out_dir, *, source, options):
    """Write the report files into ``out_dir``; returns their paths."""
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
    previews = _previews(out, layers)
    if plot_penumbrae(out / PENUMBRA_PNG, document["results"]):
        previews.append(out / PENUMBRA_PNG)
    written += previews
    written.append(write_html_report(out, document, previews))
    return written


def default_rgb(layers):
    """The layer a simple EXR viewer shows: the first producer's preview, else the truth's, else none."""
    images = [name for name in layers if names.parse(name).what == "image"]
    producers = [name for name in images if not names.is_truth(name)]
    return (producers or images or [None])[0]


def _previews(out, layers):
    written = []
    coverage = layers[names.COVERAGE] > 0.5
    for name, image in layers.items():
        what = names.parse(name).what
        if what == "image":
            path = out / f"{names.parse(name).subject}.png"
            save_image_png(path, image)
            written.append(path)
        elif what == "error_class":
            path = out / f"{names.file_stem(name)}.png"
            classes = image.astype(np.int64)
            save_error_class_png(path, classes, CLASS_LABELS, receivers=classes != NOT_RECEIVER)
            written.append(path)
        elif what == "error":  # AO, soft shadows, transmittance: technique - truth, 0 off the compared pixels
            path = out / f"{names.file_stem(name)}.png"
            save_heatmap_png(path, image, coverage, label=f"{_quantity(name)} error, technique - truth", log=False, center=0.0)
            written.append(path)
        elif what == "stderr" and names.is_truth(name):
            path = out / f"{names.file_stem(name)}.png"
            save_heatmap_png(path, image, coverage & (image > 0), label=f"truth's standard error ({_quantity(name)})", log=True)
            written.append(path)
        elif what == "d":
            path = out / f"{names.file_stem(name)}.png"
            parsed = names.parse(name)
            valid = layers.get(names.resource(parsed.subject, "d_valid", parsed.light), coverage) > 0.5
            save_heatmap_png(path, image, valid, label="d: shadow-map texel size in screen pixels", log=True, center=1.0)
            written.append(path)
    return written


def _quantity(name):
    """What an error or error-bar layer measures, in its own units: AO or visibility (both in [0, 1])."""
    return "visibility" if names.parse(name).light is not None else "AO"
