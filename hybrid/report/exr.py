"""Multi-layer EXR reports, in the conventions tev, Nuke, Blender and OpenImageIO read.

A report is one single-part scanline EXR of named *layers* of equal size.
Each layer's channels are named ``<layer>.<pass>.<channel>`` as viewers
split them: the layer is the result's subject and light, the pass what it
holds, the channel its component, and nothing else has a dot or a colon
(:func:`exr_layer`):

==========================================  ======================================
hybrid's name                               EXR channels
==========================================  ======================================
``shadow_map:sun.visibility`` (H, W)        ``shadow_map-sun.visibility.Y``
``gbuffer.position`` (H, W, 3)              ``gbuffer.position.X``, ``.Y``, ``.Z``
``truth.ao.cosine.stderr`` (H, W)           ``truth_ao_cosine.stderr.Y``
``shadow_map.image`` (H, W, 3)              ``shadow_map.image.R``, ``.G``, ``.B``
an (H, W, 4) layer                          ``.R``, ``.G``, ``.B``, ``.A``
the ``depth`` layer                         ``Z`` (top level: every viewer's depth)
the ``rgb`` layer, again                    ``R``, ``G``, ``B`` (top level: what a simple viewer shows)
==========================================  ======================================

The header attribute ``hybrid/layers`` maps each EXR layer back to hybrid's
name (JSON), so :func:`read_exr` returns the names the analysis used. Images
(layers named ``...image``) are stored as HALF, as is every layer that HALF
holds exactly (integer codes, masks, 0/1 visibilities); the rest stay FLOAT.
The standard attributes ``worldToCamera`` and ``worldToNDC`` hold the
camera's matrices in Imath's row-vector convention (a point ``p``, as a row,
maps to ``p M``: the transpose of hybrid's column-vector matrices). Other
metadata are strings stored as header attributes named ``hybrid/<key>``.
Row 0 of every array is the top row of the image (EXR's data-window order).

NaN is refused (no NaN may reach a report); +inf is kept, since it marks
masked pixels (e.g. the sampling-error metric d where the light grazes).

EXR files are read with :func:`exr_channels`: a damaged one (cut short) is
one ValueError, with nothing printed by OpenEXR itself.
"""

from __future__ import annotations

import io
import json
import os
import re
import sys
import tempfile
from contextlib import contextmanager, redirect_stderr, redirect_stdout

import numpy as np
import OpenEXR

from hybrid.core import names
from hybrid.report.atomic import atomic_write_bytes

METADATA_PREFIX = "hybrid/"
LAYERS_ATTRIBUTE = METADATA_PREFIX + "layers"
DEFAULT_RGB_ATTRIBUTE = METADATA_PREFIX + "default_rgb"
DEPTH_CHANNEL = "Z"

_SCALAR = ("Y",)
_VECTOR = ("X", "Y", "Z")
_COLOUR = ("R", "G", "B")
_COLOUR_ALPHA = ("R", "G", "B", "A")
_LAYOUTS = (_SCALAR, _VECTOR, _COLOUR, _COLOUR_ALPHA)
# How OpenEXR's core reports what it found wrong: "<stream>: (EXR_ERR_BAD_CHUNK_LEADER) Preparing to read ..."
_CORE_COMPLAINT = re.compile(r"\(EXR_ERR_\w+\) (.*)")


def exr_layer(name: str) -> str:
    """The EXR layer of one of hybrid's resource names: ``subject[-light].what``, the subject's dots as ``_``.

    ``shadow_map:sun.visibility`` -> ``shadow_map-sun.visibility``;
    ``truth.ao.cosine.stderr`` -> ``truth_ao_cosine.stderr``.
    """
    parsed = names.parse(name)
    layer = parsed.subject.replace(".", "_").replace(":", "-") + (f"-{parsed.light}" if parsed.light is not None else "")
    return layer if parsed.what is None else f"{layer}.{parsed.what}"


