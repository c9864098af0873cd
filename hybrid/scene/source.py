"""Where a scene comes from on the command line: a built-in name, a .toml file or a glTF file, at an optional resolution."""

from pathlib import Path

from ..core.errors import HybridError


class ResolutionError(HybridError, ValueError):
    """A resolution that is not WIDTHxHEIGHT within limits (a ValueError too, so the option parser reports it)."""

    def __init__(self, message):
        super().__init__(message, fields=("resolution",))


def load_scene(source, resolution=None):
    """The scene ``source`` names (built-in or file); ``resolution`` is "WxH", (W, H) or None."""
    from .builtin import builtin_scene
    from .gltf import is_gltf, load_gltf
    from .preflight import check_scene
    from .scene_file import load_scene_file

    if is_gltf(source):
        scene = load_gltf(source)
    else:
        scene = load_scene_file(source) if source.endswith(".toml") or Path(source).is_file() else builtin_scene(source)
    check_scene(scene, source=source)
    if resolution:
        scene = scene.with_resolution(*(parse_resolution(resolution) if isinstance(resolution, str) else checked_resolution(*resolution)))
    return scene


def parse_resolution(text):
    """ "640x480" -> (640, 480), with a one-line error naming the resolution."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ResolutionError(f"resolution {text}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    return checked_resolution(width, height, shown=text)


def checked_resolution(width, height, *, shown=None):
    """(W, H) as ints if both are whole and within limits, else a one-line error naming the resolution (as ``shown``)."""
    from .scene_file import MAX_RESOLUTION

    shown = shown or f"{width}x{height}"
    if any(isinstance(v, bool) or not isinstance(v, int) for v in (width, height)):
        raise ResolutionError(f"resolution {shown}: width and height must be whole numbers")
    if width <= 0 or height <= 0:
        raise ResolutionError(f"resolution {shown}: width and height must be positive")
    if width > MAX_RESOLUTION or height > MAX_RESOLUTION:
        raise ResolutionError(f"resolution {shown}: width and height must be at most {MAX_RESOLUTION}")
    return width, height
