"""Reading a user's buffer (EXR, 8- or 16-bit PNG, .npy) and checking that it is registered with hybrid's view.

A buffer is named ``FILE`` or ``FILE:CHANNEL``: an EXR channel by its full
name (``Y``, ``R``, ``shadow.V``), a PNG channel by letter (``R``, ``G``,
``B``, ``A``), a .npy file as it is ((H, W), or (H, W, C) with a channel
index). Without a channel: the only one, else ``Y``, else ``R`` (else the
first of a .npy). PNG values are scaled to [0, 1] by their bit depth.

Conventions (hybrid's, see ``hybrid export``): row 0 is the top of the
image, pixel (x, y) covers [x, x + 1) x [y, y + 1) with its centre at
(x + 0.5, y + 0.5), visibility and AO in [0, 1] (1 = lit, open).

:func:`checked_buffer` refuses, before any metric, values a buffer of
this kind cannot hold: NaN or infinity, complex numbers, and values outside
[0, 1] (naming an 8- or 16-bit range, and the division that fixes it).
:func:`check_registration` compares a buffer with the truth after the
analysis, relative to the buffer's own disagreement (no absolute floor, so
a one-pixel offset of a good buffer is caught): one that is constant where
the truth is not, that matches far better inverted (1 = shadowed), mirrored
(rows, columns, both, or transposed: the best of them is named, so the fix
it advises is the one that works) or shifted by up to :data:`MAX_SHIFT`
pixels is refused with one line saying what was seen and the fix, never
compared silently. An explicit skip (``--skip-registration-check``)
compares it as it is.
"""

from pathlib import Path

import numpy as np

from ..core.errors import HybridError, one_line, unreadable

PNG_CHANNELS = "RGBA"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"  # the eight bytes every PNG file starts with
# A buffer is called inverted, mirrored (shifted) when that transform lowers
# its disagreement with the truth below FLIP_GAIN (SHIFT_GAIN) of the
# untransformed one. Measured: no registered buffer gains from a whole-pixel
# shift (best ratio >= 1.0 over hybrid's shadow maps on pillars and
# long-field at 320x240, normal offsets up to 12 texels, depth biases to 60,
# VSM; >= 1.04 over three.js's, heavily over-biased ones included), while
# three.js's renders rolled by 1 px gain down to 0.27-0.56 (thresholded at
# 0.5: 0.12-0.22). A bias moves a shadow in the world, not the view.
FLIP_GAIN = 0.5
SHIFT_GAIN = 0.7
MAX_SHIFT = 8
#: How far past [0, 1] a value may lie and still be a fraction (float16 and 8-bit rounding).
RANGE_SLACK = 1e-3
#: The mirrors a buffer is tried under: what it looks like, the transform, and the fix.
MIRRORS = (
    ("its rows look flipped (row 0 must be the image's top)", np.flipud, "flip its rows, e.g. glReadPixels reads bottom-up"),
    ("it looks mirrored left-right (a mirrored projection or x axis)", np.fliplr, "mirror the projection's x back"),
    ("it looks turned by 180 degrees (rows and columns both reversed)", lambda v: v[::-1, ::-1], "flip its rows and mirror x"),
)


def read_buffer(spec, shape, *, fractions=True):
    """The buffer ``spec`` as (H, W) float64; ``shape`` is the scene's (H, W), checked (:func:`checked_buffer`)."""
    path, _, channel = _split(spec)
    if not path.is_file():
        raise HybridError(f"{spec}: no such file")
    suffix = path.suffix.lower()
    readers = {".exr": _read_exr, ".png": _read_png, ".npy": _read_npy}
    if suffix not in readers:
        raise HybridError(f"{spec}: unknown buffer format '{suffix}' (give .exr, .png or .npy)")
    return checked_buffer(readers[suffix](path, channel or None, spec), shape, spec, fractions=fractions)


def checked_buffer(values, shape, spec, *, fractions=True):
    """``values`` (a file's or an array handed in) as (H, W) float64, refused in one line unless (H, W) ``shape``, real and finite.

    With ``fractions`` (unless the registration check is skipped) values
    must also lie in [0, 1], the convention of visibility and AO.
    """
    values = _real(values, spec, "a buffer holds real numbers in [0, 1]")
    if values.ndim != 2:
        raise HybridError(f"{spec}: a buffer must be (H, W), got shape {values.shape}")
    if values.shape != tuple(shape):
        h, w = values.shape
        raise HybridError(f"{spec}: the buffer is {w}x{h}, the scene renders {shape[1]}x{shape[0]} (analyze the scene at resolution {w}x{h}, or render the buffer at the scene's size)", fields=("resolution",))
    _check_finite(values, spec)
    if fractions:
        _check_range(values, spec)
    return values