def write_exr(
    path: str | os.PathLike,
    layers: dict[str, np.ndarray],
    metadata: dict[str, str],
    *,
    rgb: str | None = None,
    depth: str | None = None,
    matrices: dict[str, np.ndarray] | None = None,
) -> None:
    """Write ``layers`` and string ``metadata`` to ``path`` atomically.

    ``rgb`` names an (H, W, 3) layer written again as the top-level R, G, B
    channels; ``depth`` an (H, W) layer written as the top-level ``Z``
    channel instead of its own; ``matrices`` holds 4x4 ``worldToCamera``
    and ``worldToNDC`` (column-vector convention; stored transposed).

    Raises ValueError for an empty layer dict, layers of different sizes,
    unsupported shapes, NaN values or two names that meet in one EXR layer
    (naming the layer), and TypeError for a metadata value that is not a string.
    """
    channels, origin = _channels(layers, depth)
    if rgb is not None:
        image = _checked_layer(rgb, layers[rgb])
        if image.shape[2:] != (3,):
            raise ValueError(f"EXR default RGB {rgb!r}: expected an (H, W, 3) layer, got {image.shape}")
        channels.update({c: np.ascontiguousarray(image[..., i], dtype=np.float16) for i, c in enumerate(_COLOUR)})
    header = {
        "compression": OpenEXR.ZIP_COMPRESSION,
        "type": OpenEXR.scanlineimage,
        "lineOrder": OpenEXR.INCREASING_Y,
        **_metadata_attributes(metadata),
        LAYERS_ATTRIBUTE: json.dumps(origin, sort_keys=True),
        **({DEFAULT_RGB_ATTRIBUTE: rgb} if rgb is not None else {}),
        **{key: np.ascontiguousarray(np.asarray(m, dtype=np.float64).T, dtype=np.float32) for key, m in (matrices or {}).items()},
    }
    buffer = io.BytesIO()
    OpenEXR.File(header, channels).write(buffer)
    atomic_write_bytes(path, buffer.getvalue())


