"""PNG previews of report layers, for people rather than scripts.

Three kinds: a colour image, a class map (error classes, cascades,
shadow-volume counts, AO regions) and a heat map. Every one keeps each
pixel: an image is written pixel for pixel, and a map at a whole zoom (1
from 320 pixels wide up, recorded in the PNG's ``Zoom`` text), so nothing
is resampled and a count of pixels in the PNG is the count in the map.

A map's key is not drawn into the PNG: it goes in the PNG's ``Legend``
text as JSON (:func:`read_legend`), which index.html shows beside the map
as text (:mod:`hybrid.report.html`): a class map's classes with their
colour, share and pixel count, a heat map's colour bar (its colours, scale,
range and ticks) and how many pixels are grey. So a map is a colour lookup
in numpy (:mod:`hybrid.report.colours`, matplotlib's colormaps as 8-bit
tables) written by Pillow, with no figure to lay out and no matplotlib to
import. Every file is encoded in memory first and then written atomically.
"""

from __future__ import annotations

import io
import json
import math
import os

import numpy as np

from hybrid.report.atomic import atomic_write_bytes
from hybrid.report.colours import LUTS, colour_index, hex_colour, to_rgb8

MIN_MAP_WIDTH_PX = 320  # a smaller map (a test render) is zoomed by a whole factor, never resampled
MASKED_GREY = "0.6"
ZOOM_TEXT = "Zoom"  # the PNG text with a map's whole zoom
LEGEND_TEXT = "Legend"  # the PNG text with a map's key, as JSON
SEQUENTIAL, DIVERGING = "viridis", "RdBu_r"  # the heat maps' colormaps: a magnitude, and a signed error or a ratio about 1
BAR_STOPS = 33  # colours of a colour bar's gradient on the page (the map itself uses every row of the table)
TICKS = 5  # about as many ticks on a colour bar
PNG_LEVEL = 1  # zlib level of the previews: lossless at any level; 1 encodes in about half the time of 6 for files a third larger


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
    _write_png(path, srgb8(rgb), {})


def srgb8(linear: np.ndarray) -> np.ndarray:
    """``round(linear_to_srgb(clip(linear, 0, 1)) * 255)`` as uint8, by table lookup instead of a power per value (a few times faster).

    The 255 linear values where the 8-bit code steps up are found once by
    bisection on the formula itself (:func:`_srgb_tables`); a value's
    bucket of 1/65535 gives the code below its neighbourhood and the one
    step that may lie in it, so the codes are the formula's
    (tests/test_previews.py holds them to it on every step and a million
    values).
    """
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    below, step = _srgb_tables()
    bucket = (x * _BUCKETS).astype(np.intp)
    return (below[bucket] + (x >= step[bucket])).astype(np.uint8)


_BUCKETS = 65535
_TABLES = None


