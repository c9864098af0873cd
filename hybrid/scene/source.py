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
    from .scene_file import load_scene_file

    if is_gltf(source):
        scene = load_gltf(source)
    else:
        scene = load_scene_file(source) if source.endswith(".toml") or Path(source).is_file() else builtin_scene(source)
    if resolution:
        width, height = parse_resolution(resolution) if isinstance(resolution, str) else resolution
        scene = scene.with_resolution(width, height)
    return scene


def parse_resolution(text):
    """ "640x480" -> (640, 480), with a one-line error naming the resolution."""
    from .scene_file import MAX_RESOLUTION

    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ResolutionError(f"resolution {text}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if width <= 0 or height <= 0:
        raise ResolutionError(f"resolution {text}: width and height must be positive")
    if width > MAX_RESOLUTION or height > MAX_RESOLUTION:
        raise ResolutionError(f"resolution {text}: width and height must be at most {MAX_RESOLUTION}")
    return width, height
