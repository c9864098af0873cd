"""scene.glb: a scene as one glTF 2.0 binary that an engine loads and hybrid reads back to the same scene.

``scene_glb(scene)`` lays it out (Khronos, *glTF 2.0 Specification*, and
``KHR_lights_punctual``), in the scene file's world coordinates, +Y up,
right-handed:

- ``scenes[0]``, named as the scene, its ``extras.hybrid`` the scene's
  ``effects``, ``ambient`` term and ``ao_radius``;
- one node per scene mesh, in the scene's order, node and mesh named as
  the scene's mesh. Its ``POSITION`` is float32 relative to the node's
  ``translation``, the scene's ``origin`` (zero unless hybrid works relative
  to the camera, :meth:`~hybrid.scene.model.Scene.camera_relative`): the
  float32 values hybrid rasterises, so a scene far from the world's origin
  keeps its precision. ``NORMAL`` is each face's own normal, as hybrid
  shades it (flat): a vertex is shared only by faces with the same normal
  (a degenerate face, never drawn, gets +Y). Faces keep hybrid's order and
  winding. One material per opacity: albedo ``scene.albedo``, metallic 0,
  roughness 1, double-sided (hybrid culls nothing), ``BLEND`` below
  opacity 1, which ``extras.hybrid.opacity`` gives exactly;
- ``cameras[0]``: perspective, ``yfov`` (radians), ``aspectRatio`` W/H,
  ``znear``, ``zfar``: hybrid's projection exactly; ``extras.hybrid.resolution``
  [W, H]. Its node's ``matrix`` is the inverse of hybrid's view: it looks
  down its -Z, +Y up;
- a ``KHR_lights_punctual`` light per scene light, named as it, on a node
  whose -Z is the way the light shines: a sun (``directional``, its node at
  the scene's centre), a ``point``, a ``spot`` (``outerConeAngle`` half its
  fov; ``innerConeAngle`` ``1 - SPOT_EDGE`` of it, as the specification
  asks inner < outer and hybrid's cone has a hard edge). An area light has
  no KHR type: it is the nearest punctual light at its centre, a rect or
  disk a ``spot`` of outer cone pi/2 (a hemisphere) along its normal, a
  sphere a ``point``, of intensity radiance x area; its node's -Z is its
  normal and +X its tangent, and ``extras.hybrid`` holds ``type = "area"``,
  ``shape`` and ``size`` [w, h] or ``radius``, so hybrid reads it back
  exactly. Every light's ``extras.hybrid.intensity`` is hybrid's own, in
  relative units; KHR's ``intensity`` (candela or lux to an engine, which
  also attenuates by distance where hybrid does not) is the same number
  for a sun, point or spot.

Node matrices are column-major (glTF's); what :mod:`hybrid.scene.gltf`
reads from ``extras.hybrid`` is listed there.
"""

import json
import math
import struct

import numpy as np

from ..scene.gltf import EXTRAS, FLOAT, GLB_BIN, GLB_JSON, GLB_MAGIC, TRIANGLES
from ..scene.transforms import any_up, look_at, normalize

UNSIGNED_INT = 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
SPOT_EDGE = 1e-3  # a spot's inner cone, short of its outer by this fraction: a hard edge (the specification asks inner < outer)


def scene_glb(scene):
    """The bytes of scene.glb for ``scene`` as loaded (relative to its ``origin``)."""
    document = {
        "asset": {"version": "2.0", "generator": "hybrid export"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "scene": 0,
        "scenes": [{"name": scene.name, "nodes": [], "extras": {EXTRAS: {"effects": list(scene.effects), "ambient": scene.ambient, "ao_radius": scene.ao_radius}}}],
        **{key: [] for key in ("nodes", "meshes", "materials", "cameras", "accessors", "bufferViews")},
        "extensions": {"KHR_lights_punctual": {"lights": []}},
    }
    binary = bytearray()
    materials = {}
    for mesh in scene.meshes:
        if mesh.opacity not in materials:
            materials[mesh.opacity] = _material(document, mesh.opacity, scene.albedo)
        _add_node(document, _mesh_node(document, binary, mesh, materials[mesh.opacity], scene.origin))
    world = scene.in_world()
    _add_node(document, _camera_node(document, world.camera))
    centre = np.mean(world.bounds(), axis=0)
    for light in world.lights:
        _add_node(document, _light_node(document, light, centre))
    document["buffers"] = [{"byteLength": len(binary)}]
    return _container(document, bytes(binary))


def _add_node(document, node):
    document["scenes"][0]["nodes"].append(len(document["nodes"]))
    document["nodes"].append(node)


def _accessor(document, binary, array, target, bounds=False):
    """The index of a new accessor of ``array`` ((N, 3) float32 or (N,) uint32), appended to ``binary`` in its own bufferView."""
    array = np.ascontiguousarray(array)
    document["bufferViews"].append({"buffer": 0, "byteOffset": len(binary), "byteLength": array.nbytes, "target": target})
    binary += array.tobytes()  # 4-byte values: every view stays aligned
    accessor = {"bufferView": len(document["bufferViews"]) - 1, "componentType": FLOAT if array.dtype == np.float32 else UNSIGNED_INT,
                "count": len(array), "type": "VEC3" if array.ndim == 2 else "SCALAR"}  # fmt: skip
    if bounds:  # POSITION must say them, as float32 values
        accessor.update(min=array.min(axis=0).tolist(), max=array.max(axis=0).tolist())
    document["accessors"].append(accessor)
    return len(document["accessors"]) - 1


def _flat_vertices(vertices, faces):
    """(positions (V, 3), normals (V, 3), faces (F, 3)) with each face's own normal: a vertex is shared only where position and normal agree."""
    corners = vertices[faces]
    with np.errstate(invalid="ignore", divide="ignore"):
        normals = normalize(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]))
    normals[~np.isfinite(normals).all(axis=1)] = (0.0, 1.0, 0.0)  # a degenerate face: never drawn, but a glTF normal is unit
    rows = np.concatenate([corners, np.repeat(normals[:, None], 3, axis=1)], axis=2).reshape(-1, 6)
    unique, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # the vertices in the order faces first use them
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return unique[order, :3], unique[order, 3:], rank[inverse.reshape(-1)].reshape(-1, 3)


