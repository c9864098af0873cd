"""Everything another renderer needs to draw hybrid's exact view of a scene, in documented conventions.

``export_scene(scene, out, gbuffer)`` writes:

=================  ==============================================================
file               content
=================  ==============================================================
``scene.glb``      the scene for an engine (:mod:`hybrid.external.glb`): a node per mesh, named as it, flat normals, the camera, the lights (``KHR_lights_punctual``); hybrid reads it back to the same G-buffer and lights
``scene.ply``      all triangles with float64 vertices (the scene's own precision: the round trip is exact)
``camera.json``    camera and lights: view and projection matrices, viewport, the conventions below, and per light the frustum hybrid's own shadow map is fitted to (``shadow_map``)
``gbuffer.exr``    hybrid's G-buffer: ``position.X/Y/Z``, ``normal.X/Y/Z``, depth as ``Z``, ``coverage.Y``
``scene.toml``     a scene file that rebuilds this scene from ``scene.ply`` (the round trip)
``manifest.json``  the files above (:mod:`hybrid.report.report_set`)
=================  ==============================================================

The folder is one set, as an analysis report's (:mod:`hybrid.report.report_set`):
the files are staged beside it and swapped in whole, under a lock, so it
holds the previous export or this one, never a mix nor a temporary file
(a killed export's staged folder is removed by the next); a folder that
holds files no export writes is refused, not replaced. A folder that cannot
be written (under a file, read-only) is one line naming it, before anything
is written (:func:`hybrid.report.out_folder.writable_folder`).

Conventions (``camera.json`` repeats them): right-handed world, y up; the
view matrix maps world to camera space, where the camera looks down -z;
matrices are row-major and act on column vectors, ``clip = projection @
view @ [x, y, z, 1]``; NDC z in [-1, 1] (OpenGL); viewport (0, 0, W, H);
pixel (x, y) covers [x, x + 1) x [y, y + 1) with its centre at (x + 0.5,
y + 0.5), *row 0 at the top* of the image (NDC y = +1), so a buffer read
with glReadPixels (row 0 at the bottom) must be flipped. Depth in the
G-buffer is the view-space distance along -z (linear), inf where nothing is hit.

A light's ``shadow_map`` is fitted as hybrid's built-in maps fit theirs,
by the same functions (:mod:`hybrid.raster.light_space`) on the same
G-buffer points: ``fit_light`` (``shadow_map`` for a sun or spot, without
``stabilize``; ``pcf_soft`` and ``pcss`` for an area light), ``fit_cube``
for a point light (``cube_map``: ``faces``, one per axis). Each frustum
has ``view`` and ``projection`` in the camera's conventions, the light
view's ``eye``, ``target`` and ``up`` (a three.js shadow camera's
position, look-at and up), and ``orthographic`` (``left``, ``right``,
``bottom``, ``top``, ``near``, ``far`` in light view space, as
``light.shadow.camera`` takes them) or ``perspective`` (``fov_y_degrees``,
``aspect``, ``near``, ``far``). The fit does not depend on the map's size.
"""

import json
import math
from dataclasses import replace

import numpy as np

from ..core import names
from ..core.errors import HybridError
from ..raster.light_space import CUBE_FACES, fit_cube, fit_light
from ..report.atomic import atomic_write_bytes, atomic_write_text
from ..report.exr import write_exr
from ..report.out_folder import writable_folder, writing
from ..report.report_set import MANIFEST, hold, publish
from .glb import scene_glb

CONVENTIONS = {
    "handedness": "right-handed world, y up; the camera looks down -z in view space",
    "matrices": "row-major 4x4 acting on column vectors: clip = projection @ view @ [x, y, z, 1]",
    "depth_range": "OpenGL NDC z in [-1, 1]",
    "viewport": "(0, 0, width, height)",
    "pixel_centres": "pixel (x, y) has its centre at (x + 0.5, y + 0.5)",
    "rows": "row 0 is the top of the image (NDC y = +1): flip buffers read with glReadPixels",
    "values": "visibility and AO in [0, 1]: 1 lit / open, 0 shadowed / occluded",
}
FILES = ("scene.glb", "scene.ply", "camera.json", "gbuffer.exr", "scene.toml")
# The fits record a map's size in the frustum but do not depend on it.
FIT_SIZE = 1


