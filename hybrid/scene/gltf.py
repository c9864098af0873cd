"""Scenes from glTF 2.0 files (``.gltf``, ``.glb``): one mesh per node, the first camera and the punctual lights.

Everything is read from the file itself (Khronos, *glTF 2.0
Specification*, and the ``KHR_lights_punctual`` extension): each node's
world matrix is the product of its ancestors' (``matrix``, or translation,
rotation and scale); every node with a mesh becomes one scene mesh, named
as the node (else its mesh, else ``node<index>``), its triangles (modes
triangles, strip and fan; points and lines are not surfaces) placed by
that matrix, wound anew where it mirrors; a camera looks down its node's
-Z with +Y up; a directional or spot light shines down its node's -Z.
Normals in the file are not read: hybrid shades each face with its own
normal.

``extras.hybrid`` (:data:`EXTRAS`; what ``hybrid export`` writes, see
:mod:`hybrid.external.glb`) gives back what glTF cannot say in hybrid's
terms: the scene's ``effects`` and ``ambient`` term; a camera's
``resolution`` [W, H]; a light's ``intensity`` in hybrid's relative units;
an area light (written as the nearest punctual light at its centre) as
``type = "area"``, ``shape`` and ``size`` or ``radius``, its node placing
it (translation the centre, -Z the normal, +X the tangent); a mesh's
``opacity``. A file without ``scenes`` shows the nodes no node names as a
child.

What a file does not say gets a documented default, and the scene carries a
note saying so (``Scene.notes``, printed by the CLI):

- no camera, no ``zfar`` (an infinite projection), no light, no AO radius:
  the defaults a scene file gets (:mod:`hybrid.scene.defaults`: a camera
  framing the meshes, far past the scene's farthest corner, a sun from the
  camera's right, an AO radius of a share of the meshes' size);
- no image size (glTF has none; ``extras.hybrid.resolution`` gives one):
  640 pixels wide, the height from the camera's ``aspectRatio`` (4:3
  without one); ``--resolution`` overrides it;
- light intensities (lux, candela) become 1 where ``extras.hybrid`` does not
  give one: hybrid's previews are in relative units; a spot's cone is its
  ``outerConeAngle``; a light's ``range`` is ignored.

A file hybrid cannot use is one :class:`SceneError` line naming it and what
is wrong: an index (scene, node, mesh, camera, light, accessor, buffer view,
buffer, vertex) out of range, a node matrix that is not finite, not affine
or singular, a node reached twice, positions that are not finite float
VEC3, sparse or compressed geometry. The scene then passes the same
validation as a TOML file's.
"""

import base64
import json
import math
import re
import struct
import urllib.parse
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from . import defaults
from ..core.errors import unreadable
from .scene_file import LIGHT_NAME_PATTERN, SceneError, scene_from_dict

SUFFIXES = (".gltf", ".glb")
DEFAULT_WIDTH = 640
GLB_MAGIC = 0x46546C67  # "glTF"
GLB_JSON = 0x4E4F534A  # "JSON"
GLB_BIN = 0x004E4942  # "BIN\0"
#: The key of ``extras`` that holds what hybrid writes for itself.
EXTRAS = "hybrid"
COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
FLOAT = 5126
INDEX_COMPONENTS = (5121, 5123, 5125)
TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
# Extensions that store geometry in a form this reader does not decode.
GEOMETRY_EXTENSIONS = ("KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_mesh_quantization")
NODE_PARTS = {"matrix": 16, "translation": 3, "rotation": 4, "scale": 3}


def is_gltf(path):
    return Path(path).suffix.lower() in SUFFIXES


