"""Everything another renderer needs to draw hybrid's exact view of a scene, in documented conventions.

``export_scene(scene, out)`` writes:

=================  ==============================================================
file               content
=================  ==============================================================
``scene.glb``      the scene's triangles (one mesh, faces in hybrid's order; glTF is y up, right-handed, metres as scene units)
``scene.ply``      the same triangles with float64 vertices (the scene's own precision: the round trip is exact)
``camera.json``    camera and lights: view and projection matrices, viewport, and the conventions below
``gbuffer.exr``    hybrid's G-buffer: ``position.X/Y/Z``, ``normal.X/Y/Z``, depth as ``Z``, ``coverage.Y``
``scene.toml``     a scene file that rebuilds this scene from ``scene.ply`` (the round trip)
=================  ==============================================================

Conventions (``camera.json`` repeats them): right-handed world, y up; the
view matrix maps world to camera space, where the camera looks down -z;
matrices are row-major and act on column vectors, ``clip = projection @
view @ [x, y, z, 1]``; NDC z in [-1, 1] (OpenGL); viewport (0, 0, W, H);
pixel (x, y) covers [x, x + 1) x [y, y + 1) with its centre at (x + 0.5,
y + 0.5), *row 0 at the top* of the image (NDC y = +1), so a buffer read
with glReadPixels (row 0 at the bottom) must be flipped. Depth in the
G-buffer is the view-space distance along -z (linear), inf where nothing is hit.
"""

import json
from pathlib import Path

import numpy as np

from ..core import names
from ..report.atomic import atomic_write_bytes, atomic_write_text
from ..report.exr import write_exr

CONVENTIONS = {
    "handedness": "right-handed world, y up; the camera looks down -z in view space",
    "matrices": "row-major 4x4 acting on column vectors: clip = projection @ view @ [x, y, z, 1]",
    "depth_range": "OpenGL NDC z in [-1, 1]",
    "viewport": "(0, 0, width, height)",
    "pixel_centres": "pixel (x, y) has its centre at (x + 0.5, y + 0.5)",
    "rows": "row 0 is the top of the image (NDC y = +1): flip buffers read with glReadPixels",
    "values": "visibility and AO in [0, 1]: 1 lit / open, 0 shadowed / occluded",
}


def camera_document(scene):
    """camera.json as a dict: the camera's matrices and parameters, the lights, the conventions."""
    camera = scene.camera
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
        "lights": [_light(light) for light in scene.lights],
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


def export_scene(scene, out, gbuffer):
    """Write the files of the module docstring into ``out``; ``gbuffer`` holds hybrid's G-buffer resources.

    Everything is in the coordinates of the scene's file (hybrid works
    relative to the camera inside, :meth:`~hybrid.scene.model.Scene.camera_relative`),
    so an engine rendering its own copy of the scene gets the same numbers.
    """
    import trimesh

    position = (gbuffer[names.POSITION] + scene.origin).astype(np.float32)  # float64 sum, one rounding
    scene = scene.in_world()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    vertices, faces = scene.triangles()
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    atomic_write_bytes(out / "scene.ply", ply_float64(vertices, faces))
    atomic_write_bytes(out / "scene.glb", mesh.export(file_type="glb"))
    atomic_write_text(out / "camera.json", json.dumps(camera_document(scene), indent=2) + "\n")
    layers = {
        "position": position,
        "normal": gbuffer[names.NORMAL],
        "depth": gbuffer[names.DEPTH],
        "coverage": gbuffer[names.COVERAGE].astype(np.float32),
    }
    write_exr(out / "gbuffer.exr", layers, {"scene": scene.name, "conventions": json.dumps(CONVENTIONS)}, depth="depth")
    atomic_write_text(out / "scene.toml", scene_toml(scene))
    return [out / name for name in ("scene.ply", "scene.glb", "camera.json", "gbuffer.exr", "scene.toml")]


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
