"""Scenes from glTF 2.0 files (``.gltf``, ``.glb``): their meshes, first camera and punctual lights.

The meshes are read by trimesh, every node's transform applied. The camera
and the lights come from the file's JSON (Khronos, *glTF 2.0
Specification*, and the ``KHR_lights_punctual`` extension): each node's
world matrix is the product of its ancestors' (``matrix``, or translation,
rotation and scale), a camera looks down its node's -Z with +Y up, and a
directional or spot light shines down its node's -Z.

What a file does not say gets a documented default, and the scene carries a
note saying so (``Scene.notes``, printed by the CLI):

- no camera: one on the +Z side of the scene's bounding box, looking at its
  centre from 1.5 box diagonals away, 45 degrees vertical field of view;
- no punctual light: a sun travelling along (0.55, -1, 0.45), as pillars';
- no ``zfar`` (an infinite projection): far = centre distance + 2 diagonals;
- glTF has no image size: 640 pixels wide, the height from the camera's
  ``aspectRatio`` (4:3 without one); ``--resolution`` overrides it;
- light intensities (lux, candela) become 1: hybrid's previews are in
  relative units; a spot's cone is its ``outerConeAngle``; a light's
  ``range`` is ignored.

The scene then passes the same validation as a TOML file's.
"""

import json
import math
import re
import struct
from dataclasses import replace
from pathlib import Path

import numpy as np

from .scene_file import LIGHT_NAME_PATTERN, SceneError, _load_mesh_file, scene_from_dict

SUFFIXES = (".gltf", ".glb")
DEFAULT_SUN = [0.55, -1.0, 0.45]
DEFAULT_WIDTH = 640
GLB_MAGIC = 0x46546C67  # "glTF"
GLB_JSON = 0x4E4F534A  # "JSON"


def is_gltf(path):
    return Path(path).suffix.lower() in SUFFIXES


def load_gltf(path):
    """The :class:`~hybrid.scene.model.Scene` of a glTF file; one :class:`SceneError` line for anything unusable."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such glTF file")
    document = _document(path)
    worlds = _world_matrices(document, path)
    lo, hi = _bounds(path)
    notes = []
    try:
        camera = _camera(document, worlds, lo, hi, notes, path)
        lights = _lights(document, worlds, notes, path)
    except (KeyError, IndexError, TypeError, ValueError) as err:
        raise SceneError(f"{path}: malformed glTF camera or light: {type(err).__name__} {err}") from None
    data = {"name": _name(path.stem, "scene"), "camera": camera, "mesh": [{"file": str(path.resolve())}], "light": lights}
    return replace(scene_from_dict(data, source=str(path)), notes=tuple(notes))


def _document(path):
    """The glTF JSON: the file itself, or a GLB's first chunk."""
    raw = path.read_bytes()
    try:
        if path.suffix.lower() == ".glb":
            magic, _, _ = struct.unpack_from("<III", raw, 0)
            length, kind = struct.unpack_from("<II", raw, 12)
            if magic != GLB_MAGIC or kind != GLB_JSON:
                raise ValueError("not a GLB container (bad magic or first chunk)")
            raw = raw[20 : 20 + length]
        return json.loads(raw)
    except (ValueError, struct.error, UnicodeDecodeError) as err:
        raise SceneError(f"{path}: cannot read as glTF: {err}") from None


def _node_matrix(node):
    """A node's local 4x4 (column vectors): its ``matrix`` (column-major in the file), else T R S."""
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T
    x, y, z, w = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    matrix = np.eye(4)
    matrix[:3, :3] = rotation * np.asarray(node.get("scale", (1.0, 1.0, 1.0)), dtype=np.float64)
    matrix[:3, 3] = node.get("translation", (0.0, 0.0, 0.0))
    return matrix


def _world_matrices(document, path):
    """{node index: world 4x4} for every node reachable from the scene's roots."""
    nodes = document.get("nodes", [])
    scenes = document.get("scenes", [])
    roots = scenes[document.get("scene", 0)].get("nodes", []) if scenes else range(len(nodes))
    worlds, stack = {}, [(index, np.eye(4)) for index in roots]
    if not all(isinstance(node, dict) for node in nodes):
        raise SceneError(f"{path}: its nodes must be JSON objects")
    while stack:
        index, parent = stack.pop()
        if index in worlds or not 0 <= index < len(nodes):
            raise SceneError(f"{path}: node {index} is out of range or reached twice (the node graph must be a tree)")
        worlds[index] = parent @ _node_matrix(nodes[index])
        stack += [(child, worlds[index]) for child in nodes[index].get("children", [])]
    return worlds


