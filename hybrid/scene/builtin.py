"""Built-in procedural scenes, each a scene dict in the TOML layout.

They pass through the same validation as a user's scene file, so a built-in
scene is exactly what the equivalent TOML would give. All meshes are closed
(the ground is a thin slab, not a single-sided quad) so that techniques that
need closed casters, like shadow volumes, can use every built-in scene; the
one exception is the needles of the hard case ``degenerate-triangles``.
The hard cases of scale (``pillars-far``, ``pillars-tiny``) are pillars
transformed (:meth:`~hybrid.scene.model.Scene.transformed`); the other
hard cases are in :mod:`hybrid.scene.hard_cases`.
"""

from dataclasses import replace

from ..core.results import DEFAULT_AO_RADIUS
from .hard_cases import HARD_CASES
from .model import Scene
from .primitives import box, ground, sphere
from .scene_file import SceneError, scene_from_dict

# sphere-over-plane has nothing within an AO radius of its receivers: it calls for hard shadows only.
AO_AND_SHADOWS = ["hard_shadows", "ambient_occlusion"]

DEFAULT_SCENE = "pillars"


def _pillars():
    meshes = [ground(24.0)]
    for i, (x, z, h) in enumerate([(-4, -3, 3.0), (-1.5, -5, 4.5), (2.5, -2.5, 2.0), (5, -6, 5.0), (-6, -7, 2.5)]):
        meshes.append(box(f"pillar{i}", [0.8, h, 0.8], [x, h / 2, z]))
    for i, (x, z, r) in enumerate([(0.5, 1.0, 0.8), (-3.0, 1.5, 0.6), (3.5, 1.5, 1.0)]):
        meshes.append(sphere(f"ball{i}", r, [x, r + 0.25, z], subdivisions=3))
    return {
        "name": "pillars",
        "effects": AO_AND_SHADOWS,
        "camera": {"eye": [0, 6, 12], "target": [0, 1, -2], "fov": 45, "resolution": [640, 480], "near": 0.1, "far": 100},
        "mesh": meshes,
        "light": [{"name": "sun", "type": "directional", "direction": [0.55, -1.0, 0.45]}],
    }


def _sphere_over_plane():
    return {
        "name": "sphere-over-plane",
        "camera": {"eye": [0, 5, 7], "target": [0, 0.5, 0], "fov": 40, "resolution": [512, 384], "near": 0.1, "far": 50},
        "mesh": [ground(10.0), sphere("sphere", 1.0, [0, 2, 0], subdivisions=5)],
        "light": [{"name": "sun", "type": "directional", "direction": [0, -1, 0]}],
    }


def _spot_room():
    wall = 0.2
    meshes = [
        box("floor", [8, wall, 8], [0, -wall / 2, 0]),
        box("ceiling", [8, wall, 8], [0, 4 + wall / 2, 0]),
        box("back-wall", [8, 4, wall], [0, 2, -4 - wall / 2]),
        box("left-wall", [wall, 4, 8], [-4 - wall / 2, 2, 0]),
        box("right-wall", [wall, 4, 8], [4 + wall / 2, 2, 0]),
        box("table", [2.0, 0.9, 1.2], [0.3, 0.45, -1.0]),
        sphere("ball", 0.5, [-1.6, 0.5, 0.2], subdivisions=4),
        box("column", [0.5, 2.6, 0.5], [1.9, 1.3, 0.6]),
    ]
    return {
        "name": "spot-room",
        "effects": AO_AND_SHADOWS,
        "camera": {"eye": [0, 2.2, 7.5], "target": [0, 1.2, -1.5], "fov": 50, "resolution": [512, 384], "near": 0.1, "far": 40},
        "mesh": meshes,
        "light": [{"name": "spot", "type": "spot", "position": [-1.0, 3.6, 1.5], "target": [0.2, 0, -0.8], "fov": 75}],
    }


def _point_room():
    """spot-room lit by a bare bulb where its spot hangs: a point light, which shines on every wall (cube maps)."""
    scene = _spot_room()
    spot = scene["light"][0]
    return {**scene, "name": "point-room", "light": [{"name": "bulb", "type": "point", "position": spot["position"]}]}


def _stacked_casters():
    """A slab 1 above the ground and a plate 10 above it, their shadows meeting on the ground: moment shadow maps bleed light there.

    In the sun's view (45 degrees) the plate's edge touches the slab's, so a
    moment map's filter at the seam sees both depths; on the ground just
    inside the slab's shadow, Chebyshev's bound for two depths so far apart
    lets light through where both shadow it. The slab's shadow lies beside
    it, in the camera's view.
    """
    meshes = [
        ground(24.0),
        box("slab", [3.0, 0.05, 3.0], [1.5, 1.0, 0.0]),
        box("plate", [3.0, 0.1, 3.0], [-4.5, 10.0, 0.0]),
    ]
    return {
        "name": "stacked-casters",
        "camera": {"eye": [4.5, 5.0, 6.0], "target": [4.0, 0.0, 0.0], "fov": 45, "resolution": [480, 360], "near": 0.1, "far": 60},
        "mesh": meshes,
        "light": [{"name": "sun", "type": "directional", "direction": [1.0, -1.0, 0.0]}],
    }