def _srgb_tables() -> tuple[np.ndarray, np.ndarray]:
    """Per bucket b of [0, 1] (``floor(x * 65535)``): the steps below (b - 1) / 65535, and the one step in [(b - 1) / 65535, (b + 2) / 65535) (inf if none)."""
    global _TABLES
    if _TABLES is None:
        code = lambda x: np.round(linear_to_srgb(x) * 255.0)  # noqa: E731
        low = np.zeros(255, np.int64)  # the bits of a double whose code is below k ...
        high = np.full(255, np.float64(1.0).view(np.int64))  # ... and of one whose code is k or more, for k = 1 .. 255
        wanted = np.arange(1, 256)
        while np.any(high - low > 1):
            middle = low + (high - low) // 2
            above = code(middle.view(np.float64)) >= wanted
            high, low = np.where(above, middle, high), np.where(above, low, middle)
        steps = high.view(np.float64)  # the smallest linear value of each code 1 .. 255
        buckets = np.arange(_BUCKETS + 1)
        start, stop = (buckets - 1) / _BUCKETS, (buckets + 2) / _BUCKETS
        below = np.searchsorted(steps, start, side="left")
        inside = np.searchsorted(steps, stop, side="left") - below
        assert inside.max() <= 1  # the codes' steps are at least 3e-4 apart: never two in a neighbourhood
        step = np.where(inside == 1, steps[np.minimum(below, 254)], np.inf)
        _TABLES = below.astype(np.int16), step
    return _TABLES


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
    """Save an (H, W) integer class map, one exact colour per class, its legend in the PNG's text; returns the map's 8-bit RGB.

    The PNG is the map at :func:`map_zoom`, never resampled, so a pixel
    count in the PNG is the count in the map. ``labels`` maps each class
    value to ``(name, colour)``, the colour in matplotlib's notation
    (:func:`hybrid.report.colours.to_rgb8`). The legend gives each class's
    share of ``receivers`` (the pixels metrics.json's shares count; default
    every pixel) and its pixel count; a class outside them gets its count
    alone; ``noun`` names them in the legend's title. A class value without
    a label is a ValueError.
    """
    classes = np.asarray(classes)
    if classes.ndim != 2 or not np.issubdtype(classes.dtype, np.integer):
        raise ValueError(
            f"class map: expected an (H, W) integer array, got {classes.dtype} {classes.shape}"
        )
    receivers = np.ones(classes.shape, bool) if receivers is None else np.asarray(receivers, dtype=bool)
    ordered = sorted(labels.items())
    row = np.zeros(classes.shape, np.uint8 if len(ordered) <= 256 else np.intp)  # each pixel's place in ``ordered``, as it is found: a pass per label, no sort
    counts, labelled = [], 0
    for place, (value, _) in enumerate(ordered):
        where = classes == value
        count = int(np.count_nonzero(where))
        inside = int(np.count_nonzero(where & receivers)) if count else 0
        if count:
            row[where] = place
        counts.append((count, inside))
        labelled += count
    if labelled != classes.size:
        unlabelled = sorted(set(np.unique(classes[~np.isin(classes, list(labels))]).tolist()))
        raise ValueError(f"class map: classes {unlabelled} have no label")
    received = int(receivers.sum())
    total = max(received, 1)
    colours = np.stack([to_rgb8(colour) for _, (_, colour) in ordered]) if ordered else np.zeros((1, 3), np.uint8)
    entries = []
    for (_, (name, _)), colour, (count, inside) in zip(ordered, colours, counts):
        shown_share = inside > 0 or count == inside  # a class outside the counted pixels (not a receiver) gets its count alone
        share = f"{100.0 * count / total:.2f} %, " if shown_share else ""
        entries.append({"colour": hex_colour(colour), "text": f"{name}: {share}{count} px"})
    rgb = colours[row]
    _save_map(path, rgb, {"kind": "classes", "title": f"share of {received} {noun}", "entries": entries})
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
    """Save an (H, W) heat map of ``values``, its colour bar named ``label`` in the PNG's text; returns the map's 8-bit RGB.

    The PNG is the map at :func:`map_zoom`, as :func:`save_class_map_png`'s.
    Only pixels inside ``mask`` with a finite value (and, on a log scale, a
    positive one) are coloured; the rest are grey, and the legend says how
    many. Without ``center`` the colormap is sequential (viridis) over
    [vmin, vmax] (the shown data's range where not given). With ``center``
    it is diverging (RdBu_r) and symmetric about it (on a log scale in
    ratio: ``center=1.0`` puts d = 1 in the middle, so d = 2 and d = 0.5 are
    equally strong; on a linear one in difference: a signed error about 0).
    Values beyond the scale take its end colours (the legend says so).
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
    data = values[shown]
    low, high = _scale(data, log=log, vmin=vmin, vmax=vmax, center=center)
    name = SEQUENTIAL if center is None else DIVERGING
    table = LUTS[name]
    rgb = np.empty((*values.shape, 3), np.uint8)
    rgb[:] = to_rgb8(MASKED_GREY)
    rgb[shown] = table[colour_index(_normalised(data, low, high, log))]
    stops = table[colour_index(np.linspace(0.0, 1.0, BAR_STOPS))]
    legend = {
        "kind": "colour bar",
        "label": label,
        "scale": "log" if log else "linear",
        "low": low,
        "high": high,
        "colours": [hex_colour(c) for c in stops],
        "ticks": [[position, text] for position, text in colour_bar_ticks(low, high, log)],
        "beyond": _beyond(data, low, high),
        "grey": _grey_caption(int(np.count_nonzero(~shown)), values.size, log),
    }
    _save_map(path, rgb, legend)
    return rgb


def read_legend(text: dict[str, str]) -> dict | None:
    """A map's legend from its PNG's text chunks (as Pillow reads them), or None for a PNG without one."""
    raw = text.get(LEGEND_TEXT)
    return json.loads(raw) if raw else None


def _normalised(data: np.ndarray, low: float, high: float, log: bool) -> np.ndarray:
    """``data`` on [low, high] as [0, 1], as matplotlib's Normalize and LogNorm compute it (log10 of the values and of the limits)."""
    if log:
        with np.errstate(divide="ignore", invalid="ignore"):
            t_low, t_high = np.log10(np.array([low, high]))
            return (np.log10(data) - t_low) / (t_high - t_low)
    return (data - low) / (high - low)