def load_gltf(path):
    """The :class:`~hybrid.scene.model.Scene` of a glTF file; one :class:`SceneError` line for anything unusable."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such glTF file")
    document, binary = _document(path)
    notes = []
    try:
        _check_extensions(document, path)
        worlds = _world_matrices(document, path)
        meshes = _meshes(document, _buffers(document, binary, path), worlds, path)
        bodies = [SimpleNamespace(vertices=vertices) for _, _, vertices, _ in meshes]  # what the defaults frame
        camera = _camera(document, worlds, bodies, notes, path)
        lights = _lights(document, worlds, camera, notes, path)
        settings = _scene_settings(document)
        settings.setdefault("ao_radius", defaults.default_ao_radius(bodies))  # of the real meshes, not the stand-ins below
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as err:
        raise SceneError(f"{path}: malformed glTF: {type(err).__name__} {err}") from None
    # Validated as a scene file with a stand-in per mesh (its name and opacity), then given the nodes' triangles.
    stand_ins = [{"name": name, "shape": "box", "opacity": opacity} for name, opacity, _, _ in meshes]
    data = {"name": _name(path.stem, "scene"), "camera": camera, "mesh": stand_ins, "light": lights, **settings}
    scene = scene_from_dict(data, source=str(path)).in_world()
    placed = tuple(replace(stand_in, vertices=vertices, faces=faces) for stand_in, (_, _, vertices, faces) in zip(scene.meshes, meshes))
    return replace(scene, meshes=placed, notes=scene.notes + tuple(notes)).camera_relative()


def _document(path):
    """(the glTF JSON, a GLB's binary chunk or None): the file itself, or a GLB's chunks."""
    raw = _read(path, path)
    try:
        binary = None
        if path.suffix.lower() == ".glb":
            magic, _, _ = struct.unpack_from("<III", raw, 0)
            length, kind = struct.unpack_from("<II", raw, 12)
            if magic != GLB_MAGIC or kind != GLB_JSON:
                raise ValueError("not a GLB container (bad magic or first chunk)")
            end = 20 + length
            if len(raw) >= end + 8 and struct.unpack_from("<II", raw, end)[1] == GLB_BIN:
                binary = raw[end + 8 : end + 8 + struct.unpack_from("<I", raw, end)[0]]
            raw = raw[20:end]
        document = json.loads(raw)
    except (ValueError, struct.error, UnicodeDecodeError) as err:
        raise SceneError(f"{path}: cannot read as glTF: {err}") from None
    if not isinstance(document, dict):
        raise SceneError(f"{path}: cannot read as glTF: its JSON is not an object")
    return document, binary


def _pick(items, index, what, where, path):
    """``items[index]``, or one line saying that ``where`` names a ``what`` the file does not have."""
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(items):
        raise SceneError(f"{path}: {where}: {what} {index!r} is out of range (the file has {len(items)})")
    return items[index]


def _check_extensions(document, path):
    used = set(document.get("extensionsUsed", [])) & set(GEOMETRY_EXTENSIONS)
    if used:
        raise SceneError(f"{path}: its geometry uses {sorted(used)[0]}, which hybrid does not decode; write it without (e.g. gltf-transform copy)")


def _node_matrix(node, index, path):
    """A node's local 4x4 (column vectors): its ``matrix`` (column-major in the file), else T R S; finite and affine."""
    parts = {key: np.asarray(node[key], dtype=np.float64) for key in NODE_PARTS if key in node}
    for key, value in parts.items():
        if value.shape != (NODE_PARTS[key],) or not np.isfinite(value).all():
            raise SceneError(f"{path}: node {index}: its {key} must be {NODE_PARTS[key]} finite numbers")
    if "matrix" in parts:
        matrix = parts["matrix"].reshape(4, 4).T
        if not np.array_equal(matrix[3], [0.0, 0.0, 0.0, 1.0]):
            raise SceneError(f"{path}: node {index}: its matrix is not an affine transform (last row {matrix[3].tolist()})")
        return matrix
    x, y, z, w = parts.get("rotation", (0.0, 0.0, 0.0, 1.0))
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    matrix = np.eye(4)
    matrix[:3, :3] = rotation * parts.get("scale", np.ones(3))
    matrix[:3, 3] = parts.get("translation", np.zeros(3))
    return matrix


def _world_matrices(document, path):
    """{node index: world 4x4} for every node reachable from the scene's roots (without scenes: the nodes no node names as a child)."""
    nodes = document.get("nodes", [])
    if not all(isinstance(node, dict) for node in nodes):
        raise SceneError(f"{path}: its nodes must be JSON objects")
    scenes = document.get("scenes", [])
    if scenes:
        roots = _pick(scenes, document.get("scene", 0), "scene", "the document", path).get("nodes", [])
    else:
        children = {child for node in nodes for child in node.get("children", [])}
        roots = [index for index in range(len(nodes)) if index not in children]
    worlds, stack = {}, [(index, np.eye(4), "the scene") for index in roots]
    while stack:
        index, parent, where = stack.pop()
        node = _pick(nodes, index, "node", where, path)
        if index in worlds:
            raise SceneError(f"{path}: node {index} is reached twice (the node graph must be a tree)")
        world = worlds[index] = parent @ _node_matrix(node, index, path)
        if np.linalg.matrix_rank(world[:3, :3]) < 3:
            raise SceneError(f"{path}: node {index}: its world matrix is singular (a zero scale?)")
        stack += [(child, world, f"node {index}") for child in node.get("children", [])]
    return worlds


def _scene_settings(document):
    """The scene file's ``effects`` and ``ambient`` where the glTF scene's extras.hybrid gives them."""
    scenes = document.get("scenes", [])
    extra = scenes[document.get("scene", 0)].get("extras", {}).get(EXTRAS, {}) if scenes else {}
    return {key: extra[key] for key in ("effects", "ambient", "ao_radius") if key in extra}


def _buffers(document, binary, path):
    """The bytes of each buffer: a GLB's binary chunk, a data URI, or a file beside ``path``."""
    loaded = []
    for index, buffer in enumerate(document.get("buffers", [])):
        uri = buffer.get("uri")
        if uri is None:
            if index != 0 or binary is None:
                raise SceneError(f"{path}: buffer {index} has no uri, and only a GLB's first buffer may (its binary chunk)")
            data = binary
        elif uri.startswith("data:"):
            data = base64.b64decode(uri.partition(",")[2])
        else:
            file = path.parent / urllib.parse.unquote(uri)
            if not file.is_file():
                raise SceneError(f"{path}: buffer {index}: no such file '{file}'")
            data = _read(file, f"{path}: buffer {index}: {file}")
        if len(data) < buffer["byteLength"]:
            raise SceneError(f"{path}: buffer {index} holds {len(data)} bytes, fewer than its byteLength {buffer['byteLength']}")
        loaded.append(data)
    return loaded


def _read(file, shown):
    """The bytes of ``file``; one line naming it as ``shown`` where the system cannot read it."""
    try:
        return file.read_bytes()
    except OSError as err:
        raise SceneError(unreadable(shown, err)) from None


def _accessor(document, buffers, index, where, path):
    """(accessor, its values as a (count, width) array): every offset and length checked against its view and buffer."""
    accessor = _pick(document.get("accessors", []), index, "accessor", where, path)
    where = f"accessor {index}"
    if "sparse" in accessor:
        raise SceneError(f"{path}: {where}: sparse accessors are not read")
    dtype, width, count = np.dtype(COMPONENTS[accessor["componentType"]]), WIDTHS[accessor["type"]], int(accessor["count"])
    if "bufferView" not in accessor:
        return accessor, np.zeros((count, width), dtype)  # the specification's zeros
    view = _pick(document.get("bufferViews", []), accessor["bufferView"], "bufferView", where, path)
    data = _pick(buffers, view["buffer"], "buffer", f"bufferView {accessor['bufferView']}", path)
    begin, length = int(view.get("byteOffset", 0)), int(view["byteLength"])
    stride = int(view.get("byteStride", dtype.itemsize * width))
    start = begin + int(accessor.get("byteOffset", 0))
    end = start + (count - 1) * stride + dtype.itemsize * width if count else start
    if min(begin, start, count) < 0 or begin + length > len(data) or end > begin + length:
        raise SceneError(f"{path}: {where}: its bytes {start}..{end} lie outside its bufferView (bytes {begin}..{begin + length} of a buffer of {len(data)})")
    return accessor, np.ndarray((count, width), dtype, data, offset=start, strides=(stride, dtype.itemsize)).copy()


def _primitive_faces(mode, corners):
    """Triangles (N, 3) of a primitive's vertex sequence ``corners`` (the specification's triangles, strip and fan)."""
    i = np.arange(max(len(corners) - 2, 0))
    if mode == TRIANGLES:
        return corners.reshape(-1, 3)
    if mode == TRIANGLE_STRIP:
        return np.stack([corners[i], corners[i + 1 + i % 2], corners[i + 2 - i % 2]], axis=1)
    return np.stack([corners[i + 1], corners[i + 2], np.full_like(i, corners[0] if len(corners) else 0)], axis=1)


def _triangles(document, buffers, mesh_index, where, path):
    """(vertices (V, 3) float64, faces (F, 3) int64) of a mesh's triangle primitives, in its own coordinates; ``where`` names who uses it."""
    mesh = _pick(document.get("meshes", []), mesh_index, "mesh", where, path)
    vertices, faces = [], []
    for number, primitive in enumerate(mesh["primitives"]):
        where = f"mesh {mesh_index} primitive {number}"
        mode = primitive.get("mode", TRIANGLES)
        if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN):
            continue  # points and lines: no surface
        accessor, positions = _accessor(document, buffers, primitive["attributes"]["POSITION"], where, path)
        if accessor["componentType"] != FLOAT or accessor["type"] != "VEC3" or not np.isfinite(positions).all():
            raise SceneError(f"{path}: {where}: its POSITION must be finite float VEC3 values")
        corners = np.arange(len(positions))
        if "indices" in primitive:
            accessor, indices = _accessor(document, buffers, primitive["indices"], where, path)
            if accessor["componentType"] not in INDEX_COMPONENTS or accessor["type"] != "SCALAR":
                raise SceneError(f"{path}: {where}: its indices must be unsigned integer scalars")
            corners = indices[:, 0].astype(np.int64)
            if len(corners) and corners.max() >= len(positions):
                raise SceneError(f"{path}: {where}: index {corners.max()} is out of range (it has {len(positions)} vertices)")
        if mode == TRIANGLES and len(corners) % 3:
            raise SceneError(f"{path}: {where}: its {len(corners)} corners are not whole triangles")
        faces.append(_primitive_faces(mode, corners) + sum(len(v) for v in vertices))
        vertices.append(positions.astype(np.float64))
    return (np.concatenate(vertices), np.concatenate(faces)) if faces else (np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))