def _mesh_node(document, binary, mesh, material, origin):
    positions, normals, faces = _flat_vertices(mesh.vertices, mesh.faces)
    primitive = {
        "attributes": {"POSITION": _accessor(document, binary, positions.astype(np.float32), ARRAY_BUFFER, bounds=True),
                       "NORMAL": _accessor(document, binary, normals.astype(np.float32), ARRAY_BUFFER)},
        "indices": _accessor(document, binary, faces.reshape(-1).astype(np.uint32), ELEMENT_ARRAY_BUFFER),
        "material": material,
        "mode": TRIANGLES,
    }  # fmt: skip
    entry = {"name": mesh.name, "primitives": [primitive]}
    if mesh.opacity < 1.0:
        entry["extras"] = {EXTRAS: {"opacity": mesh.opacity}}
    document["meshes"].append(entry)
    node = {"name": mesh.name, "mesh": len(document["meshes"]) - 1}
    if np.any(origin):
        node["translation"] = [float(v) for v in origin]
    return node


def _material(document, opacity, albedo):
    material = {"name": f"opacity-{opacity:g}", "doubleSided": True,
                "pbrMetallicRoughness": {"baseColorFactor": [albedo, albedo, albedo, opacity], "metallicFactor": 0.0, "roughnessFactor": 1.0}}  # fmt: skip
    if opacity < 1.0:
        material["alphaMode"] = "BLEND"
    document["materials"].append(material)
    return len(document["materials"]) - 1


def _matrix(position, axes):
    """A node's glTF ``matrix`` (16 numbers, column-major): its local x, y, z ``axes`` (3 vectors) at ``position``."""
    world = np.eye(4)
    world[:3, :3] = np.transpose(axes)
    world[:3, 3] = position
    return [float(v) for v in world.T.reshape(-1)]


def _facing(position, forward):
    """The matrix of a node at ``position`` looking down its -Z along ``forward`` (hybrid's light views' up)."""
    return _matrix(position, look_at(position, position + forward, any_up(forward))[:3, :3])


def _camera_node(document, camera):
    lens = {"yfov": math.radians(camera.fov_y), "aspectRatio": camera.aspect, "znear": camera.near, "zfar": camera.far}
    document["cameras"].append({"name": "camera", "type": "perspective", "perspective": lens, "extras": {EXTRAS: {"resolution": [camera.width, camera.height]}}})
    # The view's rows are the camera's right, up and back: the node's axes (the inverse of a rigid view is its transpose).
    return {"name": "camera", "camera": len(document["cameras"]) - 1, "matrix": _matrix(camera.eye, camera.view_matrix()[:3, :3])}


def _light_node(document, light, centre):
    """The light's node; its KHR_lights_punctual entry is appended to the document's."""
    entry = {"name": light.name, "intensity": light.intensity, "extras": {EXTRAS: {"intensity": light.intensity}}}
    if light.kind == "directional":
        entry["type"], matrix = "directional", _facing(centre, normalize(light.direction))
    elif light.kind == "point":
        entry["type"], matrix = "point", _matrix(light.position, np.eye(3))
    elif light.kind == "spot":
        cone = math.radians(light.fov) / 2.0
        entry.update(type="spot", spot={"innerConeAngle": cone * (1.0 - SPOT_EDGE), "outerConeAngle": cone})
        matrix = _facing(light.position, light.axis)
    else:
        entry.update(_area_entry(light))
        matrix = _matrix(light.position, [light.tangent, np.cross(light.tangent, light.normal), -light.normal])
    lights = document["extensions"]["KHR_lights_punctual"]["lights"]
    lights.append(entry)
    return {"name": light.name, "matrix": matrix, "extensions": {"KHR_lights_punctual": {"light": len(lights) - 1}}}


def _area_entry(light):
    """An area light's KHR fields: the nearest punctual light (radiance x area), and its exact shape in extras."""
    shape = {"size": list(light.size)} if light.shape == "rect" else {"radius": light.size[0]}
    area = light.size[0] * light.size[1] if light.shape == "rect" else math.pi * light.size[0] ** 2
    fields = {"intensity": light.intensity * area, "extras": {EXTRAS: {"type": "area", "shape": light.shape, **shape, "intensity": light.intensity}}}
    if light.shape == "sphere":
        return {"type": "point", **fields}
    return {"type": "spot", "spot": {"innerConeAngle": 0.0, "outerConeAngle": math.pi / 2.0}, **fields}


def _container(document, binary):
    """The GLB: header, JSON chunk (padded with spaces), BIN chunk (padded with zeros), each 4-byte aligned."""
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return struct.pack("<III", GLB_MAGIC, 2, total) + struct.pack("<II", len(text), GLB_JSON) + text + struct.pack("<II", len(binary), GLB_BIN) + binary