def read_exr(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Read a report written by :func:`write_exr`: ``(layers, metadata)``.

    Layers come back under hybrid's names, as float32 arrays of the shapes
    they were written with (the default RGB copy is not a layer of its own);
    metadata holds the other ``hybrid/`` attributes, without the prefix.
    """
    channels, header = exr_channels(path)
    origin = json.loads(header.get(LAYERS_ATTRIBUTE, "{}"))
    if DEFAULT_RGB_ATTRIBUTE in header:
        channels = {name: c for name, c in channels.items() if name not in _COLOUR}
    layers = {}
    for layer, parts in _group_channels(channels).items():
        layers[origin.get(layer, layer)] = _assemble(layer, parts)
    skipped = (LAYERS_ATTRIBUTE, DEFAULT_RGB_ATTRIBUTE)
    metadata = {key[len(METADATA_PREFIX) :]: value for key, value in header.items() if key.startswith(METADATA_PREFIX) and key not in skipped}
    return layers, metadata


def exr_channels(path: str | os.PathLike) -> tuple[dict, dict]:
    """(channels, header) of the EXR file ``path``, read whole; a file OpenEXR cannot read is one ValueError saying why.

    On a damaged file OpenEXR's core prints its complaint ("found corrupt
    leader ...") to the process's stderr and its Python binding a warning to
    sys.stdout, before raising an exception of its own that says less ("file
    has 0 parts"). So the read runs with both captured: the core's complaint becomes the error's reason, and nothing else reaches
    the user (or a stdout that carries JSON). What a successful read
    printed is passed on to stderr.
    """
    try:
        with _captured_output() as printed:
            exr = OpenEXR.File(str(path), separate_channels=True)
            channels, header = exr.channels(), exr.header()
    except Exception as err:  # OpenEXR raises plain exceptions (RuntimeError, ValueError) for files it cannot read or find
        said = [found[1] for found in map(_CORE_COMPLAINT.search, printed) if found]
        raise ValueError(said[0] if said else str(err)) from None
    if printed:
        print("\n".join(printed), file=sys.stderr)
    return channels, header


@contextmanager
def _captured_output():
    """The lines printed during the block, in a list filled as it ends: to file descriptors 1 and 2 (the C++ core) and to sys.stdout and sys.stderr (the binding)."""
    lines: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    python = io.StringIO()
    with tempfile.TemporaryFile() as sink, redirect_stdout(python), redirect_stderr(python):
        saved = [os.dup(fd) for fd in (1, 2)]
        try:
            for fd in (1, 2):
                os.dup2(sink.fileno(), fd)
            yield lines
        finally:
            for fd, copy in zip((1, 2), saved):
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            lines += sink.read().decode(errors="replace").splitlines() + python.getvalue().splitlines()


def _channels(layers: dict[str, np.ndarray], depth: str | None) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Every layer split into named 2-D channels, and each EXR layer's hybrid name."""
    if not layers:
        raise ValueError("EXR report: no layers to write")
    channels: dict[str, np.ndarray] = {}
    origin: dict[str, str] = {}
    size = None
    for name, array in layers.items():
        pixels = _checked_layer(name, array)
        if size is None:
            size = pixels.shape[:2]
        elif pixels.shape[:2] != size:
            raise ValueError(f"EXR layer {name!r}: size {pixels.shape[:2]} differs from {size} of the other layers")
        layer = DEPTH_CHANNEL if name == depth else exr_layer(name)
        if layer in origin:
            raise ValueError(f"EXR layers {origin[layer]!r} and {name!r} would both be written as {layer!r}")
        origin[layer] = name
        if name == depth:
            if pixels.ndim != 2:
                raise ValueError(f"EXR depth {name!r}: expected an (H, W) layer, got {pixels.shape}")
            channels[DEPTH_CHANNEL] = np.ascontiguousarray(pixels)
            continue
        stored = np.float16 if name.endswith("image") or _exact_in_half(pixels) else np.float32
        layout = _layout(name, pixels.shape)
        for index, component in enumerate(layout):
            # The binding reads the buffer as C-ordered: a strided view would
            # be written scrambled without any error.
            plane = pixels if pixels.ndim == 2 else pixels[..., index]
            channels[f"{layer}.{component}"] = np.ascontiguousarray(plane, dtype=stored)
    return channels, origin


def _exact_in_half(pixels: np.ndarray) -> bool:
    """True where HALF holds every value exactly (small integers, masks, 0/1 visibilities, inf)."""
    with np.errstate(over="ignore"):
        return bool(np.array_equal(pixels.astype(np.float16).astype(np.float32), pixels))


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
    """``{layer: {component: pixels}}``, splitting names at their last dot (a top-level ``Z`` is a layer of its own)."""
    grouped: dict[str, dict[str, np.ndarray]] = {}
    for channel_name, channel in channels.items():
        if channel_name == DEPTH_CHANNEL:
            grouped[DEPTH_CHANNEL] = {"Y": channel.pixels}
            continue
        layer, dot, component = channel_name.rpartition(".")
        if not dot:
            raise ValueError(f"EXR channel {channel_name!r} has no '<layer>.<component>' name")
        grouped.setdefault(layer, {})[component] = channel.pixels
    return grouped


def _assemble(name: str, parts: dict[str, np.ndarray]) -> np.ndarray:
    """Stack a layer's channels back into one float32 array, in layout order."""
    for layout in _LAYOUTS:
        if set(parts) == set(layout):
            planes = [np.asarray(parts[component], dtype=np.float32) for component in layout]
            return planes[0] if layout is _SCALAR else np.stack(planes, axis=-1)
    raise ValueError(f"EXR layer {name!r}: unexpected channels {sorted(parts)}")