def _translucent_panes():
    """Three tinted panes stacked over the ground, a glass ball and an opaque post under the sun.

    The panes overlap by half, so a light ray crosses up to six translucent
    surfaces (each pane is a closed slab: a top and a bottom) before it
    reaches the ground; the camera sees the panes' tops, which lie *between*
    layers. A deep shadow map with fewer layers than surfaces above a
    receiver merges the rest into its last layer and darkens the receiver
    with surfaces below it: the error falls with the layer count.
    """
    panes = [("pane-low", 1.0, -0.8, 0.3), ("pane-mid", 1.8, 0.0, 0.5), ("pane-high", 2.6, 0.8, 0.4)]
    meshes = [ground(16.0)]
    meshes += [{**box(name, [2.5, 0.05, 2.5], [x, y, 0.0]), "opacity": alpha} for name, y, x, alpha in panes]
    meshes += [{**sphere("glass-ball", 0.6, [2.8, 0.6, 1.8]), "opacity": 0.35}, box("post", [0.5, 1.6, 0.5], [-2.8, 0.8, 1.2])]
    return {
        "name": "translucent-panes",
        "camera": {"eye": [0.5, 7.0, 8.0], "target": [0.0, 1.0, 0.0], "fov": 45, "resolution": [480, 360], "near": 0.1, "far": 60},
        "mesh": meshes,
        "light": [{"name": "sun", "type": "directional", "direction": [0.3, -1.0, 0.2]}],
    }


def _long_field():
    """Poles from 2 to 450 units ahead, each bigger with distance, under a low sun from the side."""
    meshes = [box("ground", [1200.0, 0.2, 1200.0], [0, -0.1, -500.0])]
    distance = 2.0
    for i in range(60):
        width, height = 0.1 + 0.01 * distance, 0.6 + 0.04 * distance
        x = (((i * 0.618034) % 1.0) - 0.5) * 0.9 * distance  # spread across the view (golden-ratio sequence)
        meshes.append(box(f"pole{i}", [width, height, width], [x, height / 2, -distance]))
        distance *= 1.1
    return {
        "name": "long-field",
        "effects": AO_AND_SHADOWS,
        "camera": {"eye": [0, 1.7, 0], "target": [0, 0.2, -40], "fov": 55, "resolution": [640, 360], "near": 0.1, "far": 500},
        "mesh": meshes,
        "light": [{"name": "sun", "type": "directional", "direction": [1.0, -0.35, 0.15]}],
    }


def _long_field_walk():
    """long-field with the camera walking 1.6 units ahead and half a unit aside while turning 5 degrees: cascades that refit every frame shimmer."""
    scene = _long_field()
    camera = scene["camera"]
    eye, target = camera["eye"], camera["target"]
    keyframes = [{"eye": eye, "target": target}, {"eye": [eye[0] + 0.6, eye[1], eye[2] - 1.6], "target": [target[0] + 4.0, target[1], target[2] - 1.6]}]
    return {**scene, "name": "long-field-walk", "camera_path": {"frames": 16, "keyframes": keyframes}}


def _corner_room():
    """Ambient occlusion's cases: creases, a resting sphere, thin slats, an overhang, edges over empty space."""
    meshes = [
        box("floor", [7.0, 0.2, 6.0], [0.5, -0.1, 0.0]),  # ends in mid-air at x = 4 and z = 3
        box("back-wall", [7.0, 3.5, 0.2], [0.5, 1.75, -3.1]),
        box("left-wall", [0.2, 3.5, 6.0], [-3.1, 1.75, 0.0]),
        box("shelf", [1.8, 0.08, 0.45], [1.6, 1.5, -2.775]),  # an overhang on the back wall
        sphere("ball", 0.6, [-1.4, 0.6, -0.9], subdivisions=4),  # resting on the floor
        box("block", [0.8, 1.6, 0.8], [3.1, 0.8, 0.4]),  # near the floor's edge: empty space behind
    ]
    for i in range(8):  # a screen of thin slats, gaps narrower than the AO radius
        meshes.append(box(f"slat{i}", [0.05, 1.3, 0.4], [0.3 + 0.15 * i, 0.65, -1.6]))
    return {
        "name": "corner-room",
        "effects": AO_AND_SHADOWS,
        "camera": {"eye": [3.9, 2.5, 5.4], "target": [-0.4, 0.5, -1.5], "fov": 50, "resolution": [512, 384], "near": 0.1, "far": 40},
        "mesh": meshes,
        "light": [{"name": "sun", "type": "directional", "direction": [-0.4, -1.0, -0.3]}],
    }


