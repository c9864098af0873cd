"""PNG previews of report layers, for people rather than scripts.

Three kinds: a colour image, a class map (error classes, cascades,
shadow-volume counts, AO regions) with a legend of class shares, and a heat
map with a colour bar. Every one keeps each pixel: an
image is written pixel for pixel, and a map fills its PNG's top-left corner
at a whole zoom (1 from 320 pixels wide up), with its legend or colour bar
drawn *beside* it, so nothing is resampled and a count of pixels in the PNG
is the count in the map. Legends and colour bars are built with
:class:`matplotlib.figure.Figure` on an Agg canvas, never through pyplot, so
no global backend or figure registry is touched. Every file is rendered to
memory first and then written atomically.
"""

from __future__ import annotations

import io
import math
import os

import matplotlib
import matplotlib.colors as mcolors
import matplotlib.image as mimage
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from hybrid.report.atomic import atomic_write_bytes

DPI = 100
MIN_MAP_WIDTH_PX = 320  # a smaller map (a test render) is zoomed by a whole factor, never resampled
MIN_PANEL_HEIGHT_PX = 240  # room for a legend of seven classes beside a short map
LEGEND_WIDTH_PX = 340
COLORBAR_WIDTH_PX = 170
MASKED_GREY = "0.6"


def save_image_png(path: str | os.PathLike, rgb: np.ndarray) -> None:
    """Save a linear float (H, W, 3) image as an 8-bit sRGB PNG of size W x H.

    Values are clipped to [0, 1] before encoding (+inf becomes white); NaN
    is refused with ValueError.
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"image preview: expected an (H, W, 3) array, got shape {rgb.shape}")
    if np.isnan(rgb).any():
        raise ValueError("image preview: the image contains NaN")
    encoded = np.round(linear_to_srgb(np.clip(rgb, 0.0, 1.0)) * 255.0).astype(np.uint8)
    buffer = io.BytesIO()
    mimage.imsave(buffer, encoded, format="png")
    atomic_write_bytes(path, buffer.getvalue())


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) for values in [0, 1]."""
    return np.where(
        linear <= 0.0031308,
        12.92 * linear,
        1.055 * np.power(linear, 1.0 / 2.4) - 0.055,
    )


def map_zoom(width: int) -> int:
    """The integer zoom of a map ``width`` pixels wide in its PNG: 1 from ``MIN_MAP_WIDTH_PX`` up, so every pixel stays one."""
    return max(1, math.ceil(MIN_MAP_WIDTH_PX / width))


def save_class_map_png(
    path: str | os.PathLike,
    classes: np.ndarray,
    labels: dict[int, tuple[str, object]],
    *,
    receivers: np.ndarray | None = None,
    noun: str = "receivers",
) -> np.ndarray:
    """Save an (H, W) integer class map, one exact colour per class, with a legend beside it; returns the map's RGB as drawn.

    The map fills the PNG's top-left W x H pixels (times :func:`map_zoom`,
    recorded in the PNG's ``Zoom`` text), never resampled, so a pixel count
    in the PNG is the count in the map. ``labels`` maps each class value to
    ``(name, colour)``, the colour in any matplotlib notation. The legend
    gives each class's share of ``receivers`` (the pixels metrics.json's
    shares count; default every pixel) and its pixel count; a class outside
    them gets its count alone; ``noun`` names them in the legend's title. A
    class value without a label is a ValueError.
    """
    classes = np.asarray(classes)
    if classes.ndim != 2 or not np.issubdtype(classes.dtype, np.integer):
        raise ValueError(
            f"class map: expected an (H, W) integer array, got {classes.dtype} {classes.shape}"
        )
    unlabelled = sorted(set(np.unique(classes).tolist()) - set(labels))
    if unlabelled:
        raise ValueError(f"class map: classes {unlabelled} have no label")
    receivers = np.ones(classes.shape, bool) if receivers is None else np.asarray(receivers, dtype=bool)
    total = max(int(receivers.sum()), 1)
    handles = []
    for value, (name, colour) in sorted(labels.items()):
        count = int(np.count_nonzero(classes == value))
        inside = np.any(receivers & (classes == value)) or not np.any(~receivers & (classes == value))
        share = f"{100.0 * count / total:.2f} %, " if inside else ""
        handles.append(Patch(color=colour, label=f"{name}: {share}{count} px"))
    panel = _panel(classes.shape, LEGEND_WIDTH_PX)
    panel.legend(handles=handles, title=f"share of {int(receivers.sum())} {noun}", loc="upper left", frameon=False, fontsize="small")
    rgb = _class_colours(classes, labels)
    _save_map(path, rgb, panel)
    return rgb