def _meshes(document, buffers, worlds, path):
    """[(name, opacity, world vertices, faces)] of every node with triangles, in node order."""
    nodes, made = document.get("nodes", []), []
    for index, world in sorted(worlds.items()):
        node = nodes[index]
        if "mesh" not in node:
            continue
        vertices, faces = _triangles(document, buffers, node["mesh"], f"node {index}", path)
        if not len(faces):
            continue
        if np.linalg.det(world[:3, :3]) < 0:
            faces = faces[:, ::-1]  # a mirroring node turns the winding (the specification's rule): fronts stay outward
        mesh = document["meshes"][node["mesh"]]
        name = node.get("name") or mesh.get("name") or f"node{index}"
        opacity = mesh.get("extras", {}).get(EXTRAS, {}).get("opacity", 1.0)
        made.append((str(name), opacity, vertices @ world[:3, :3].T + world[:3, 3], faces))
    if not made:
        raise SceneError(f"{path}: holds no triangles (no node with a triangle mesh)")
    return made


def _camera(document, worlds, bodies, notes, path):
    """The scene-file camera of the first node with a perspective camera, else the default (noted); planes it lacks from the scene's extent."""
    lo = np.min([b.vertices.min(axis=0) for b in bodies], axis=0)
    hi = np.max([b.vertices.max(axis=0) for b in bodies], axis=0)
    cameras = document.get("cameras", [])
    for index, world in sorted(worlds.items()):
        node = document["nodes"][index]
        camera = _pick(cameras, node["camera"], "camera", f"node {index}", path) if "camera" in node else None
        if camera is None or camera.get("type") != "perspective":
            continue
        lens = camera["perspective"]
        eye = world[:3, 3]
        forward = world[:3, :3] @ [0.0, 0.0, -1.0]
        up = world[:3, :3] @ [0.0, 1.0, 0.0]
        near = float(lens["znear"])
        far = lens.get("zfar")
        if far is None:
            far = defaults.default_planes(eye, eye + forward, lo, hi)[1]
            notes.append(f"{path.name}: its camera's projection is infinite; far = {far:.4g} (past the scene's farthest corner)")
        aspect = float(lens.get("aspectRatio", 4.0 / 3.0))
        resolution = camera.get("extras", {}).get(EXTRAS, {}).get("resolution") or [DEFAULT_WIDTH, max(1, round(DEFAULT_WIDTH / aspect))]
        return {"eye": list(eye), "target": list(eye + forward), "up": list(up), "fov": math.degrees(float(lens["yfov"])),
                "near": near, "far": float(far), "resolution": resolution}  # fmt: skip
    chosen, note = defaults.default_camera(bodies, [DEFAULT_WIDTH, 480])
    near, far = defaults.default_planes(np.asarray(chosen["eye"]), chosen["target"], lo, hi)
    notes.append(f"{path.name}: no perspective camera: {note}")
    return {**chosen, "near": near, "far": far}


