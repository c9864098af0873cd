"""Hard cases: built-in scenes made to break naive implementations.

Each scene's docstring says what makes it hard. They are built-ins like
any other (``hybrid analyze grazing-light``), listed by ``hybrid
scenes``; ``tests/test_hard_cases.py`` runs every technique that applies
on each and holds what must stay true: every output finite, the truth
invariant, small changes of the light giving small changes of the metrics.
The hard cases of scale (``pillars-far``, ``pillars-tiny``) and of thin
geometry (``thin-walls``) live with the other built-ins
(:mod:`hybrid.scene.builtin`).
"""

import math
from dataclasses import replace

import numpy as np

from .model import Mesh
from .primitives import box, ground
from .scene_file import scene_from_dict

#: The grazing light's elevation above the ground, in degrees.
GRAZING_ELEVATION = 0.5


def _camera(eye, target, *, near=0.1, far=100.0, fov=45):
    return {"eye": eye, "target": target, "fov": fov, "resolution": [320, 240], "near": near, "far": far}


def _posts():
    """Five posts on a 24-unit ground: the casters most hard cases share."""
    return [ground(24.0)] + [box(f"post{i}", [0.6, h, 0.6], [x, h / 2, z]) for i, (x, z, h) in enumerate([(-4, -3, 3.0), (-1.5, -5, 4.5), (2.5, -2.5, 2.0), (0.5, 1.0, 1.2), (-3, 1.5, 0.8)])]


def sun(elevation_degrees, azimuth_degrees=35.0):
    """The direction a sun shines at ``elevation_degrees`` above the horizon, from ``azimuth_degrees`` around y."""
    e, a = math.radians(elevation_degrees), math.radians(azimuth_degrees)
    return [-math.cos(e) * math.sin(a), -math.sin(e), -math.cos(e) * math.cos(a)]


def grazing_light():
    """The sun half a degree above the horizon: shadows 115 times longer than their casters, the ground lit at N.L = 0.009.

    The ground's depth slope in the light's view is about 115: a constant
    depth bias either floods the ground with acne or detaches every shadow
    (peter-panning), and a slope-scaled one is all that separates them.
    """
    return {"name": "grazing-light", "camera": _camera([0, 6, 12], [0, 0, -2]), "mesh": _posts(),
            "light": [{"name": "sun", "type": "directional", "direction": sun(GRAZING_ELEVATION)}]}  # fmt: skip


def dueling_frusta():
    """The sun shines toward the camera: near the eye one shadow-map texel covers hundreds of pixels.

    The light's and the camera's frusta face each other, the case where a
    uniform map is worst and a perspective warp (LiSPSM) can do nothing.
    """
    return {"name": "dueling-frusta", "camera": _camera([0, 2.5, 9], [0, 0.5, -4]), "mesh": _posts(),
            "light": [{"name": "sun", "type": "directional", "direction": [0.05, -0.45, 1.0]}]}  # fmt: skip


def near_far():
    """near 0.001, far 10,000: a depth range of 1e7, with posts from 0.5 to 5,000 units away.

    A standard float32 depth buffer keeps about 1/1000 of its precision
    beyond the first metres; G-buffer positions and the shadow maps' fit
    must not follow the near plane into it.
    """
    posts = [box(f"post{i}", [0.2 * d**0.5, 0.5 * d**0.5, 0.2 * d**0.5], [0.3 * d**0.5, 0.25 * d**0.5, -d]) for i, d in enumerate([0.5, 5, 50, 500, 5000])]
    return {"name": "near-far", "camera": _camera([0, 0.4, 0], [0, 0.3, -10], near=1e-3, far=1e4, fov=60), "mesh": [ground(12000.0, 1.0)] + posts,
            "light": [{"name": "sun", "type": "directional", "direction": [0.4, -1.0, 0.3]}]}  # fmt: skip


def coplanar():
    """Coincident faces: a decal slab whose top is the ground's top, and a box standing on a face of the same plane.

    Two surfaces at the same depth z-fight in the G-buffer and in every
    shadow map; the truth must agree on either (both are lit alike).
    """
    return {"name": "coplanar", "camera": _camera([0, 5, 9], [0, 0, -1]), "mesh": [ground(16.0), box("decal", [4.0, 0.3, 4.0], [0, -0.15, 0]), box("block", [1.0, 1.0, 1.0], [1.0, 0.5, 0.5])],
            "light": [{"name": "sun", "type": "directional", "direction": [0.5, -1.0, 0.35]}]}  # fmt: skip


def degenerate_triangles():
    """A fence of needles (triangles 1e-4 wide and 2 tall) beside zero-area triangles (repeated and collinear vertices).

    Normals of zero-area triangles are 0/0; slivers are thinner than any
    texel and than float32's spacing of their own coordinates. Nothing may
    turn into NaN, and the needles, too thin for the raster, must not make
    the truth disagree with itself.
    """
    scene = scene_from_dict({"name": "degenerate-triangles", "camera": _camera([0, 3, 7], [0, 0.6, -1]), "mesh": [ground(12.0), box("block", [0.8, 0.8, 0.8], [-2.0, 0.4, -1.0])],
                             "light": [{"name": "sun", "type": "directional", "direction": [0.3, -1.0, -0.6]}]}, source="builtin:degenerate-triangles")  # fmt: skip
    # A scene file cannot spell these triangles: they are added as a mesh.
    return replace(scene, meshes=scene.meshes + (_degenerate_mesh(),))


