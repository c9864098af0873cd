"""A scene file's primitive shapes, box and icosphere, in numpy: trimesh's own, vertex for vertex, without importing trimesh.

``import trimesh`` loads most of trimesh and SciPy's spatial package
(about 0.5 s, several on a loaded machine), which a scene of boxes and
spheres does not need: its meshes are :func:`box` and :func:`icosphere`,
the same arithmetic as ``trimesh.creation.box(extents=...)`` and
``trimesh.creation.icosphere(subdivisions, radius)`` (trimesh 4: its unit
cube and icosahedron, its midpoint subdivision with the same edge order,
its projection onto the sphere after each subdivision), so the vertices
and faces are equal bit for bit (tests/test_scene_file.py holds them to
trimesh's). :func:`rotation` is SciPy's ``Rotation.from_euler("xyz", ...,
degrees=True).as_matrix()``, with the identity for no rotation without
importing SciPy's spatial package.
"""

from __future__ import annotations

import numpy as np

# trimesh's unit cube (trimesh/resources/templates: creation._data["box"]): corners and outward-wound faces.
_BOX_VERTICES = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1.0]]
_BOX_FACES = [[1, 3, 0], [4, 1, 0], [0, 3, 2], [2, 4, 0], [1, 7, 3], [5, 1, 4], [5, 7, 1], [3, 7, 2], [6, 4, 2], [2, 7, 6], [6, 5, 4], [7, 5, 6]]
# trimesh's icosahedron (creation._data["icosahedron"]): unit vertices and faces.
_A, _B = 0.5257311121191336, 0.85065080835204
_ICOSAHEDRON_VERTICES = [
    [-_A, _B, 0.0], [_A, _B, 0.0], [-_A, -_B, 0.0], [_A, -_B, 0.0], [0.0, -_A, _B], [0.0, _A, _B],
    [0.0, -_A, -_B], [0.0, _A, -_B], [_B, 0.0, -_A], [_B, 0.0, _A], [-_B, 0.0, -_A], [-_B, 0.0, _A],
]  # fmt: skip
_ICOSAHEDRON_FACES = [
    [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
    [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
]  # fmt: skip


def box(extents) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (8, 3) float64, faces (12, 3) int64) of a box of ``extents`` centred on the origin, as ``trimesh.creation.box(extents=extents)``."""
    extents = np.asarray(extents, dtype=np.float64)
    if extents.shape != (3,):
        raise ValueError("Extents must be (3,)!")
    vertices = np.array(_BOX_VERTICES, order="C", dtype=np.float64)
    vertices -= 0.5
    vertices *= extents
    return vertices, np.array(_BOX_FACES, order="C", dtype=np.int64)


def icosphere(subdivisions: int = 3, radius: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a sphere of ``radius`` about the origin, an icosahedron subdivided ``subdivisions`` times, as ``trimesh.creation.icosphere``."""
    radius, subdivisions = float(radius), int(subdivisions)
    vertices = np.array(_ICOSAHEDRON_VERTICES, dtype=np.float64)
    faces = np.array(_ICOSAHEDRON_FACES, dtype=np.int64)
    for _ in range(max(subdivisions, 0)):
        vertices, faces = _subdivided(vertices, faces)
        vertices = _onto_sphere(vertices, radius)
    if subdivisions <= 0:
        vertices = _onto_sphere(vertices, radius)
    return vertices, faces


def _onto_sphere(vectors: np.ndarray, radius: float) -> np.ndarray:
    """Each vertex moved along its direction to ``radius`` (trimesh's arithmetic: plus the unit vector times the shortfall)."""
    scalar = np.sqrt(np.dot(vectors**2, [1, 1, 1]))
    unit = vectors / scalar.reshape((-1, 1))
    vectors += unit * (radius - scalar).reshape((-1, 1))
    return vectors


def _subdivided(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every face cut into four at its edges' midpoints (``trimesh.remesh.subdivide``): the midpoints appended in trimesh's order of unique edges."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2)), axis=1)
    _, unique, inverse = np.unique(_edge_keys(edges), return_index=True, return_inverse=True)
    mid = vertices[edges[unique]].mean(axis=1)
    mid_idx = inverse.reshape((-1, 3)) + len(vertices)
    f = np.column_stack(
        [faces[:, 0], mid_idx[:, 0], mid_idx[:, 2], mid_idx[:, 0], faces[:, 1], mid_idx[:, 1],
         mid_idx[:, 2], mid_idx[:, 1], faces[:, 2], mid_idx[:, 0], mid_idx[:, 1], mid_idx[:, 2]]
    ).reshape((-1, 3))  # fmt: skip
    return np.vstack((vertices, mid)), np.vstack((faces[:0], f))


def _edge_keys(edges: np.ndarray) -> np.ndarray:
    """One uint64 per (a, b) edge, ordered as ``trimesh.grouping.hashable_rows`` orders them (b in the high 32 bits, a in the low, each offset by 2**31)."""
    offset = np.uint64(2**31)
    a, b = edges[:, 0].astype(np.uint64) + offset, edges[:, 1].astype(np.uint64) + offset
    return a ^ (b << np.uint64(32))


def rotation(degrees) -> np.ndarray:
    """The (3, 3) matrix of rotations by ``degrees`` about x, then y, then z (SciPy's ``from_euler("xyz", ..., degrees=True)``); the identity without SciPy for none."""
    if not np.any(np.asarray(degrees, dtype=np.float64)):
        return np.eye(3)  # from_euler of zeros: the quaternion (0, 0, 0, 1), whose matrix is exactly this
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("xyz", degrees, degrees=True).as_matrix()