def _lights(document, worlds, camera, notes, path):
    """The scene-file lights of the nodes with a KHR_lights_punctual light (an area light from its extras), else the default sun (noted)."""
    lights = document.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    made, used = [], set()
    for index, world in sorted(worlds.items()):
        reference = document["nodes"][index].get("extensions", {}).get("KHR_lights_punctual")
        if reference is None:
            continue
        light = _pick(lights, reference["light"], "KHR_lights_punctual light", f"node {index}", path)
        extra = light.get("extras", {}).get(EXTRAS, {})
        name = _name(light.get("name", ""), f"light{len(made)}", used)
        position, down = list(world[:3, 3]), list(world[:3, :3] @ [0.0, 0.0, -1.0])
        kind = "area" if extra.get("type") == "area" else light.get("type")
        entry = {"name": name, "type": kind, **{key: extra[key] for key in ("intensity",) if key in extra}}
        if kind == "directional":
            made.append({**entry, "direction": down})
        elif kind == "point":
            made.append({**entry, "position": position})
        elif kind == "spot":
            cone = float(light.get("spot", {}).get("outerConeAngle", math.pi / 4.0))
            made.append({**entry, "position": position, "target": list(np.add(position, down)), "fov": math.degrees(2.0 * cone)})
        elif kind == "area":
            shape = {key: extra[key] for key in ("shape", "size", "radius") if key in extra}
            made.append({**entry, **shape, "position": position, "normal": down, "tangent": list(world[:3, :3] @ [1.0, 0.0, 0.0])})
        else:
            raise SceneError(f"{path}: light {reference['light']} has type {kind!r}; KHR_lights_punctual has directional, point, spot")
    if not made:
        sun = defaults.default_sun(np.asarray(camera["eye"], dtype=np.float64), camera["target"], camera.get("up", (0.0, 1.0, 0.0)))
        notes.append(f"{path.name}: no KHR_lights_punctual light; a sun 45 degrees up from the camera's right travels along ({', '.join(f'{v:.3g}' for v in sun)})")
        made.append({"name": "sun", "type": "directional", "direction": sun})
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
