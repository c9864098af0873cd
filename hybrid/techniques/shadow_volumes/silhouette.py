"""Silhouette edges of triangle meshes as seen from a light, and the topology they need.

Crow (1977) bounds a shadow volume by extruding the edges of every polygon
away from the light. For a *closed* mesh most of those faces cancel: only the
edges whose two faces face the light differently, its *silhouette* edges,
bound the volume (Bergeron 1986; Everitt & Kilgard 2002, "Practical and
Robust Stenciled Shadow Volumes for Hardware-Accelerated Rendering", sec. 2).
This module finds them by brute force, as the seed does: every edge, every
light.

- :func:`edge_adjacency`, once per mesh: welds exactly coincident vertices,
  takes trimesh's face adjacency (the edges shared by exactly two faces, and
  the angle between those faces), counts the edges that make a mesh unfit for
  silhouette volumes (open, non-manifold, or misoriented), and groups
  coplanar faces. Edges between coplanar faces can never be silhouettes and
  are left out of the candidate list.
- :func:`light_facing`, per light: whether each face's plane faces the light
  (``n . to_light >= 0``). It is decided per coplanar group, so faces whose
  shared edge was skipped always agree, and a face the light grazes exactly
  (``n . to_light == 0``) counts as facing it, which is also what the
  ray-traced truth says (a ray parallel to a face leaves it unoccluded).
- :func:`silhouette_edges`: the candidate edges between a light-facing and a
  non-light-facing face, each wound as in its *non-light-facing* face, so that
  the quad ``(p, q, q_inf, p_inf)`` extruded from ``p -> q`` faces out of the
  volume.
"""

from dataclasses import dataclass

import numpy as np

from ...scene.transforms import normalize

# Adjacent faces whose normals differ by at most this angle (radians) are
# coplanar: their shared edge is skipped and they share one facing decision.
# Exactly coplanar faces (a box side split in two) differ by 0; float32 input
# (STL) by ~1e-7. Treating two faces this close as one plane can misjudge a
# face's facing only where the light grazes it to within this angle.
COPLANAR_ANGLE = 1e-6


@dataclass(frozen=True)
class EdgeAdjacency:
    """One mesh's topology for silhouette extraction.

    ``vertices`` and ``faces`` are the mesh's own (float64, the scene's vertex
    order); ``welded`` maps each vertex to its exactly-coincident
    representative, so that ``edges`` index ``vertices`` too. ``edges[i] =
    (a, b)`` is wound ``a -> b`` in face ``left[i]`` and ``b -> a`` in face
    ``right[i]``; only edges between two non-coplanar faces are listed.
    """

    name: str
    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int64, the mesh's own indices and winding
    edges: np.ndarray  # (E, 2) int64, silhouette candidates, welded vertex indices
    left: np.ndarray  # (E,) int64
    right: np.ndarray  # (E,) int64
    plane_of_face: np.ndarray  # (F,) int64, coplanar group of each face
    plane_normals: np.ndarray  # (G, 3) float64 unit normals (area-weighted, winding side)
    plane_points: np.ndarray  # (G, 3) float64, a point on each plane (area-weighted centroid)
    open_edges: int  # edges used by one face
    nonmanifold_edges: int  # edges used by more than two faces
    misoriented_edges: int  # edges two faces both wind the same way
    coplanar_edges: int  # manifold edges skipped because their faces are coplanar

    @property
    def closed(self):
        """True for a closed, consistently wound 2-manifold: its silhouettes bound a shadow volume."""
        return self.open_edges == 0 and self.nonmanifold_edges == 0 and self.misoriented_edges == 0

    def defect(self):
        """Why the mesh is not closed, in words (empty when it is)."""
        parts = [
            f"{count} {what} edges"
            for count, what in (
                (self.open_edges, "open"),
                (self.nonmanifold_edges, "non-manifold"),
                (self.misoriented_edges, "misoriented"),
            )
            if count
        ]
        return f"mesh '{self.name}' has {', '.join(parts)}" if parts else ""


