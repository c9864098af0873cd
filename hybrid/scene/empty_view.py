"""Why a light reaches no pixel the camera sees: the sentence a report gives where a comparison has no receivers.

A shadow comparison is taken over a light's receivers: the covered pixels
inside the light's reach that face it (:mod:`hybrid.truth.receivers`). Where
there is none, every share is "no receivers" (0 would read as a perfect
technique), and a user needs to know which setting emptied it. In the order
they are checked:

1. *Nothing covered.* The camera sees no surface: the scene lies behind the
   eye, past the far plane, before the near plane, or outside the field of
   view (each told from the view-space depths of the scene's bounding box).
2. *Outside the light's reach.* No covered point lies inside a spot's cone
   (or on an area light's emitting side).
3. *Facing away.* Every covered surface faces away from the light: it
   shines from behind everything the camera sees.

Each sentence names what was measured and the setting that changes it.
"""

import numpy as np


def why_no_receivers(scene, light, positions, coverage, normals):
    """The reason ``light`` has no receivers in this view, as one sentence; ``positions`` etc. are the G-buffer's (H, W[, 3])."""
    if not coverage.any():
        return why_nothing_covered(scene)
    points = positions[coverage].astype(np.float64)
    inside = light.illuminates(points)
    if not inside.any():
        if light.kind == "spot":
            return (f"no surface the camera sees is inside {light.name}'s cone ({light.fov:g} degrees toward {_vector(light.target)}): "
                    "aim the light at the scene (its target, or a wider fov)")  # fmt: skip
        return f"no surface the camera sees lies on {light.name}'s emitting side: turn its normal toward the scene"
    facing = np.einsum("ij,ij->i", normals[coverage][inside], light.to_light(points[inside])) > 0.0
    if not facing.any():
        toward = f"travelling along {_vector(light.direction)}" if light.kind == "directional" else f"at {_vector(light.position)}"
        return f"every surface the camera sees faces away from {light.name} ({toward}): it shines from behind them; turn the light (its direction or position)"
    return f"{light.name} reaches no surface the camera sees"


def why_nothing_covered(scene):
    """Why the camera sees no surface of ``scene``, from the view-space depths of the scene's bounding box."""
    camera = scene.camera
    depth = _box_depths(scene)
    if depth.max() <= 0.0:
        return "the camera sees no surface: the scene lies behind it; point the camera (its target) at the scene"
    if depth.max() > camera.far and depth.min() < camera.far:
        reach = depth.max()
        return (f"the camera sees no surface nearer than its far plane ({camera.far:g}; the scene reaches {reach:.3g} away): "
                f"raise the camera's far, e.g. far = {_round_up(1.5 * reach)}")  # fmt: skip
    if depth.min() >= camera.far:
        return (f"the camera sees no surface: the scene lies beyond the far plane ({camera.far:g}; its nearest point is {depth.min():.3g} away): "
                f"raise the camera's far, e.g. far = {_round_up(1.5 * depth.max())}")  # fmt: skip
    if depth.max() < camera.near:
        return f"the camera sees no surface: the scene lies before the near plane ({camera.near:g}); lower the camera's near or move the camera back"
    return "the camera sees no surface: the scene lies outside its field of view; point the camera (its target, fov) at the scene"


def _box_depths(scene):
    """View-space depth (distance along the view direction) of the 8 corners of the scene's bounding box."""
    lo, hi = scene.bounds()
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    return -(corners @ scene.camera.view_matrix().T)[:, 2]


def _vector(v):
    return "(" + ", ".join(f"{float(x):g}" for x in v) + ")"


def _round_up(value):
    """``value`` rounded up to one significant figure: a far plane a person would type."""
    magnitude = 10.0 ** np.floor(np.log10(value))
    return f"{np.ceil(value / magnitude) * magnitude:g}"