def _real(values, spec, holds):
    """``values`` as float64, refused in one line unless real numbers (or booleans): never strings numpy would parse, nor complex ones it would cut."""
    values = np.asarray(values)
    if np.iscomplexobj(values) or not (np.issubdtype(values.dtype, np.number) or values.dtype == bool):
        raise HybridError(f"{spec}: holds {values.dtype} values; {holds}")
    return values.astype(np.float64)


def _check_finite(values, spec):
    """Refuse NaN or infinite values of an (H, W) or (H, W, C) array, counting the pixels that hold one."""
    bad = ~np.isfinite(values)
    if bad.any():
        raise HybridError(f"{spec}: {int(bad.reshape(*values.shape[:2], -1).any(axis=-1).sum())} pixels are NaN or infinite")


def _check_range(values, spec):
    """Refuse values outside [0, 1], naming an 8- or 16-bit range where the values look like one."""
    low, high = float(values.min()), float(values.max())
    if low >= -RANGE_SLACK and high <= 1.0 + RANGE_SLACK:
        return
    whole = bool(np.all(values == np.round(values)))
    looks = next((f"; they look {bits}-bit (0-{top}): divide by {top}" for bits, top in ((8, 255), (16, 65535)) if whole and low >= 0 and high <= top), "")
    raise HybridError(
        f"{spec}: values run from {low:g} to {high:g}, outside [0, 1] (1 = lit, or open){looks}",
        fields=("skip_registration_check",),
    )


def read_texels(spec, shape):
    """Shadow-map texel coordinates (u, v) per pixel, (H, W, 2): a .npy (H, W, 2), or an EXR with channels u, v (or X, Y)."""
    path = Path(spec)
    if path.suffix.lower() == ".npy":
        if not path.is_file():
            raise HybridError(f"{spec}: no such file")
        return checked_texels(_load_npy(path, spec), shape, spec)
    elif path.suffix.lower() == ".exr":
        for u, v in (("u", "v"), ("X", "Y")):
            try:
                planes = [read_buffer(f"{spec}:{axis}", shape, fractions=False) for axis in (u, v)]  # texel coordinates, not fractions
                break
            except HybridError:
                planes = None
        if planes is None:
            raise HybridError(f"{spec}: an EXR of texel coordinates needs channels u and v (or X and Y)")
    else:
        raise HybridError(f"{spec}: give texel coordinates as .npy (H, W, 2) or .exr (channels u, v)")
    return checked_texels(np.stack(planes, axis=-1), shape, spec)


def checked_texels(texels, shape, spec):
    """``texels`` (a file's or an array handed in) as (H, W, 2) float64, refused in one line unless real, finite and at the scene's (H, W) ``shape``."""
    texels = _real(texels, spec, "texel coordinates are real numbers")
    if texels.ndim != 3 or texels.shape[2] != 2:
        raise HybridError(f"{spec}: texel coordinates must be (H, W, 2), got {texels.shape}")
    if texels.shape[:2] != tuple(shape):
        raise HybridError(f"{spec}: the texels are {texels.shape[1]}x{texels.shape[0]}, the scene renders {shape[1]}x{shape[0]}")
    _check_finite(texels, spec)  # a NaN coordinate would make d NaN where it lies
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
    except OSError as err:
        raise HybridError(unreadable(spec, err)) from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
        raise HybridError(f"{spec}: expected JSON with view (4x4), projection (4x4) and size: {err}") from None
    if view.shape != (4, 4) or projection.shape != (4, 4) or size < 1:
        raise HybridError(f"{spec}: view and projection must be 4x4 and size positive")
    if not (np.isfinite(view).all() and np.isfinite(projection).all()) or np.linalg.det(projection @ view) == 0:
        raise HybridError(f"{spec}: view and projection must be finite and invertible")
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
    from ..report.exr import exr_channels  # reads with OpenEXR's own printing captured: one line, not two

    try:
        channels, _ = exr_channels(path)
    except ValueError as err:
        raise HybridError(f"{spec}: cannot read as EXR: {err}") from None
    return _choose({name: np.asarray(c.pixels, dtype=np.float64) for name, c in channels.items()}, channel, spec)


def _read_png(path, channel, spec):
    from skimage import io

    try:
        with open(path, "rb") as file:
            signature = file.read(len(PNG_SIGNATURE))
    except OSError as err:
        raise HybridError(unreadable(spec, err)) from None
    if signature != PNG_SIGNATURE:  # else imageio answers with every plugin that might read it
        raise HybridError(f"{spec}: not a PNG file (it does not start with PNG's signature)")
    try:
        image = io.imread(path)
    except Exception as err:  # imageio raises many types for unreadable files, some with lines of advice
        raise HybridError(f"{spec}: cannot read as PNG: {one_line(err)}") from None
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(image.dtype)
    if scale is None:
        raise HybridError(f"{spec}: PNG of {image.dtype} pixels; give an 8- or 16-bit PNG")
    planes = {"Y": image} if image.ndim == 2 else {PNG_CHANNELS[i]: image[..., i] for i in range(image.shape[2])}
    return _choose({name: plane / scale for name, plane in planes.items()}, channel, spec)