def edge_adjacency(mesh):
    """The :class:`EdgeAdjacency` of a :class:`hybrid.scene.model.Mesh`."""
    import trimesh  # heavy: imported when a volume is built, not when techniques are listed

    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    welded = weld(vertices)
    welded_faces = welded[faces]
    tm = trimesh.Trimesh(vertices, welded_faces, process=False)
    open_edges, nonmanifold_edges = _edge_use_counts(welded_faces, len(vertices))
    pairs, shared = tm.face_adjacency, tm.face_adjacency_edges
    first_forward = _winds_forward(welded_faces[pairs[:, 0]], shared)
    second_forward = _winds_forward(welded_faces[pairs[:, 1]], shared)
    misoriented = first_forward == second_forward
    coplanar = tm.face_adjacency_angles <= COPLANAR_ANGLE
    plane_of_face = _coplanar_groups(len(faces), pairs[coplanar & ~misoriented])
    normals, points = _plane_of_groups(plane_of_face, tm.face_normals, tm.area_faces, tm.triangles_center)
    keep = ~coplanar & ~misoriented
    # Wind each edge as in the first face of its pair (so as in `left`).
    edges = np.where(first_forward[:, None], shared, shared[:, ::-1])[keep]
    left, right = pairs[keep, 0], pairs[keep, 1]
    return EdgeAdjacency(
        name=mesh.name,
        vertices=vertices,
        faces=faces,
        edges=edges,
        left=left,
        right=right,
        plane_of_face=plane_of_face,
        plane_normals=normals,
        plane_points=points,
        open_edges=open_edges,
        nonmanifold_edges=nonmanifold_edges,
        misoriented_edges=int(misoriented.sum()),
        coplanar_edges=int((coplanar & ~misoriented).sum()),
    )


def weld(vertices):
    """For each vertex, the index of the first vertex at exactly the same position, (V,) int64.

    Exact, not within a tolerance, so that a welded mesh keeps every
    position: the volume's faces then meet the scene's triangles exactly.
    """
    # + 0.0 turns -0.0 into 0.0, which is the same point.
    _, first, inverse = np.unique(vertices + 0.0, axis=0, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)].astype(np.int64)


def _edge_use_counts(faces, vertex_count):
    """(open, non-manifold): how many undirected edges one face uses, and more than two."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    lo, hi = directed.min(axis=1), directed.max(axis=1)
    _, uses = np.unique(lo * vertex_count + hi, return_counts=True)
    return int((uses == 1).sum()), int((uses > 2).sum())


def _winds_forward(faces, edges):
    """True where ``faces[i]`` traverses ``edges[i] = (a, b)`` as ``a -> b`` (not ``b -> a``)."""
    position_a = np.argmax(faces == edges[:, :1], axis=1)
    position_b = np.argmax(faces == edges[:, 1:], axis=1)
    return (position_b - position_a) % 3 == 1


def _coplanar_groups(face_count, coplanar_pairs):
    """Connected components of faces joined by coplanar edges, (F,) int64."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix(
        (np.ones(len(coplanar_pairs)), (coplanar_pairs[:, 0], coplanar_pairs[:, 1])), shape=(face_count, face_count)
    )
    _, labels = connected_components(graph, directed=False)
    return labels.astype(np.int64)


def _plane_of_groups(plane_of_face, face_normals, areas, centers):
    """Per coplanar group: its unit normal and a point on it, both area-weighted."""
    count = int(plane_of_face.max()) + 1 if len(plane_of_face) else 0
    weights = np.maximum(areas, np.finfo(np.float64).tiny)  # a degenerate face still owns its group
    normals = np.zeros((count, 3))
    points = np.zeros((count, 3))
    np.add.at(normals, plane_of_face, face_normals * weights[:, None])
    np.add.at(points, plane_of_face, centers * weights[:, None])
    points /= np.bincount(plane_of_face, weights=weights, minlength=count)[:, None]
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0), points


def light_facing(adjacency, light):
    """(F,) bool: each face's plane faces ``light`` (``n . to_light >= 0``), decided per coplanar group."""
    if light.kind == "directional":
        side = adjacency.plane_normals @ -normalize(light.direction)
    else:
        side = np.einsum("ij,ij->i", adjacency.plane_normals, light.position - adjacency.plane_points)
    return (side >= 0.0)[adjacency.plane_of_face]


def silhouette_edges(adjacency, facing):
    """(S, 2) vertex indices of the silhouette edges, each wound as in its non-light-facing face."""
    left_facing, right_facing = facing[adjacency.left], facing[adjacency.right]
    silhouette = left_facing != right_facing
    # The edge is wound a -> b in `left` and b -> a in `right`: keep the
    # winding of whichever of the two faces away from the light.
    edges = adjacency.edges[silhouette]
    return np.where(left_facing[silhouette, None], edges[:, ::-1], edges)