def save_heatmap_png(
    path: str | os.PathLike,
    values: np.ndarray,
    mask: np.ndarray,
    *,
    label: str,
    log: bool = True,
    vmin: float | None = None,
    vmax: float | None = None,
    center: float | None = None,
) -> np.ndarray:
    """Save an (H, W) heat map of ``values`` with a colour bar named ``label`` beside it; returns the map's RGB as drawn.

    The map fills the PNG's top-left pixels as :func:`save_class_map_png`'s
    does. Only pixels inside ``mask`` with a finite value (and, on a log
    scale, a positive one) are coloured; the rest are grey, and the caption
    says how many. Without ``center`` the colormap is sequential over
    [vmin, vmax] (the shown data's range where not given). With ``center`` it
    is diverging and symmetric about it (on a log scale in ratio:
    ``center=1.0`` puts d = 1 in the middle, so d = 2 and d = 0.5 are equally
    strong; on a linear one in difference: a signed error about 0).
    """
    values = np.asarray(values, dtype=np.float64)
    mask = np.asarray(mask, dtype=bool)
    if values.ndim != 2 or mask.shape != values.shape:
        raise ValueError(
            f"heat map: expected (H, W) values and mask of one shape, got {values.shape} and {mask.shape}"
        )
    shown = mask & np.isfinite(values)
    if log:
        shown &= values > 0.0
    norm = _norm(values[shown], log=log, vmin=vmin, vmax=vmax, center=center)
    colormap = matplotlib.colormaps["viridis" if center is None else "RdBu_r"]
    rgb = np.empty((*values.shape, 3))
    rgb[:] = mcolors.to_rgb(MASKED_GREY)
    with np.errstate(invalid="ignore", divide="ignore"):
        rgb[shown] = colormap(norm(values[shown]))[..., :3]
    panel = _panel(values.shape, COLORBAR_WIDTH_PX)
    bar = panel.add_axes((0.08, 0.18, 0.12, 0.74))
    colorbar = panel.colorbar(ScalarMappable(norm=norm, cmap=colormap), cax=bar, extend=_extend(values[shown], norm))
    colorbar.set_label(label, fontsize="small")
    panel.text(0.02, 0.02, _grey_caption(np.count_nonzero(~shown), values.size, log), fontsize="x-small", wrap=True)
    _save_map(path, rgb, panel)
    return rgb


def _class_colours(classes: np.ndarray, labels: dict[int, tuple[str, object]]) -> np.ndarray:
    """An (H, W, 3) RGB image with each pixel in its class's colour."""
    rgb = np.zeros((*classes.shape, 3))
    for value, (_, colour) in labels.items():
        rgb[classes == value] = mcolors.to_rgb(colour)
    return rgb


def _norm(
    shown: np.ndarray,
    *,
    log: bool,
    vmin: float | None,
    vmax: float | None,
    center: float | None,
) -> mcolors.Normalize:
    """The colour normalisation for the shown values."""
    low, high = _limits(shown, vmin, vmax, log)
    if log and (low <= 0.0 or (center is not None and center <= 0.0)):
        raise ValueError("heat map: a log scale needs a positive vmin and center")
    if center is None:
        return mcolors.LogNorm(low, high) if log else mcolors.Normalize(low, high)
    if log:
        ratio = max(high / center, center / low)
        return mcolors.LogNorm(center / ratio, center * ratio)
    half = max(high - center, center - low)
    return mcolors.Normalize(center - half, center + half)


def _limits(shown: np.ndarray, vmin: float | None, vmax: float | None, log: bool) -> tuple[float, float]:
    """(low, high) from the arguments or the shown data.

    An empty or flat range is widened, so that the colour bar stays valid.
    """
    low = vmin if vmin is not None else (float(shown.min()) if shown.size else 1.0)
    high = vmax if vmax is not None else (float(shown.max()) if shown.size else 1.0)
    if high <= low:
        low, high = (low / 2.0, high * 2.0) if log else (low - 0.5, high + 0.5)
    return low, high


def _extend(shown: np.ndarray, norm: mcolors.Normalize) -> str:
    """Colour-bar arrows for the ends where data lie beyond the scale."""
    below = shown.size > 0 and shown.min() < norm.vmin
    above = shown.size > 0 and shown.max() > norm.vmax
    return {(False, False): "neither", (True, False): "min", (False, True): "max"}.get(
        (below, above), "both"
    )


def _grey_caption(grey: int, total: int, log: bool) -> str:
    """Caption saying how many pixels are grey, and why."""
    reasons = "outside the mask, non-finite" + (" or <= 0 (log scale)" if log else "")
    return f"grey: {grey} px ({100.0 * grey / total:.1f} %), {reasons}"


def _panel(shape: tuple[int, ...], width_px: int) -> Figure:
    """The figure beside a map: ``width_px`` wide and as tall as the map (at least ``MIN_PANEL_HEIGHT_PX``), on an Agg canvas."""
    height = max(shape[0] * map_zoom(shape[1]), MIN_PANEL_HEIGHT_PX)
    figure = Figure(figsize=(width_px / DPI, height / DPI), dpi=DPI)
    FigureCanvasAgg(figure)
    return figure


def _save_map(path: str | os.PathLike, rgb: np.ndarray, panel: Figure) -> None:
    """The map's exact pixels (8-bit, at :func:`map_zoom`) at the top left, ``panel`` beside it, written atomically."""
    zoom = map_zoom(rgb.shape[1])
    pixels = np.round(np.clip(rgb, 0.0, 1.0) * 255.0).astype(np.uint8).repeat(zoom, axis=0).repeat(zoom, axis=1)
    panel.canvas.draw()
    side = np.asarray(panel.canvas.buffer_rgba())[..., :3]
    canvas = np.full((max(pixels.shape[0], side.shape[0]), pixels.shape[1] + side.shape[1], 3), 255, np.uint8)
    canvas[: pixels.shape[0], : pixels.shape[1]] = pixels
    canvas[: side.shape[0], pixels.shape[1] :] = side
    buffer = io.BytesIO()
    mimage.imsave(buffer, canvas, format="png", metadata={"Zoom": str(zoom)})
    atomic_write_bytes(path, buffer.getvalue())