def camera_document(scene, gbuffer):
    """camera.json as a dict: the camera's matrices and parameters, the lights with their shadow-map frusta, the conventions.

    ``scene`` is as loaded (relative to its ``origin``) and ``gbuffer`` its
    G-buffer, whose points the shadow maps are fitted to; everything
    written is in the scene file's coordinates.
    """
    world = scene.in_world()
    camera = world.camera
    frusta = shadow_frusta(scene, gbuffer[names.POSITION][gbuffer[names.COVERAGE]])
    return {
        "conventions": CONVENTIONS,
        "resolution": [camera.width, camera.height],
        "viewport": [0, 0, camera.width, camera.height],
        "view": camera.view_matrix().tolist(),
        "projection": camera.projection_matrix().tolist(),
        "eye": list(map(float, camera.eye)),
        "target": list(map(float, camera.target)),
        "up": list(map(float, camera.up)),
        "fov_y_degrees": camera.fov_y,
        "near": camera.near,
        "far": camera.far,
        "lights": [{**_light(light), "shadow_map": _shadow_map(light, frusta[light.name])} for light in world.lights],
    }


def _light(light):
    entry = {"name": light.name, "type": light.kind, "intensity": light.intensity}
    for key in ("direction", "position", "target", "normal", "tangent"):
        if hasattr(light, key):
            entry[key] = list(map(float, getattr(light, key)))
    if hasattr(light, "fov"):
        entry["fov_degrees"] = light.fov
    if light.kind == "area":
        entry.update(shape=light.shape, size=list(light.size))
    return entry


def shadow_frusta(scene, receivers):
    """{light name: [LightFrustum]} of hybrid's own shadow maps, fitted to ``receivers`` (the covered G-buffer points), in the scene file's coordinates.

    Fitted where hybrid fits them, relative to ``scene.origin``; each view
    then maps the file's coordinates (local = world - origin).
    """
    to_local = np.eye(4)
    to_local[:3, 3] = -np.asarray(scene.origin, dtype=np.float64)
    bounds = scene.bounds()
    fitted = {}
    for light in scene.lights:
        frusta = fit_cube(light.position, bounds, FIT_SIZE) if light.kind == "point" else [fit_light(light, receivers, bounds, FIT_SIZE)]
        fitted[light.name] = [replace(f, view=f.view @ to_local) for f in frusta]
    return fitted


def _shadow_map(light, frusta):
    if light.kind == "point":
        return {"faces": [{"axis": axis.tolist(), **_frustum(f)} for axis, f in zip(CUBE_FACES, frusta)]}
    return _frustum(frusta[0])


def _frustum(frustum):
    """A frustum as camera.json writes it: matrices, the light view's eye, target and up, and the projection's parameters."""
    view, projection = frustum.view, frustum.projection
    eye = -view[:3, :3].T @ view[:3, 3]  # a rigid view's inverse is its transpose
    entry = {"view": view.tolist(), "projection": projection.tolist(), "eye": eye.tolist(), "target": (eye - view[2, :3]).tolist(), "up": view[1, :3].tolist()}
    if projection[3, 3] == 1.0:
        entry["orthographic"] = orthographic_box(projection)
    else:
        entry["perspective"] = perspective_lens(projection)
    return entry


def orthographic_box(projection):
    """The view-space box (left, right, bottom, top, near, far) of an OpenGL orthographic projection: :func:`~hybrid.scene.transforms.orthographic`'s arguments."""
    p = projection
    return {"left": (-1.0 - p[0, 3]) / p[0, 0], "right": (1.0 - p[0, 3]) / p[0, 0], "bottom": (-1.0 - p[1, 3]) / p[1, 1],
            "top": (1.0 - p[1, 3]) / p[1, 1], "near": (p[2, 3] + 1.0) / p[2, 2], "far": (p[2, 3] - 1.0) / p[2, 2]}  # fmt: skip


def perspective_lens(projection):
    """(fov_y_degrees, aspect, near, far) of an OpenGL perspective projection: :func:`~hybrid.scene.transforms.perspective`'s arguments."""
    p = projection
    return {"fov_y_degrees": math.degrees(2.0 * math.atan(1.0 / p[1, 1])), "aspect": p[1, 1] / p[0, 0], "near": p[2, 3] / (p[2, 2] - 1.0), "far": p[2, 3] / (p[2, 2] + 1.0)}


