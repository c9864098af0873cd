"""Scene parameters a sweep varies beside technique options: ``light.<name>.<key>=value``.

A light's size sets its penumbrae, so how a soft-shadow technique's error
grows with the light is a sweep over the scene, not over the technique:
each value is another scene, with its own truth. The keys are those of an
area light in a scene file:

- ``radius``: a disk's or sphere's radius;
- ``width``, ``height``: a rectangle's sides;
- ``intensity``: the radiance, of any light.
"""

from dataclasses import replace

import numpy as np

from ..core.errors import HybridError

PREFIX = "light."
KEYS = ("radius", "width", "height", "intensity")


def is_scene_parameter(target):
    """True for ``light.<name>.<key>``: a parameter of the scene, not of a technique."""
    return target.startswith(PREFIX)


def parse_scene_setting(text):
    """``"light.disk.radius=0.5"`` -> ``("light.disk.radius", 0.5)``; one line naming what is wrong otherwise."""
    target, equals, raw = text.partition("=")
    parts = target.split(".")
    if not equals or len(parts) != 3 or not parts[1]:
        raise HybridError(f"{text}: a scene parameter is light.NAME.KEY=VALUE (KEY one of {', '.join(KEYS)})")
    if parts[2] not in KEYS:
        raise HybridError(f"{text}: unknown light key '{parts[2]}' (known: {', '.join(KEYS)})")
    try:
        value = float(raw)
    except ValueError:
        raise HybridError(f"{text}: '{raw}' is not a number") from None
    if not np.isfinite(value) or value <= 0.0:
        raise HybridError(f"{text}: must be a positive finite number")
    return target, value


def describe(settings):
    """``light.disk.radius=0.5, light.disk.intensity=2`` of (target, value) pairs, sorted: how a scene variant is named."""
    return ", ".join(f"{target}={value:g}" for target, value in sorted(settings))


def apply_scene_settings(scene, settings):
    """``scene`` with each ``(light.<name>.<key>, value)`` of ``settings`` applied to its light."""
    lights = list(scene.lights)
    for target, value in settings:
        _, name, key = target.split(".")
        index = next((i for i, light in enumerate(lights) if light.name == name), None)
        if index is None:
            raise HybridError(f"{target}: the scene has no light '{name}' (its lights: {', '.join(light.name for light in lights)})")
        lights[index] = _set(lights[index], key, value, target)
    return replace(scene, lights=tuple(lights))


def _set(light, key, value, target):
    if key == "intensity":
        return replace(light, intensity=value)
    shape = getattr(light, "shape", None)
    if key == "radius" and shape in ("disk", "sphere"):
        return replace(light, size=(value,))
    if key in ("width", "height") and shape == "rect":
        size = list(light.size)
        size["width height".split().index(key)] = value
        return replace(light, size=tuple(size))
    kind = f"a {shape} light" if shape else f"a {light.kind} light"
    raise HybridError(f"{target}: '{light.name}' is {kind}, which has no {key}")
