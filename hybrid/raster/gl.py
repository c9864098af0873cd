"""The OpenGL context, and reading GL images back in the project's conventions.

This is the only module that creates a GL context: a headless EGL context of
OpenGL 3.3 core or later, one per process, shared by every pass.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from hybrid.core.errors import HybridError

if TYPE_CHECKING:  # moderngl loads libGL: imported where a context is made, so listing techniques stays light
    import moderngl

__all__ = [
    "EGL_PACKAGES",
    "GL_VERSION",
    "GLUnavailableError",
    "check_gl_limits",
    "check_texture_size",
    "create_context",
    "deferred_read",
    "read_texture",
    "renderer_name",
]

GL_VERSION = 330
"""The OpenGL version every shader and pass may rely on (3.3 core)."""

EGL_PACKAGES = "libegl1 libgl1-mesa-dri libegl-mesa0"
"""The Debian packages that provide headless EGL and a software GL driver."""

# Texture dtype -> (numpy dtype of the raw bytes, scale to apply after float32
# conversion). Normalized formats map to [0, 1] or [-1, 1]; float and integer
# formats keep their values.
_TEXTURE_DTYPES = {
    "f1": (np.uint8, 1.0 / 255.0),
    "nu1": (np.uint8, 1.0 / 255.0),
    "nu2": (np.uint16, 1.0 / 65535.0),
    "ni1": (np.int8, 1.0 / 127.0),
    "ni2": (np.int16, 1.0 / 32767.0),
    "f2": (np.float16, 1.0),
    "f4": (np.float32, 1.0),
    "u1": (np.uint8, 1.0),
    "u2": (np.uint16, 1.0),
    "u4": (np.uint32, 1.0),
    "i1": (np.int8, 1.0),
    "i2": (np.int16, 1.0),
    "i4": (np.int32, 1.0),
}

# Keyed by process id: a context inherited through fork() is not usable in the
# child, which must create its own.
_contexts: dict[int, moderngl.Context] = {}


class GLUnavailableError(HybridError):
    """No OpenGL 3.3 context could be created (EGL or the GL driver is missing)."""


def create_context() -> moderngl.Context:
    """Return this process's headless OpenGL context, creating it on first use.

    Raises
    ------
    GLUnavailableError
        If EGL or an OpenGL 3.3 driver is missing; the message names the
        Debian packages to install.
    """
    pid = os.getpid()
    if pid not in _contexts:
        _contexts[pid] = _create_egl_context()
    return _contexts[pid]


def _create_egl_context() -> moderngl.Context:
    import moderngl

    try:
        return moderngl.create_standalone_context(backend="egl", require=GL_VERSION)
    # glcontext reports a missing library or driver as a plain Exception.
    except Exception as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise GLUnavailableError(
            f"cannot create a headless OpenGL context (EGL, GL {GL_VERSION} core): {reason}; "
            f"install the Debian packages: {EGL_PACKAGES}"
        ) from exc


def renderer_name(ctx: moderngl.Context) -> str:
    """Return the driver's GL_RENDERER string, e.g. ``"llvmpipe (LLVM 15.0.6, 256 bits)"``."""
    return ctx.info["GL_RENDERER"]


def read_texture(texture: moderngl.Texture, components: int | None = None) -> np.ndarray:
    """Read level 0 of a 2D texture as a float32 image, top row first.

    OpenGL stores and reads images bottom row first; the project stores them
    top row first (as EXR and PNG do). This function is the one place where
    that convention is flipped.

    Parameters
    ----------
    texture : moderngl.Texture or moderngl.TextureArray
        A single-sample 2D colour or depth texture, or an array of 2D
        textures (each layer read as one image).
    components : int, optional
        How many leading channels to return; all of the texture's by default.

    Returns
    -------
    numpy.ndarray
        Shape ``(height, width, components)`` (an array: ``(layers, height,
        width, components)``), dtype float32. Normalized formats are scaled
        to [0, 1] (or [-1, 1] when signed); float and integer formats keep
        their values.
    """
    channels = texture.components if components is None else components
    if not 1 <= channels <= texture.components:
        raise ValueError(
            f"components must be in 1..{texture.components} for this texture, got {channels}"
        )
    raw_dtype, scale = _TEXTURE_DTYPES[texture.dtype]
    width, height, *layers = texture.size
    raw = np.frombuffer(texture.read(alignment=1), dtype=raw_dtype)
    image = raw.reshape(*layers, height, width, texture.components)[..., ::-1, :, :channels]
    pixels = np.ascontiguousarray(image, dtype=np.float32)
    if scale != 1.0:
        pixels *= np.float32(scale)
        np.maximum(pixels, -1.0, out=pixels)  # the most negative snorm value is -1, not below
    return pixels


def check_gl_limits(scene, map_sizes, ctx: moderngl.Context) -> None:
    """Refuse an image or shadow map (``map_sizes``: N or (W, H) each) larger than the GL driver's texture limit."""
    from ..scene.preflight import map_shapes

    camera = scene.camera
    check_texture_size(ctx, camera.width, camera.height, "resolution", fields=("resolution",))
    for width, height in map_shapes(map_sizes):
        check_texture_size(ctx, width, height, "shadow-map atlas (lower the maps' size or splits)", fields=("shadow_map_size", "set"))


def check_texture_size(ctx: moderngl.Context, width: int, height: int, what: str, *, fields=()) -> None:
    """Raise a one-line HybridError, about the settings ``fields``, if ``what`` (e.g. "resolution") exceeds the driver's texture limit."""
    limit = ctx.info["GL_MAX_TEXTURE_SIZE"]
    if max(width, height) > limit:
        raise HybridError(f"{what}: {width}x{height} exceeds this GL driver's limit of {limit} texels per side", fields=fields)


def deferred_read(texture: moderngl.Texture, components: int | None = None):
    """A function that reads ``texture`` (top row first) on its first call and returns the same array after.

    Passes wrap its uses in :class:`hybrid.core.graph.Deferred`, so that the read-back
    happens once, after the pass is timed.
    """
    cache = []

    def read() -> np.ndarray:
        if not cache:
            cache.append(read_texture(texture, components))
        return cache[0]

    return read
