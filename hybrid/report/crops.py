"""Enlarged crops around the largest error clusters of a map.

A map at 1:1 shows where a technique is wrong, but a cluster of a few
pixels (a leak under a contact, acne on a slope) is too small to read
there. The clusters are the 8-connected components of the erroneous pixels
(:func:`skimage.measure.label`), ranked by the error they hold: the sum of
|error| over the cluster, which for a hard shadow's misclassification is
its pixel count. The largest few are written side by side, each a window of
the drawn map around its cluster, enlarged by a whole zoom (a pixel stays a
square of one colour). The windows, in map pixels, with each cluster's
position and weight, are in the PNG's ``Crops`` text as JSON, so a reader
can find them in the EXR's layer; index.html writes them beneath the crops
as text (the PNG's ``Captions``), so the PNG is composed in numpy and written by
Pillow, with no figure to lay out.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import asdict, dataclass

import numpy as np

from hybrid.report.atomic import atomic_write_bytes

CROP_COUNT = 3
MIN_WINDOW_PX = 24  # a window's side in map pixels: the cluster and enough around it to see what it is on
MAX_WINDOW_PX = 96  # a larger cluster is shown around its centre
MARGIN_PX = 6  # map pixels kept around a cluster
DISPLAY_PX = 192  # a crop is enlarged to about this side
GAP_PX = 12
CROPS_TEXT = "Crops"  # the PNG text with the clusters shown, as JSON
CAPTIONS_TEXT = "Captions"  # the PNG text with each crop's caption, left to right, as JSON (index.html shows them)


@dataclass(frozen=True)
class Cluster:
    """One cluster of erroneous pixels: its summed |error|, pixel count, bounding box and the window shown, as (y0, y1, x0, x1) half-open."""

    weight: float
    pixels: int
    box: tuple[int, int, int, int]
    window: tuple[int, int, int, int]


def largest_clusters(weight: np.ndarray, count: int = CROP_COUNT) -> list[Cluster]:
    """The ``count`` clusters of ``weight > 0`` holding the most weight, largest first (ties: the first in raster order)."""
    from scipy import ndimage
    from skimage.measure import label

    weight = np.asarray(weight, dtype=np.float64)
    components = label(weight > 0.0, connectivity=2)
    if components.max() == 0:
        return []
    sums = ndimage.sum_labels(weight, components, index=np.arange(1, components.max() + 1))
    sizes = np.bincount(components.ravel())[1:]
    boxes = ndimage.find_objects(components)
    order = np.argsort(-sums, kind="stable")[:count]
    return [_cluster(float(sums[i]), int(sizes[i]), boxes[i], weight.shape) for i in order]


def save_crops_png(path: str | os.PathLike, rgb: np.ndarray, weight: np.ndarray, *, weighted: bool) -> list[Cluster]:
    """Write the crops of the drawn map ``rgb`` (H, W, 3) around the largest clusters of ``weight``; returns them.

    Nothing is written where no pixel errs: there is nothing to enlarge.
    ``weighted`` adds each cluster's summed |error| to its caption (a signed
    error map); without it the pixel count is the weight (error classes).
    """
    clusters = largest_clusters(weight)
    if not clusters:
        return clusters
    crops = [_enlarged(rgb, cluster.window) for cluster in clusters]
    width = sum(crop.shape[1] for crop in crops) + GAP_PX * (len(crops) + 1)
    height = max(crop.shape[0] for crop in crops) + 2 * GAP_PX
    pixels = np.full((height, width, 3), 255, np.uint8)
    x = GAP_PX
    for crop in crops:
        pixels[GAP_PX : GAP_PX + crop.shape[0], x : x + crop.shape[1]] = crop
        x += crop.shape[1] + GAP_PX
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    info.add_text(CROPS_TEXT, json.dumps([asdict(cluster) for cluster in clusters]))
    info.add_text(CAPTIONS_TEXT, json.dumps([_caption(cluster, weighted) for cluster in clusters]))
    buffer = io.BytesIO()
    Image.fromarray(pixels).save(buffer, format="png", pnginfo=info)
    atomic_write_bytes(path, buffer.getvalue())
    return clusters


def crop_zoom(window: tuple[int, int, int, int]) -> int:
    """The whole zoom that brings a window's longer side to about :data:`DISPLAY_PX` (at least 2)."""
    y0, y1, x0, x1 = window
    return max(2, DISPLAY_PX // max(y1 - y0, x1 - x0))


def _cluster(weight: float, pixels: int, box: tuple[slice, slice], shape: tuple[int, int]) -> Cluster:
    rows, columns = box
    side = int(np.clip(max(rows.stop - rows.start, columns.stop - columns.start) + 2 * MARGIN_PX, MIN_WINDOW_PX, MAX_WINDOW_PX))
    y0, y1 = _span((rows.start + rows.stop) // 2, side, shape[0])
    x0, x1 = _span((columns.start + columns.stop) // 2, side, shape[1])
    return Cluster(weight, pixels, (rows.start, rows.stop, columns.start, columns.stop), (y0, y1, x0, x1))


def _span(centre: int, side: int, size: int) -> tuple[int, int]:
    """A run of ``side`` pixels (at most ``size``) around ``centre``, inside [0, size)."""
    side = min(side, size)
    start = int(np.clip(centre - side // 2, 0, size - side))
    return start, start + side


def _caption(cluster: Cluster, weighted: bool) -> str:
    """Where a crop's cluster is, its pixels (and its summed |error| if ``weighted``), its zoom."""
    y0, y1, x0, x1 = cluster.box
    amount = f"{cluster.pixels} px" + (f", Σ|error| {cluster.weight:.3g}" if weighted else "")
    return f"x {_run(x0, x1)}, y {_run(y0, y1)}: {amount} (×{crop_zoom(cluster.window)})"


def _enlarged(rgb: np.ndarray, window: tuple[int, int, int, int]) -> np.ndarray:
    """The drawn map's window (8-bit, or floats in [0, 1]) as 8-bit pixels at :func:`crop_zoom`."""
    y0, y1, x0, x1 = window
    zoom = crop_zoom(window)
    crop = rgb[y0:y1, x0:x1]
    if crop.dtype != np.uint8:
        crop = np.round(np.clip(crop, 0.0, 1.0) * 255.0).astype(np.uint8)
    return crop.repeat(zoom, axis=0).repeat(zoom, axis=1)


def _run(start: int, stop: int) -> str:
    return str(start) if stop - start == 1 else f"{start}–{stop - 1}"