def _bounds(path):
    """The bounding box of the file's meshes, read as a scene file's mesh is (one line for an unreadable one)."""
    mesh = _load_mesh_file(str(path), "mesh", str(path), None)
    return np.asarray(mesh.bounds[0], dtype=np.float64), np.asarray(mesh.bounds[1], dtype=np.float64)


def _camera(document, worlds, lo, hi, notes, path):
    """The scene-file camera of the first node with a perspective camera, else the default (noted)."""
    centre, diagonal = (lo + hi) / 2.0, float(np.linalg.norm(hi - lo)) or 1.0
    cameras = document.get("cameras", [])
    for index, world in sorted(worlds.items()):
        camera = cameras[document["nodes"][index]["camera"]] if "camera" in document["nodes"][index] else None
        if camera is None or camera.get("type") != "perspective":
            continue
        lens = camera["perspective"]
        eye = world[:3, 3]
        forward = world[:3, :3] @ [0.0, 0.0, -1.0]
        up = world[:3, :3] @ [0.0, 1.0, 0.0]
        near = float(lens.get("znear", 0.01 * diagonal))
        far = lens.get("zfar")
        if far is None:
            far = float(np.linalg.norm(centre - eye)) + 2.0 * diagonal
            notes.append(f"{path.name}: its camera's projection is infinite; far = {far:.4g} (the scene's centre + 2 diagonals)")
        aspect = float(lens.get("aspectRatio", 4.0 / 3.0))
        return {"eye": list(eye), "target": list(eye + forward), "up": list(up), "fov": math.degrees(float(lens["yfov"])),
                "near": near, "far": float(far), "resolution": [DEFAULT_WIDTH, max(1, round(DEFAULT_WIDTH / aspect))]}  # fmt: skip
    eye = centre + np.array([0.0, 0.35, 1.5]) * diagonal
    notes.append(f"{path.name}: no perspective camera; one looks at the scene's centre from +Z, 1.5 diagonals away, 45 degree field of view")
    return {"eye": list(eye), "target": list(centre), "fov": 45.0, "near": 0.01 * diagonal, "far": 4.0 * diagonal, "resolution": [DEFAULT_WIDTH, 480]}


def _lights(document, worlds, notes, path):
    """The scene-file lights of the nodes with a KHR_lights_punctual light, else the default sun (noted)."""
    lights = document.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    made, used = [], set()
    for index, world in sorted(worlds.items()):
        reference = document["nodes"][index].get("extensions", {}).get("KHR_lights_punctual")
        if reference is None:
            continue
        light = lights[reference["light"]]
        name = _name(light.get("name", ""), f"light{len(made)}", used)
        position, down = list(world[:3, 3]), list(world[:3, :3] @ [0.0, 0.0, -1.0])
        kind = light.get("type")
        if kind == "directional":
            made.append({"name": name, "type": "directional", "direction": down})
        elif kind == "point":
            made.append({"name": name, "type": "point", "position": position})
        elif kind == "spot":
            cone = float(light.get("spot", {}).get("outerConeAngle", math.pi / 4.0))
            made.append({"name": name, "type": "spot", "position": position, "target": list(np.add(position, down)), "fov": math.degrees(2.0 * cone)})
        else:
            raise SceneError(f"{path}: light {reference['light']} has type {kind!r}; KHR_lights_punctual has directional, point, spot")
    if not made:
        notes.append(f"{path.name}: no KHR_lights_punctual light; a sun travels along ({', '.join(f'{v:g}' for v in DEFAULT_SUN)})")
        made.append({"name": "sun", "type": "directional", "direction": DEFAULT_SUN})
    return made


def _name(text, fallback, used=None):
    """``text`` as a hybrid name (letters, digits, _ and -; unique among ``used``), else ``fallback``."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-_")
    name = name if name and re.match(LIGHT_NAME_PATTERN, name) else fallback
    if used is not None:
        base, count = name, 1
        while name in used:
            count += 1
            name = f"{base}-{count}"
        used.add(name)
    return name