# screened-corner's posts stand this far before the back wall (their backs 1.25 from it): more than the AO radius of 1,
# so that one layer's range check refuses them where they hide the crease behind.
POST_GAP = 1.5


def _screened_corner():
    """Posts before a room's corner, and a crate hidden behind one: occluders the first depth layer hides (multi-layer AO).

    Beside each post the camera sees the crease of the floor and the back
    wall, darkened by the floor and the wall behind the post; a single-layer
    screen-space AO samples the post there, more than the AO radius in front,
    and drops it (its range check), so the crease reads open. The crate
    behind the second post darkens the floor beside it, and the camera never
    sees it. Depth peeling finds both (:mod:`hybrid.techniques.screen_space_ao`).
    """
    wall, depth = 0.2, -2.5  # the back wall's face
    meshes = [
        box("floor", [8.0, 0.2, 6.0], [0.0, -0.1, -0.5]),
        box("back-wall", [8.0, 2.6, wall], [0.0, 1.3, depth - wall / 2]),
        box("left-wall", [wall, 2.6, 5.0], [-3.0 - wall / 2, 1.3, 0.0]),
        box("crate", [0.45, 0.45, 0.45], [-0.4, 0.225, depth + POST_GAP - 0.6]),
    ]
    for i, x in enumerate((-1.8, -0.4, 1.0, 2.4)):
        meshes.append(box(f"post{i}", [0.5, 2.2, 0.5], [x, 1.1, depth + POST_GAP]))
    return {
        "name": "screened-corner",
        "effects": ["ambient_occlusion"],
        "camera": {"eye": [0.6, 1.4, 4.2], "target": [-0.3, 0.5, -2.5], "fov": 50, "resolution": [320, 240], "near": 0.1, "far": 40},
        "mesh": meshes,
        "light": [{"name": "sun", "type": "directional", "direction": [-0.3, -1.0, -0.4]}],
    }


# Sphere centres above the plane in spheres-under-area-light: the blocker-receiver distances.
BLOCKER_HEIGHTS = (0.6, 1.2, 1.8)
# The light is high above and the spheres close to its axis, so that each shadow sees the
# disk nearly face-on (14 degrees off axis at most): the penumbrae differ by height alone.
AREA_LIGHT_HEIGHT = 8.0
AREA_LIGHT_RADIUS = 1.0


def _spheres_under_area_light():
    """Three equal spheres at three heights under a disk light: penumbrae that widen with the blocker's height."""
    meshes = [ground(14.0)]
    for i, height in enumerate(BLOCKER_HEIGHTS):
        meshes.append(sphere(f"ball{i}", 0.3, [(i - 1) * 1.6, height, 0.0], subdivisions=5))
    return {
        "name": "spheres-under-area-light",
        "effects": ["soft_shadows"],
        "camera": {"eye": [0, 5.0, 4.0], "target": [0, 0.0, 0.0], "fov": 50, "resolution": [480, 360], "near": 0.1, "far": 50},
        "mesh": meshes,
        "light": [{"name": "disk", "type": "area", "shape": "disk", "radius": AREA_LIGHT_RADIUS, "position": [0, AREA_LIGHT_HEIGHT, 0], "normal": [0, -1, 0]}],
        "penumbra_probe": [{"light": "disk", "blocker": [(i - 1) * 1.6, height, 0.0]} for i, height in enumerate(BLOCKER_HEIGHTS)],
    }


def _long_light_room():
    """A room lit by a long, thin ceiling panel: penumbrae wide across the panel, narrow along it."""
    wall = 0.2
    meshes = [
        box("floor", [8, wall, 8], [0, -wall / 2, 0]),
        box("back-wall", [8, 3.5, wall], [0, 1.75, -4 - wall / 2]),
        box("left-wall", [wall, 3.5, 8], [-4 - wall / 2, 1.75, 0]),
        box("table", [1.6, 0.1, 1.0], [0.0, 0.9, -0.8]),
        box("leg", [0.1, 0.9, 0.1], [0.0, 0.45, -0.8]),
        box("block", [0.5, 1.2, 0.5], [-1.8, 0.6, 0.6]),
    ]
    return {
        "name": "long-light-room",
        "effects": ["soft_shadows"],
        "camera": {"eye": [3.2, 2.6, 5.0], "target": [-0.5, 0.6, -1.0], "fov": 50, "resolution": [480, 360], "near": 0.1, "far": 40},
        "mesh": meshes,
        "light": [{"name": "panel", "type": "area", "shape": "rect", "size": [3.0, 0.2], "position": [0, 3.3, -0.5], "normal": [0, -1, 0], "tangent": [1, 0, 0]}],
    }


