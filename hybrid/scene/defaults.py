"""Defaults that follow a scene's scale: the camera, its near and far planes, a sun and the AO radius, from the meshes' bounds.

A scene file (TOML or glTF) may leave out its camera, the camera's near and
far planes, its lights and its AO radius. Engines' users bring scenes in
metres, centimetres and kilometres, so none of these is a fixed number:

- *what is framed*: the meshes' bounding box, without a mesh that dwarfs
  the rest (its diagonal over :data:`GROUND_FACTOR` times theirs: a ground
  plane or a sky box added around the subject);
- *camera*: on the framed box's bounding sphere seen from the front-right
  and above (:data:`VIEW_FROM`), far enough for the sphere to fill the
  vertical field of view (45 degrees) with a margin, looking at its centre;
- *near and far*: far past the farthest corner of the whole scene's box
  (:data:`FAR_MARGIN`), near half the way to the box where the eye is
  outside it, and never below a share of far (:data:`NEAR_SHARE`: a 24-bit
  depth buffer keeps about 3e-4 of the distance apart at 100 times near),
  so both scale with the scene;
- *sun*: 45 degrees above the horizon, shining from the camera's right, so
  its shadows fall across the view;
- *AO radius*: :data:`AO_RADIUS_SHARE` of the framed box's diagonal.

Each default the scene takes is said in one note (``Scene.notes``, printed
on stderr by the CLI), with the value chosen and where it came from.
"""

import numpy as np

GROUND_FACTOR = 10.0
VIEW_FROM = np.array([0.6, 0.45, 1.0]) / np.linalg.norm([0.6, 0.45, 1.0])
DEFAULT_FOV = 45.0
FRAME_MARGIN = 1.15  # the sphere's radius is this share of the half-height the view leaves it
FAR_MARGIN = 1.5
NEAR_SHARE = 1e-3
#: The AO radius as a share of the framed box's diagonal: the built-in scenes' radius of 1 against their 10-20 units.
AO_RADIUS_SHARE = 0.05


def framed_bounds(meshes):
    """(lo, hi) of the meshes to frame: all of them, less one whose box dwarfs the others' together (a ground, a sky box)."""
    boxes = [(m.vertices.min(axis=0), m.vertices.max(axis=0)) for m in meshes]
    if len(boxes) > 1:
        diagonals = [float(np.linalg.norm(hi - lo)) for lo, hi in boxes]
        largest = int(np.argmax(diagonals))
        rest = [box for i, box in enumerate(boxes) if i != largest]
        lo, hi = _union(rest)
        if diagonals[largest] > GROUND_FACTOR * float(np.linalg.norm(hi - lo)):
            return lo, hi
    return _union(boxes)


def default_camera(meshes, resolution):
    """The camera spec (eye, target, fov, resolution) framing ``meshes``, and the words that say so."""
    lo, hi = framed_bounds(meshes)
    centre, radius = (lo + hi) / 2.0, max(float(np.linalg.norm(hi - lo)) / 2.0, np.finfo(np.float64).tiny)
    distance = FRAME_MARGIN * radius / np.sin(np.radians(DEFAULT_FOV) / 2.0)
    eye = centre + VIEW_FROM * distance
    note = f"one looks at the meshes' centre {_text(centre)} from {_text(eye)}, framing their bounding sphere (radius {radius:.3g}) in a {DEFAULT_FOV:g} degree field of view"
    return {"eye": list(eye), "target": list(centre), "fov": DEFAULT_FOV, "resolution": list(resolution)}, note


def default_planes(eye, target, scene_lo, scene_hi):
    """(near, far) for a camera at ``eye`` looking at ``target``: far past the scene box's farthest corner, near half the way to the box."""
    corners = np.array([[x, y, z] for x in (scene_lo[0], scene_hi[0]) for y in (scene_lo[1], scene_hi[1]) for z in (scene_lo[2], scene_hi[2])])
    view = np.asarray(target, dtype=np.float64) - eye
    # Depth along the view; a camera with no view (its target at its eye, which the scene check refuses next) by distance.
    depths = (corners - eye) @ (view / np.linalg.norm(view)) if view.any() else np.linalg.norm(corners - eye, axis=1)
    reach = max(float(depths.max()), float(np.linalg.norm(scene_hi - scene_lo)) * 1e-3)
    far = FAR_MARGIN * reach
    to_box = float(np.linalg.norm(eye - np.clip(eye, scene_lo, scene_hi)))  # 0 with the eye inside the box
    return max(0.5 * to_box, NEAR_SHARE * far), far


def default_sun(eye, target, up):
    """The direction of a sun 45 degrees up, shining from the camera's right (its light travels down and to the left)."""
    forward = np.asarray(target, dtype=np.float64) - eye
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    return list(-(up + right) / np.sqrt(2.0))


def default_ao_radius(meshes):
    """:data:`AO_RADIUS_SHARE` of the framed box's diagonal."""
    lo, hi = framed_bounds(meshes)
    return AO_RADIUS_SHARE * float(np.linalg.norm(hi - lo))


def _union(boxes):
    return np.min([lo for lo, _ in boxes], axis=0), np.max([hi for _, hi in boxes], axis=0)


def _text(v):
    return "(" + ", ".join(f"{float(x):.3g}" for x in v) + ")"