def _scale(shown: np.ndarray, *, log: bool, vmin: float | None, vmax: float | None, center: float | None) -> tuple[float, float]:
    """(low, high) of the colour scale: the arguments or the shown data; symmetric about ``center`` where given."""
    low, high = _limits(shown, vmin, vmax, log)
    if log and (low <= 0.0 or (center is not None and center <= 0.0)):
        raise ValueError("heat map: a log scale needs a positive vmin and center")
    if center is None:
        return low, high
    if log:
        ratio = max(high / center, center / low)
        return center / ratio, center * ratio
    half = max(high - center, center - low)
    return center - half, center + half


def _limits(shown: np.ndarray, vmin: float | None, vmax: float | None, log: bool) -> tuple[float, float]:
    """(low, high) from the arguments or the shown data.

    An empty or flat range is widened, so that the colour scale stays valid.
    """
    low = float(vmin) if vmin is not None else (float(shown.min()) if shown.size else 1.0)
    high = float(vmax) if vmax is not None else (float(shown.max()) if shown.size else 1.0)
    if high <= low:
        low, high = (low / 2.0, high * 2.0) if log else (low - 0.5, high + 0.5)
    return low, high


def _beyond(shown: np.ndarray, low: float, high: float) -> str:
    """Which ends of the scale some data lie beyond: "neither", "min", "max" or "both" (the arrows matplotlib's colour bar would draw)."""
    below = bool(shown.size and shown.min() < low)
    above = bool(shown.size and shown.max() > high)
    return {(False, False): "neither", (True, False): "min", (False, True): "max"}.get((below, above), "both")


def colour_bar_ticks(low: float, high: float, log: bool) -> list[tuple[float, str]]:
    """Ticks of a colour bar over [low, high]: (position in [0, 1], label), at round values (decades, or 1-2-5 steps)."""
    if log:
        t_low, t_high = math.log10(low), math.log10(high)
        span = t_high - t_low
        exponents = range(math.ceil(t_low - 1e-9), math.floor(t_high + 1e-9) + 1)
        step = max(1, math.ceil(len(exponents) / TICKS))
        values = [10.0**e for e in exponents if e % step == 0]
        if len(values) < 2:  # less than a decade or two: 1, 2 and 5 times the decades as well
            values = [m * 10.0**e for e in range(math.floor(t_low), math.ceil(t_high) + 1) for m in (1, 2, 5)]
            values = [v for v in values if low * (1 - 1e-9) <= v <= high * (1 + 1e-9)]
        positions = [(math.log10(v) - t_low) / span for v in values]
    else:
        step = _nice_step((high - low) / TICKS)
        first = math.ceil(low / step - 1e-9)
        values = [k * step for k in range(first, math.floor(high / step + 1e-9) + 1)]
        positions = [(v - low) / (high - low) for v in values]
    ticks = [(min(max(p, 0.0), 1.0), _tick_text(v, log)) for p, v in zip(positions, values)]
    return ticks or [(0.0, _tick_text(low, log)), (1.0, _tick_text(high, log))]


def _nice_step(rough: float) -> float:
    """The smallest of 1, 2, 2.5 and 5 times a power of ten at least ``rough``."""
    decade = 10.0 ** math.floor(math.log10(rough))
    return next(m * decade for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * decade >= rough * (1 - 1e-9))


def _tick_text(value: float, log: bool) -> str:
    if value == 0.0:
        return "0"
    text = f"{value:.3g}".replace("e-0", "e-").replace("e+0", "e").replace("e+", "e")
    return text.replace("-", "\u2212")  # a minus sign, as matplotlib's colour bar writes it


def _grey_caption(grey: int, total: int, log: bool) -> str:
    """Caption saying how many pixels are grey, and why."""
    reasons = "outside the mask, non-finite" + (" or <= 0 (log scale)" if log else "")
    return f"grey: {grey} px ({100.0 * grey / total:.1f} %), {reasons}"


def _save_map(path: str | os.PathLike, rgb: np.ndarray, legend: dict) -> None:
    """The map's 8-bit pixels at :func:`map_zoom`, its zoom and legend in the PNG's text, written atomically."""
    zoom = map_zoom(rgb.shape[1])
    pixels = rgb if zoom == 1 else rgb.repeat(zoom, axis=0).repeat(zoom, axis=1)
    _write_png(path, pixels, {ZOOM_TEXT: str(zoom), LEGEND_TEXT: json.dumps(legend, ensure_ascii=False)})


def _write_png(path: str | os.PathLike, pixels: np.ndarray, text: dict[str, str]) -> None:
    """An (H, W, 3) uint8 array as an RGB PNG with ``text`` (international text chunks where not Latin-1), written atomically."""
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for key, value in text.items():
        try:
            value.encode("latin-1")
            info.add_text(key, value)
        except UnicodeEncodeError:
            info.add_itxt(key, value)
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(pixels, dtype=np.uint8)).save(buffer, format="png", pnginfo=info, compress_level=PNG_LEVEL)
    atomic_write_bytes(path, buffer.getvalue())
