"""Writes courtyard.glb: a ground, two walls, a column and a ball, with a camera and a KHR_lights_punctual spot light.

The file is committed; this script says how it was made (trimesh writes the
meshes, the camera and the light are added to the GLB's JSON chunk):

    .venv/bin/python examples/gltf/make_courtyard.py
"""

import json
import math
import struct
from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).parent


def _meshes():
    scene = trimesh.Scene()
    parts = {
        "ground": (trimesh.creation.box(extents=(12.0, 0.2, 12.0)), (0.0, -0.1, 0.0)),
        "back-wall": (trimesh.creation.box(extents=(8.0, 3.0, 0.3)), (0.0, 1.5, -3.0)),
        "side-wall": (trimesh.creation.box(extents=(0.3, 2.0, 4.0)), (-3.5, 1.0, -1.0)),
        "column": (trimesh.creation.cylinder(radius=0.3, height=2.4, sections=24), (1.5, 1.2, -0.5)),
        "ball": (trimesh.creation.icosphere(subdivisions=3, radius=0.6), (-1.0, 0.6, 0.8)),
    }
    for name, (mesh, offset) in parts.items():
        if name == "column":
            mesh.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))
        mesh.apply_translation(offset)
        scene.add_geometry(mesh, node_name=name, geom_name=name)
    return scene


def _look_rotation(eye, target):
    """The glTF rotation quaternion (x, y, z, w) of a node at ``eye`` whose -Z points at ``target``, +Y up."""
    forward = np.subtract(target, eye) / np.linalg.norm(np.subtract(target, eye))
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    matrix = np.eye(4)
    matrix[:3, :3] = np.column_stack([right, up, -forward])
    w, x, y, z = trimesh.transformations.quaternion_from_matrix(matrix)
    return [float(x), float(y), float(z), float(w)]


def main():
    glb = _meshes().export(file_type="glb")
    length, _ = struct.unpack_from("<II", glb, 12)
    document = json.loads(glb[20 : 20 + length])
    binary = glb[20 + length :]
    eye, light = [4.0, 4.0, 8.0], [2.5, 5.0, 3.0]
    document["cameras"] = [{"type": "perspective", "perspective": {"yfov": math.radians(45.0), "aspectRatio": 4.0 / 3.0, "znear": 0.1, "zfar": 60.0}}]
    document["extensionsUsed"] = sorted(set(document.get("extensionsUsed", [])) | {"KHR_lights_punctual"})
    document.setdefault("extensions", {})["KHR_lights_punctual"] = {
        "lights": [{"name": "lamp", "type": "spot", "intensity": 800.0, "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.7}}]
    }
    nodes = document["nodes"]
    nodes.append({"name": "camera", "camera": 0, "translation": eye, "rotation": _look_rotation(eye, [0.0, 0.8, -0.5])})
    nodes.append({"name": "lamp", "translation": light, "rotation": _look_rotation(light, [0.0, 0.0, -0.5]), "extensions": {"KHR_lights_punctual": {"light": 0}}})
    document["scenes"][document.get("scene", 0)]["nodes"] += [len(nodes) - 2, len(nodes) - 1]
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + len(binary)) + struct.pack("<II", len(text), 0x4E4F534A) + text + binary
    (HERE / "courtyard.glb").write_bytes(out)


if __name__ == "__main__":
    main()
