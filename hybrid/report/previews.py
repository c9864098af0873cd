"""PNG previews of report layers, for people rather than scripts.

Three kinds: a colour image (pixel for pixel), an error-class map with a
legend of class shares, and a heat map with a colour bar. Figures are built
with :class:`matplotlib.figure.Figure` on an Agg canvas, never through
pyplot, so no global backend or figure registry is touched. Every file is
rendered to memory first and then written atomically.
"""

from __future__ import annotations

import io
import os

import matplotlib
import matplotlib.colors as mcolors
import matplotlib.image as mimage
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from hybrid.report.atomic import atomic_write_bytes

DPI = 100
MIN_FIGURE_WIDTH_PX = 400  # small test renders still get a readable legend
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


def save_error_class_png(
    path: str | os.PathLike,
    classes: np.ndarray,
    labels: dict[int, tuple[str, object]],
) -> None:
    """Save an (H, W) integer class map, one colour per class, with a legend.

    ``labels`` maps each class value to ``(name, colour)``, the colour in any
    matplotlib notation. The legend gives every class's share of the image's
    pixels. A class value without a label is a ValueError.
    """
    classes = np.asarray(classes)
    if classes.ndim != 2 or not np.issubdtype(classes.dtype, np.integer):
        raise ValueError(
            f"error-class preview: expected an (H, W) integer array, got {classes.dtype} {classes.shape}"
        )
    unlabelled = sorted(set(np.unique(classes).tolist()) - set(labels))
    if unlabelled:
        raise ValueError(f"error-class preview: classes {unlabelled} have no label")

    figure, axes = _figure(classes.shape)
    axes.imshow(_class_colours(classes, labels), interpolation="nearest")
    handles = [
        Patch(color=colour, label=f"{name}: {100.0 * np.mean(classes == value):.2f} %")
        for value, (name, colour) in sorted(labels.items())
    ]
    figure.legend(
        handles=handles,
        title="share of image pixels",
        loc="outside lower center",
        ncol=min(2, len(handles)),
        frameon=False,
    )
    _save(path, figure)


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
) -> None:
    """Save an (H, W) heat map of ``values`` with a colour bar named ``label``.

    Only pixels inside ``mask`` with a finite value (and, on a log scale, a
    positive one) are coloured; the rest are grey, and the caption says how
    many. Without ``center`` the colormap is sequential over [vmin, vmax]
    (the shown data's range where not given). With ``center`` it is diverging
    and symmetric about it, on a log scale in ratio: ``center=1.0`` puts
    d = 1 in the middle, so d = 2 and d = 0.5 are equally strong.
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

    figure, axes = _figure(values.shape)
    image = axes.imshow(
        np.ma.masked_array(values, mask=~shown),
        cmap=colormap.with_extremes(bad=MASKED_GREY),
        norm=norm,
        interpolation="nearest",
    )
    colorbar = figure.colorbar(image, ax=axes, extend=_extend(values[shown], norm))
    colorbar.set_label(label)
    figure.supxlabel(_grey_caption(np.count_nonzero(~shown), values.size, log), fontsize="small")
    _save(path, figure)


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


def _figure(shape: tuple[int, ...]) -> tuple[Figure, object]:
    """A figure on an Agg canvas whose axes show an image of this shape."""
    height, width = shape[:2]
    scale = max(1.0, MIN_FIGURE_WIDTH_PX / width)
    # Constrained layout makes room for the colour bar, legend and caption.
    figure = Figure(figsize=(width * scale / DPI, height * scale / DPI), dpi=DPI, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    axes.set_xticks([])
    axes.set_yticks([])
    return figure, axes


def _save(path: str | os.PathLike, figure: Figure) -> None:
    """Render ``figure`` to PNG in memory, then write it atomically."""
    buffer = io.BytesIO()
    # "tight" grows the canvas where the layout alone cannot fit everything.
    figure.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight")
    atomic_write_bytes(path, buffer.getvalue())