def export_scene(scene, out, gbuffer):
    """Write the files of the module docstring into the folder ``out`` as one set; ``gbuffer`` holds hybrid's G-buffer resources.

    Everything is in the coordinates of the scene's file (hybrid works
    relative to the camera inside, :meth:`~hybrid.scene.model.Scene.camera_relative`),
    so an engine rendering its own copy of the scene gets the same numbers.
    Returns the files written, in ``out``; a folder that cannot take them is
    one line (:func:`~hybrid.report.out_folder.writable_folder`, :func:`~hybrid.report.out_folder.writing`).
    """
    folder = export_folder(out)
    with hold(folder):
        with writing(folder, "the export"):
            return publish(folder, lambda staged: _write(scene, staged, gbuffer))


def export_folder(out):
    """``out`` as a Path if an export can replace it: writable (:func:`~hybrid.report.out_folder.writable_folder`), and no visible file in it but an export's (not the user's own)."""
    folder = writable_folder(out)
    foreign = sorted(p.name for p in folder.iterdir() if p.name not in (*FILES, MANIFEST) and not p.name.startswith(".")) if folder.is_dir() else []
    if foreign:
        raise HybridError(f"out {folder}: holds {foreign[0]}, which no export writes; the export replaces its folder whole: move it or choose another folder", fields=("out",))
    return folder


def _write(scene, folder, gbuffer):
    """The files of the module docstring, written into ``folder``; their paths."""
    position = (gbuffer[names.POSITION] + scene.origin).astype(np.float32)  # float64 sum, one rounding
    document = camera_document(scene, gbuffer)
    atomic_write_bytes(folder / "scene.glb", scene_glb(scene))
    world = scene.in_world()
    atomic_write_bytes(folder / "scene.ply", ply_float64(*world.triangles()))
    atomic_write_text(folder / "camera.json", json.dumps(document, indent=2) + "\n")
    layers = {
        "position": position,
        "normal": gbuffer[names.NORMAL],
        "depth": gbuffer[names.DEPTH],
        "coverage": gbuffer[names.COVERAGE].astype(np.float32),
    }
    write_exr(folder / "gbuffer.exr", layers, {"scene": scene.name, "conventions": json.dumps(CONVENTIONS)}, depth="depth")
    atomic_write_text(folder / "scene.toml", scene_toml(world))
    return [folder / name for name in FILES]


def ply_float64(vertices, faces):
    """A binary PLY with double-precision vertices (trimesh writes single precision, which would move them)."""
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment hybrid export\n"
        f"element vertex {len(vertices)}\nproperty double x\nproperty double y\nproperty double z\n"
        f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    face_rows = np.zeros(len(faces), dtype=[("count", "u1"), ("indices", "<i4", 3)])
    face_rows["count"], face_rows["indices"] = 3, faces
    return header.encode() + np.ascontiguousarray(vertices, dtype="<f8").tobytes() + face_rows.tobytes()


def scene_toml(scene):
    """A scene file that rebuilds ``scene`` from ``scene.ply`` beside it."""
    camera = scene.camera

    def vector(v):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    lines = [
        f'name = "{scene.name}"',
        "effects = [" + ", ".join(f'"{e}"' for e in scene.effects) + "]",
        f"ambient = {scene.ambient!r}",
        "",
        "[camera]",
        f"eye = {vector(camera.eye)}",
        f"target = {vector(camera.target)}",
        f"up = {vector(camera.up)}",
        f"fov = {camera.fov_y!r}",
        f"resolution = [{camera.width}, {camera.height}]",
        f"near = {camera.near!r}",
        f"far = {camera.far!r}",
        "",
        "[[mesh]]",
        'file = "scene.ply"',
    ]
    for light in scene.lights:
        lines += ["", "[[light]]", f'name = "{light.name}"', f'type = "{light.kind}"', f"intensity = {light.intensity!r}"]
        for key in ("direction", "position", "target", "normal", "tangent"):
            if hasattr(light, key):
                lines.append(f"{key} = {vector(getattr(light, key))}")
        if hasattr(light, "fov"):
            lines.append(f"fov = {light.fov!r}")
        if light.kind == "area":
            lines.append(f'shape = "{light.shape}"')
            lines.append(f"size = {vector(light.size)}" if light.shape == "rect" else f"radius = {light.size[0]!r}")
    return "\n".join(lines) + "\n"