def _degenerate_mesh():
    """Needles in a row, a triangle with a repeated vertex and one with collinear vertices (Mesh, float64)."""
    vertices, faces = [], []
    for i in range(12):
        x = -1.0 + 0.2 * i
        base = len(vertices)
        vertices += [[x, 0.0, 0.0], [x + 1e-4, 0.0, 0.0], [x, 2.0, 0.0]]
        faces += [[base, base + 1, base + 2], [base, base + 2, base + 1]]  # both windings: seen from either side
    base = len(vertices)
    vertices += [[1.5, 0.5, 0.5], [1.5, 0.5, 0.5], [2.0, 1.0, 0.5], [1.0, 0.2, 1.0], [1.5, 0.4, 1.0], [2.0, 0.6, 1.0]]
    faces += [[base, base + 1, base + 2], [base + 3, base + 4, base + 5]]
    return Mesh(name="needles", vertices=np.array(vertices, dtype=np.float64), faces=np.array(faces, dtype=np.int64))


def camera_in_shadow():
    """The camera stands in the shadow of a wide roof: every shadow volume it is inside reaches the near plane.

    Counting volume faces in front of each pixel (z-pass) is off by one
    for every volume around the eye, inverting the whole image; counting
    those behind (z-fail, Carmack's reverse) is not.
    """
    return {"name": "camera-in-shadow", "camera": _camera([0, 1.6, 4], [0, 0.8, -3]), "mesh": [ground(24.0), box("roof", [10.0, 0.2, 10.0], [0, 4.0, 1.0]), box("block", [1.0, 1.2, 1.0], [1.5, 0.6, -4.5])],
            "light": [{"name": "sun", "type": "directional", "direction": [0.0, -1.0, 0.25]}]}  # fmt: skip


def light_inside_object():
    """A point light inside a closed box on the ground: everything the camera sees outside it is in shadow.

    A light inside a caster sees only the caster's inside; a method that
    culls back faces, or clamps depth at the light, lets light out.
    """
    return {"name": "light-inside-object", "camera": _camera([0, 4, 8], [0, 0.5, 0]), "mesh": [ground(16.0), box("lantern", [1.0, 1.0, 1.0], [0, 1.0, 0])],
            "light": [{"name": "bulb", "type": "point", "position": [0.0, 1.0, 0.0]}]}  # fmt: skip


def receiver_at_near_plane():
    """A spot light 0.02 above a table top: receivers at the map's near plane, where a perspective depth has its precision and a linear one does not.

    The table top is lit at N.L = 1 a hair from the light and the floor far
    below; both must stay free of acne.
    """
    return {"name": "receiver-at-near-plane", "camera": _camera([0, 3, 5], [0, 0.5, 0]), "mesh": [ground(12.0), box("table", [2.0, 0.1, 2.0], [0, 0.95, 0]), box("cup", [0.2, 0.3, 0.2], [0.4, 1.15, 0.2])],
            "light": [{"name": "lamp", "type": "spot", "position": [0.0, 1.02, 0.0], "target": [0.3, 0.0, 0.3], "fov": 150.0}]}  # fmt: skip


def many_lights():
    """Eight lights of three kinds over the posts: every per-light pass, name and report row multiplies."""
    lights = [{"name": f"sun{i}", "type": "directional", "direction": sun(20 + 15 * i, 90 * i)} for i in range(4)]
    lights += [{"name": f"spot{i}", "type": "spot", "position": [6 * math.cos(i), 7.0, 6 * math.sin(i)], "target": [0, 0, -2], "fov": 70.0} for i in range(2)]
    lights += [{"name": f"point{i}", "type": "point", "position": [3.0 - 6 * i, 5.0, 2.0]} for i in range(2)]
    return {"name": "many-lights", "camera": _camera([0, 6, 12], [0, 1, -2]), "mesh": _posts(), "light": lights}


def no_receivers():
    """The sun shines straight up from below the ground: no pixel faces it (the posts' sides are edge-on), so there is nothing to measure, which is not a perfect score."""
    return {"name": "no-receivers", "camera": _camera([0, 6, 12], [0, 1, -2]), "mesh": _posts(),
            "light": [{"name": "sun", "type": "directional", "direction": [0.0, 1.0, 0.0]}]}  # fmt: skip


#: name: (what makes it hard, the maker of its scene dict or Scene), as :data:`hybrid.scene.builtin.BUILTIN_SCENES` lists them.
HARD_CASES = {
    "grazing-light": ("hard case: the sun 0.5 degrees above the horizon; depth slopes of 115", grazing_light),
    "dueling-frusta": ("hard case: the sun shines toward the camera; a texel covers hundreds of pixels", dueling_frusta),
    "near-far": ("hard case: near 0.001, far 10,000; posts from 0.5 to 5,000 units away", near_far),
    "coplanar": ("hard case: coincident faces, a decal flush with the ground and a box on it", coplanar),
    "degenerate-triangles": ("hard case: needles 1e-4 wide and zero-area triangles", degenerate_triangles),
    "camera-in-shadow": ("hard case: the camera inside a roof's shadow volume (z-pass inverts it)", camera_in_shadow),
    "light-inside-object": ("hard case: a point light inside a closed box; all outside is shadow", light_inside_object),
    "receiver-at-near-plane": ("hard case: a spot light 0.02 above a table top", receiver_at_near_plane),
    "many-lights": ("hard case: eight lights of three kinds", many_lights),
    "no-receivers": ("hard case: the sun shines from below; nothing to measure", no_receivers),
}
