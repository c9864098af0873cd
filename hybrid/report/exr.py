"""Multi-layer float32 EXR reports.

A report is one single-part scanline EXR holding named *layers* of equal
size, each stored as one or more FLOAT channels named ``<layer>.<component>``:

============================  ==========================
array shape                   channels
============================  ==========================
(H, W)                        ``<layer>.Y``
(H, W, 3)                     ``<layer>.X``, ``.Y``, ``.Z``
(H, W, 3), name ends "image"  ``<layer>.R``, ``.G``, ``.B``
(H, W, 4)                     ``<layer>.R``, ``.G``, ``.B``, ``.A``
============================  ==========================

Layer names may themselves contain dots and colons
(``shadow_map:sun.visibility``): a channel name is split at its *last* dot.
Row 0 of every array is the top row of the image (EXR's data-window order).
Metadata are strings stored as header attributes named ``hybrid/<key>``, so
they never clash with the standard EXR attributes.

NaN is refused (no NaN may reach a report); +inf is kept, since it marks
masked pixels (e.g. the sampling-error metric d where the light grazes).
"""

from __future__ import annotations

import io
import os

import numpy as np
import OpenEXR

from hybrid.report.atomic import atomic_write_bytes

METADATA_PREFIX = "hybrid/"

_SCALAR = ("Y",)
_VECTOR = ("X", "Y", "Z")
_COLOUR = ("R", "G", "B")
_COLOUR_ALPHA = ("R", "G", "B", "A")
_LAYOUTS = (_SCALAR, _VECTOR, _COLOUR, _COLOUR_ALPHA)


def write_exr(
    path: str | os.PathLike,
    layers: dict[str, np.ndarray],
    metadata: dict[str, str],
) -> None:
    """Write ``layers`` and string ``metadata`` to ``path`` atomically.

    Raises ValueError for an empty layer dict, layers of different sizes,
    unsupported shapes or NaN values (naming the layer), and TypeError for a
    metadata value that is not a string.
    """
    channels = _channels(layers)
    header = {
        "compression": OpenEXR.ZIP_COMPRESSION,
        "type": OpenEXR.scanlineimage,
        "lineOrder": OpenEXR.INCREASING_Y,
        **_metadata_attributes(metadata),
    }
    buffer = io.BytesIO()
    OpenEXR.File(header, channels).write(buffer)
    atomic_write_bytes(path, buffer.getvalue())


def read_exr(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Read a report written by :func:`write_exr`: ``(layers, metadata)``.

    Layers come back as float32 arrays of the shapes they were written with;
    metadata holds only the ``hybrid/`` attributes, without the prefix.
    """
    with open(path, "rb") as handle:
        exr = OpenEXR.File(handle, separate_channels=True)
        components = _group_channels(exr.channels())
        header = exr.header()
    layers = {name: _assemble(name, parts) for name, parts in components.items()}
    metadata = {
        key[len(METADATA_PREFIX) :]: value
        for key, value in header.items()
        if key.startswith(METADATA_PREFIX)
    }
    return layers, metadata


def _channels(layers: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Split every layer into named 2-D float32 channels."""
    if not layers:
        raise ValueError("EXR report: no layers to write")
    channels: dict[str, np.ndarray] = {}
    size = None
    for name, array in layers.items():
        pixels = _checked_layer(name, array)
        layout = _layout(name, pixels.shape)
        if size is None:
            size = pixels.shape[:2]
        elif pixels.shape[:2] != size:
            raise ValueError(
                f"EXR layer {name!r}: size {pixels.shape[:2]} differs from {size} of the other layers"
            )
        for index, component in enumerate(layout):
            # The binding reads the buffer as C-ordered: a strided view would
            # be written scrambled without any error.
            plane = pixels if pixels.ndim == 2 else pixels[..., index]
            channels[f"{name}.{component}"] = np.ascontiguousarray(plane)
    return channels


def _checked_layer(name: str, array: np.ndarray) -> np.ndarray:
    """The layer as float32, refusing NaN."""
    pixels = np.asarray(array, dtype=np.float32)
    if np.isnan(pixels).any():
        raise ValueError(f"EXR layer {name!r} contains NaN; a report must not")
    return pixels


def _layout(name: str, shape: tuple[int, ...]) -> tuple[str, ...]:
    """Component names for a layer of this name and shape."""
    if len(shape) == 2:
        return _SCALAR
    if len(shape) == 3 and shape[2] == 3:
        return _COLOUR if name.endswith("image") else _VECTOR
    if len(shape) == 3 and shape[2] == 4:
        return _COLOUR_ALPHA
    raise ValueError(f"EXR layer {name!r}: shape {shape} is not (H,W), (H,W,3) or (H,W,4)")


def _metadata_attributes(metadata: dict[str, str]) -> dict[str, str]:
    """Header attributes for the metadata, prefixed."""
    for key, value in metadata.items():
        if not isinstance(value, str):
            raise TypeError(f"EXR metadata {key!r}: expected a string, got {type(value).__name__}")
    return {METADATA_PREFIX + key: value for key, value in metadata.items()}


def _group_channels(channels: dict) -> dict[str, dict[str, np.ndarray]]:
    """``{layer: {component: pixels}}``, splitting names at their last dot."""
    grouped: dict[str, dict[str, np.ndarray]] = {}
    for channel_name, channel in channels.items():
        layer, dot, component = channel_name.rpartition(".")
        if not dot:
            raise ValueError(f"EXR channel {channel_name!r} has no '<layer>.<component>' name")
        grouped.setdefault(layer, {})[component] = channel.pixels
    return grouped


def _assemble(name: str, parts: dict[str, np.ndarray]) -> np.ndarray:
    """Stack a layer's channels back into one array, in layout order."""
    for layout in _LAYOUTS:
        if set(parts) == set(layout):
            planes = [np.asarray(parts[component], dtype=np.float32) for component in layout]
            return planes[0] if layout is _SCALAR else np.stack(planes, axis=-1)
    raise ValueError(f"EXR layer {name!r}: unexpected channels {sorted(parts)}")