def _read_npy(path, channel, spec):
    array = _real(_load_npy(path, spec), spec, "a buffer holds real numbers in [0, 1]")  # before any cast: "1" would parse, 0.5+0.5j lose half
    if array.ndim == 2:
        return _choose({"0": array}, channel, spec)
    if array.ndim == 3:
        return _choose({str(i): array[..., i] for i in range(array.shape[2])}, channel, spec)
    raise HybridError(f"{spec}: a .npy buffer must be (H, W) or (H, W, C), got {array.shape}")


def _load_npy(path, spec):
    try:
        return np.load(path, allow_pickle=False)
    except (ValueError, OSError) as err:  # cut short, not a .npy, pickled objects, unreadable
        raise HybridError(f"{spec}: cannot read as .npy: {err}") from None


def _choose(channels, channel, spec):
    if channel is not None:
        if channel not in channels:
            raise HybridError(f"{spec}: no channel '{channel}' (channels: {', '.join(channels)})")
        return channels[channel]
    for default in (*([next(iter(channels))] if len(channels) == 1 else []), "Y", "R", "0"):
        if default in channels:
            return channels[default]
    raise HybridError(f"{spec}: several channels and none is Y or R; name one: {spec}:CHANNEL (channels: {', '.join(channels)})")


def check_registration(spec, values, truth, mask, *, lit_at=None):
    """Refuse a buffer that is constant where ``truth`` is not, or agrees with it far better inverted, mirrored or shifted.

    ``values`` and ``truth`` are (H, W); the disagreement is the mean
    absolute difference over ``mask`` (the pixels the comparison uses),
    and every test is relative to the buffer's own (module docstring).
    With ``lit_at`` (a visibility against a binary truth), shifts are tried
    on the buffer thresholded there: a soft buffer's fractions in its
    penumbrae are an error no shift removes, and would hide the one a shift
    does (three.js's PCF and VSM renders rolled by 1 px gained only 0.29
    and 0.31 of their disagreement back, thresholded 0.12 and 0.16).
    """
    error = _disagreement(values, truth, mask) if mask.any() else 0.0
    if error == 0.0:
        return
    seen = values[mask]
    if np.ptp(seen) == 0.0:
        raise _refused(
            spec,
            f"every compared pixel is {seen[0]:g} where the truth varies (it disagrees on {error:.1%})",
            "nothing was drawn into it, or nothing shadowed: check the light's and the camera's matrices (row- against "
            "column-major: three.js's Matrix4.fromArray reads column-major)",
        )
    inverted = _disagreement(1.0 - values, truth, mask)
    if inverted < FLIP_GAIN * error:
        raise _refused(spec, f"it matches the truth far better inverted ({inverted:.1%} against {error:.1%} disagreement)",
                       "hybrid's convention is 1 = lit (AO: 1 = open): give 1 - value")  # fmt: skip
    _check_mirrors(spec, values, truth, mask, error)
    placed = values if lit_at is None else (values >= lit_at).astype(np.float64)
    unshifted = _disagreement(placed, truth, mask)
    shifts = [(dy, dx) for dy in range(-MAX_SHIFT, MAX_SHIFT + 1) for dx in range(-MAX_SHIFT, MAX_SHIFT + 1) if (dy, dx) != (0, 0)]
    best = min(shifts, key=lambda s: _disagreement(np.roll(placed, s, axis=(0, 1)), truth, mask))
    shifted = _disagreement(np.roll(placed, best, axis=(0, 1)), truth, mask)
    if shifted < SHIFT_GAIN * unshifted:
        raise _refused(spec, f"it matches the truth far better moved by {best[1]:+d} px in x and {best[0]:+d} px in y "
                       f"({shifted:.1%} against {unshifted:.1%} disagreement)",
                       "rendered with another camera, viewport or pixel centre?")  # fmt: skip


def _check_mirrors(spec, values, truth, mask, error):
    """Refuse a buffer that one of :data:`MIRRORS` (or, square, a transpose) fixes, naming the one that fixes it best."""
    tried = [(looks, _disagreement(transform(values), truth, mask), fix) for looks, transform, fix in MIRRORS]
    if values.shape[0] == values.shape[1]:
        tried.append(("it looks transposed (rows and columns swapped)", _disagreement(values.T, truth, mask), "read it row-major"))
    looks, best, fix = min(tried, key=lambda entry: entry[1])
    if best < FLIP_GAIN * error:
        raise _refused(spec, f"{looks}: as read it disagrees with the truth on {error:.1%} of the compared pixels, so transformed on {best:.1%}", fix)


def _refused(spec, seen, fix):
    """The one line that refuses a buffer: what was seen, and the fix (or the explicit skip)."""
    return HybridError(f"{spec}: {seen}; {fix} (skipping the registration check compares it as it is)", fields=("skip_registration_check",))


def _disagreement(values, truth, mask):
    return float(np.mean(np.abs(values[mask] - truth[mask])))