# The thin parts of thin-walls, against its approximations' cells (the scene is about 12 long:
# the default grid of 96 cells makes a cell 0.125): a roof and a wall a tenth of a cell thick, and a
# pole a fifth of a cell wide.
THIN = 0.0125


def _thin_walls():
    """A shed with a roof and a back wall far thinner than a voxel, and a thin pole: where scene approximations leak."""
    meshes = [
        ground(12.0),
        box("roof", [3.0, THIN, 3.0], [0.0, 1.6, 0.0]),
        box("back-wall", [3.0, 1.6, THIN], [0.0, 0.8, -1.5]),
        box("side-wall", [THIN, 1.6, 3.0], [-1.5, 0.8, 0.0]),
        box("pole", [2 * THIN, 2.0, 2 * THIN], [2.6, 1.0, 0.8]),
        box("block", [0.6, 0.6, 0.6], [0.4, 0.3, -0.6]),
    ]
    return {
        "name": "thin-walls",
        "effects": AO_AND_SHADOWS,
        "ambient": 0.15,
        "camera": {"eye": [3.2, 2.2, 5.2], "target": [0.0, 0.6, -0.4], "fov": 50, "resolution": [480, 360], "near": 0.1, "far": 40},
        "mesh": meshes,
        "light": [{"name": "sun", "type": "directional", "direction": [-0.35, -1.0, -0.5]}],
    }


def _pillars_far():
    """pillars a million units from the origin: float32 world coordinates would round it to 0.06 (it is made camera-relative)."""
    return replace(builtin_scene("pillars").transformed(offset=(1e6, 1e6, -1e6)), name="pillars-far")


def _pillars_tiny():
    """pillars a hundred thousand times smaller: the paper's absolute ray offset would be a gap in it (the offset scales)."""
    return replace(builtin_scene("pillars").transformed(scale=1e-5), name="pillars-tiny")


BUILTIN_SCENES = {
    "pillars": ("ground, boxes and spheres under a directional sun (the default)", _pillars),
    "sphere-over-plane": ("a sphere over a plane under a vertical sun: the shadow is a closed-form disk", _sphere_over_plane),
    "spot-room": ("a spot light in a room with a table, a ball and a column", _spot_room),
    "point-room": ("spot-room lit by a point light where its spot hangs: shadows on every wall", _point_room),
    "stacked-casters": ("light bleeding: a high plate beside a low slab, the seam between them under the sun", _stacked_casters),
    "translucent-panes": ("translucent casters: three tinted panes stacked over the ground, a glass ball; deep shadow maps' layers", _translucent_panes),
    "long-field": ("near 0.1, far 500: poles from near to far under a low sun; one uniform map fails", _long_field),
    "long-field-walk": ("long-field along a 16-frame camera path: the shadow maps' flicker (stable cascades: pssm.stabilize)", _long_field_walk),
    "corner-room": ("for AO: creases, a sphere on the floor, thin slats, an overhang, edges over empty space", _corner_room),
    "screened-corner": ("for AO: posts before a room's corner and a crate behind one; the first depth layer hides what darkens the crease", _screened_corner),
    "spheres-under-area-light": ("soft shadows: three spheres at three heights under a disk light; penumbrae widen with height", _spheres_under_area_light),
    "long-light-room": ("soft shadows: a room under a long thin ceiling panel; penumbrae wide across it, narrow along it", _long_light_room),
    "pillars-far": ("hard case: pillars moved a million units away; the same images and truth as pillars", _pillars_far),
    "pillars-tiny": ("hard case: pillars scaled by 1e-5; the same shadows and truth as pillars (AO radii are world units)", _pillars_tiny),
    "thin-walls": ("where scene approximations fail: a shed whose roof and walls are a tenth of a voxel thick, a thin pole", _thin_walls),
    **HARD_CASES,
}


def builtin_scene(name):
    """The built-in scene called ``name``."""
    if name not in BUILTIN_SCENES:
        known = ", ".join(BUILTIN_SCENES)
        raise SceneError(f"unknown built-in scene '{name}' (known: {known}; or give a .toml file)")
    made = BUILTIN_SCENES[name][1]()
    if isinstance(made, Scene):
        return made
    return scene_from_dict({"ao_radius": DEFAULT_AO_RADIUS, **made}, source=f"builtin:{name}")  # authored at the AO radius of 1
