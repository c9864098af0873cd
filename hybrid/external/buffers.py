"""Reading a user's buffer (EXR, 8- or 16-bit PNG, .npy) and checking that it is registered with hybrid's view.

A buffer is named ``FILE`` or ``FILE:CHANNEL``: an EXR channel by its full
name (``Y``, ``R``, ``shadow.V``), a PNG channel by letter (``R``, ``G``,
``B``, ``A``), a .npy file as it is ((H, W), or (H, W, C) with a channel
index). Without a channel: the only one, else ``Y``, else ``R`` (else the
first of a .npy). PNG values are scaled to [0, 1] by their bit depth.

Conventions (hybrid's, see ``hybrid export``): row 0 is the top of the
image, pixel (x, y) covers [x, x + 1) x [y, y + 1) with its centre at
(x + 0.5, y + 0.5), visibility and AO in [0, 1] (1 = lit, open).

:func:`check_registration` compares a buffer with the truth after the
analysis: a buffer that matches the truth far better flipped upside down, or
shifted by a pixel or two, is refused with one line saying so, never
compared silently.
"""

from pathlib import Path

import numpy as np

from ..core.errors import HybridError

PNG_CHANNELS = "RGBA"
# A buffer is called flipped (shifted) when that transform lowers its
# disagreement with the truth below FLIP_GAIN (SHIFT_GAIN) of the
# untransformed one, and the untransformed disagreement is above
# REGISTRATION_FLOOR. A shift is held to more: a shadow displaced by its
# bias (peter-panning) also improves when moved, though less than a view
# rendered off by whole pixels.
FLIP_GAIN = 0.5
SHIFT_GAIN = 0.25
REGISTRATION_FLOOR = 0.005
MAX_SHIFT = 2


def read_buffer(spec, shape):
    """The buffer ``spec`` as (H, W) float64; ``shape`` is the scene's (H, W), checked."""
    path, _, channel = _split(spec)
    if not path.is_file():
        raise HybridError(f"{spec}: no such file")
    suffix = path.suffix.lower()
    readers = {".exr": _read_exr, ".png": _read_png, ".npy": _read_npy}
    if suffix not in readers:
        raise HybridError(f"{spec}: unknown buffer format '{suffix}' (give .exr, .png or .npy)")
    return checked_buffer(readers[suffix](path, channel or None, spec), shape, spec)


def checked_buffer(values, shape, spec):
    """``values`` (a file's or an array handed in) as (H, W) float64, refused in one line unless (H, W) ``shape`` and finite."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 2:
        raise HybridError(f"{spec}: a buffer must be (H, W), got shape {values.shape}")
    if values.shape != tuple(shape):
        h, w = values.shape
        raise HybridError(f"{spec}: the buffer is {w}x{h}, the scene renders {shape[1]}x{shape[0]} (analyze the scene at resolution {w}x{h}, or render the buffer at the scene's size)", fields=("resolution",))
    if not np.isfinite(values).all():
        raise HybridError(f"{spec}: {int((~np.isfinite(values)).sum())} pixels are NaN or infinite")
    return values


def read_texels(spec, shape):
    """Shadow-map texel coordinates (u, v) per pixel, (H, W, 2): a .npy (H, W, 2), or an EXR with channels u, v (or X, Y)."""
    path = Path(spec)
    if path.suffix.lower() == ".npy":
        if not path.is_file():
            raise HybridError(f"{spec}: no such file")
        return checked_texels(np.load(path, allow_pickle=False), shape, spec)
    elif path.suffix.lower() == ".exr":
        for u, v in (("u", "v"), ("X", "Y")):
            try:
                planes = [read_buffer(f"{spec}:{u}", shape), read_buffer(f"{spec}:{v}", shape)]
                break
            except HybridError:
                planes = None
        if planes is None:
            raise HybridError(f"{spec}: an EXR of texel coordinates needs channels u and v (or X and Y)")
    else:
        raise HybridError(f"{spec}: give texel coordinates as .npy (H, W, 2) or .exr (channels u, v)")
    return checked_texels(np.stack(planes, axis=-1), shape, spec)


def checked_texels(texels, shape, spec):
    """``texels`` (a file's or an array handed in) as (H, W, 2) float64, refused in one line unless at the scene's (H, W) ``shape``."""
    texels = np.asarray(texels, dtype=np.float64)
    if texels.ndim != 3 or texels.shape[2] != 2:
        raise HybridError(f"{spec}: texel coordinates must be (H, W, 2), got {texels.shape}")
    if texels.shape[:2] != tuple(shape):
        raise HybridError(f"{spec}: the texels are {texels.shape[1]}x{texels.shape[0]}, the scene renders {shape[1]}x{shape[0]}")
    return texels


def read_shadow_map(spec, origin=(0.0, 0.0, 0.0)):
    """A shadow map's frustum from JSON ``{"view": 4x4, "projection": 4x4, "size": N}`` (camera.json's conventions).

    The matrices are in the scene file's coordinates; hybrid's start at the
    scene's ``origin`` (it works relative to the camera), so the view is
    composed with that translation.
    """
    import json

    from ..raster.light_space import LightFrustum

    path = Path(spec)
    try:
        document = json.loads(path.read_text())
        view, projection = (np.array(document[key], dtype=np.float64) for key in ("view", "projection"))
        size = int(document["size"])
    except FileNotFoundError:
        raise HybridError(f"{spec}: no such file") from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
        raise HybridError(f"{spec}: expected JSON with view (4x4), projection (4x4) and size: {err}") from None
    if view.shape != (4, 4) or projection.shape != (4, 4) or size < 1:
        raise HybridError(f"{spec}: view and projection must be 4x4 and size positive")
    to_world = np.eye(4)
    to_world[:3, 3] = origin
    return LightFrustum(view @ to_world, projection, size)


def _split(spec):
    """``FILE[:CHANNEL]``: a colon after the last path separator starts a channel name."""
    head, colon, tail = spec.rpartition(":")
    if colon and "/" not in tail and head:
        return Path(head), colon, tail
    return Path(spec), "", ""


def _read_exr(path, channel, spec):
    import OpenEXR

    try:
        with OpenEXR.File(str(path), separate_channels=True) as exr:
            channels = {name: np.asarray(c.pixels, dtype=np.float64) for name, c in exr.channels().items()}
    except Exception as err:  # OpenEXR raises plain exceptions for unreadable files
        raise HybridError(f"{spec}: cannot read as EXR: {err}") from None
    return _choose(channels, channel, spec)


def _read_png(path, channel, spec):
    from skimage import io

    try:
        image = io.imread(path)
    except Exception as err:  # imageio raises many types for unreadable files
        raise HybridError(f"{spec}: cannot read as PNG: {err}") from None
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(image.dtype)
    if scale is None:
        raise HybridError(f"{spec}: PNG of {image.dtype} pixels; give an 8- or 16-bit PNG")
    planes = {"Y": image} if image.ndim == 2 else {PNG_CHANNELS[i]: image[..., i] for i in range(image.shape[2])}
    return _choose({name: plane / scale for name, plane in planes.items()}, channel, spec)


def _read_npy(path, channel, spec):
    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as err:
        raise HybridError(f"{spec}: cannot read as .npy: {err}") from None
    if array.ndim == 2:
        return array.astype(np.float64)
    if array.ndim == 3:
        return _choose({str(i): array[..., i].astype(np.float64) for i in range(array.shape[2])}, channel, spec)
    raise HybridError(f"{spec}: a .npy buffer must be (H, W) or (H, W, C), got {array.shape}")


def _choose(channels, channel, spec):
    if channel is not None:
        if channel not in channels:
            raise HybridError(f"{spec}: no channel '{channel}' (channels: {', '.join(channels)})")
        return channels[channel]
    for default in (*([next(iter(channels))] if len(channels) == 1 else []), "Y", "R", "0"):
        if default in channels:
            return channels[default]
    raise HybridError(f"{spec}: several channels and none is Y or R; name one: {spec}:CHANNEL (channels: {', '.join(channels)})")


def check_registration(spec, values, truth, mask):
    """Refuse a buffer that agrees with ``truth`` far better flipped upside down or shifted: it is not registered.

    ``values`` and ``truth`` are (H, W); the disagreement is the mean
    absolute difference over ``mask`` (the pixels the comparison uses).
    """
    if not mask.any():
        return
    error = _disagreement(values, truth, mask)
    if error <= REGISTRATION_FLOOR:
        return
    flipped = _disagreement(np.flipud(values), truth, mask)
    if flipped < FLIP_GAIN * error:
        raise HybridError(
            f"{spec}: its rows look flipped (row 0 must be the image's top; as read, it disagrees with the truth on "
            f"{error:.1%} of the compared pixels, flipped on {flipped:.1%}): flip it, e.g. glReadPixels rows bottom-up"
        )
    shifts = [(dy, dx) for dy in range(-MAX_SHIFT, MAX_SHIFT + 1) for dx in range(-MAX_SHIFT, MAX_SHIFT + 1) if (dy, dx) != (0, 0)]
    best = min(shifts, key=lambda s: _disagreement(np.roll(values, s, axis=(0, 1)), truth, mask))
    shifted = _disagreement(np.roll(values, best, axis=(0, 1)), truth, mask)
    if shifted < SHIFT_GAIN * error:
        raise HybridError(
            f"{spec}: it matches the truth far better moved by {best[1]:+d} px in x and {best[0]:+d} px in y "
            f"({shifted:.1%} against {error:.1%} disagreement): rendered with another camera, viewport or pixel "
            "centre? (skipping the registration check compares it as it is)",
            fields=("skip_registration_check",),
        )


def _disagreement(values, truth, mask):
    return float(np.mean(np.abs(values[mask] - truth[mask])))
