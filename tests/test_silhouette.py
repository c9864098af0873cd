"""Edge adjacency and silhouette edges (hybrid.techniques.shadow_volumes.silhouette): pure numerics, no GL."""

from collections import Counter

import numpy as np
import pytest
import trimesh

from hybrid.scene.model import DirectionalLight, Mesh, PointLight
from hybrid.techniques.shadow_volumes.silhouette import edge_adjacency, light_facing, silhouette_edges


def mesh_of(tm, name="mesh"):
    return Mesh(name, np.asarray(tm.vertices, dtype=np.float64), np.asarray(tm.faces, dtype=np.int64))


def cube(name="cube"):
    return mesh_of(trimesh.creation.box(extents=[2.0, 2.0, 2.0]), name)


def sun(direction):
    return DirectionalLight("sun", np.array(direction, dtype=np.float64))


def is_closed_loop_set(edges):
    """Every vertex of a set of directed edges is entered as often as it is left."""
    balance = Counter()
    for a, b in edges:
        balance[a] += 1
        balance[b] -= 1
    return all(v == 0 for v in balance.values())


def test_box_is_closed_and_its_face_diagonals_are_skipped_as_coplanar():
    adjacency = edge_adjacency(cube())
    assert adjacency.closed and adjacency.defect() == ""
    # 18 edges: 12 along the cube's sides, 6 diagonals splitting its square faces.
    assert adjacency.coplanar_edges == 6
    assert len(adjacency.edges) == 12
    assert len(np.unique(adjacency.plane_of_face)) == 6


def test_cube_seen_along_its_diagonal_has_a_hexagonal_silhouette():
    """Three faces face a light along (-1, -1, -1); the edges between them and the other three form a hexagon."""
    adjacency = edge_adjacency(cube())
    facing = light_facing(adjacency, sun([-1.0, -1.0, -1.0]))
    assert facing.sum() == 6  # three square faces, two triangles each
    edges = silhouette_edges(adjacency, facing)
    assert len(edges) == 6
    assert is_closed_loop_set(edges)
    assert len(np.unique(edges)) == 6


@pytest.mark.parametrize(
    "light",
    [sun([0.3, -1.0, 0.2]), PointLight("lamp", np.array([0.5, 3.0, 0.4]))],
    ids=["directional", "point"],
)
def test_sphere_silhouette_is_closed_loops_between_faces_that_disagree(light):
    adjacency = edge_adjacency(mesh_of(trimesh.creation.icosphere(subdivisions=3)))
    facing = light_facing(adjacency, light)
    edges = silhouette_edges(adjacency, facing)
    assert 0 < len(edges) < len(adjacency.edges) / 4
    assert is_closed_loop_set(edges)


def test_silhouette_edge_is_wound_as_in_its_face_away_from_the_light():
    """Wound p -> q as in the face the light does not see, the quad (p, q, q_inf, p_inf) faces out of the volume."""
    adjacency = edge_adjacency(mesh_of(trimesh.creation.icosphere(subdivisions=2)))
    facing = light_facing(adjacency, sun([0.2, -1.0, 0.5]))
    away = adjacency.faces[~facing]
    wound = {(int(f[i]), int(f[(i + 1) % 3])) for f in away for i in range(3)}
    edges = silhouette_edges(adjacency, facing)
    assert all((int(p), int(q)) in wound for p, q in edges)


def test_a_face_the_light_grazes_counts_as_facing_it():
    """Sides parallel to a vertical sun face it (so does the truth: a parallel ray is unoccluded): the silhouette is the bottom square."""
    adjacency = edge_adjacency(cube())
    facing = light_facing(adjacency, sun([0.0, -1.0, 0.0]))
    assert facing.sum() == 10  # all but the bottom face
    edges = silhouette_edges(adjacency, facing)
    assert len(edges) == 4
    assert np.all(adjacency.vertices[edges][..., 1] == -1.0)


def test_duplicated_vertices_are_welded_exactly_so_a_split_box_is_closed():
    """A box stored with its own three vertices per triangle (as STL stores it) is still closed."""
    split = trimesh.creation.box(extents=[1.0, 2.0, 3.0])
    split.unmerge_vertices()
    assert len(split.vertices) == 36
    assert edge_adjacency(mesh_of(split)).closed


def test_a_vertex_moved_by_a_rounding_error_opens_the_mesh():
    """Welding is exact, not within a tolerance: a crack of 1e-9 is an open mesh."""
    split = trimesh.creation.box(extents=[1.0, 1.0, 1.0])
    split.unmerge_vertices()
    vertices = np.asarray(split.vertices).copy()
    vertices[0] += 1e-9
    adjacency = edge_adjacency(Mesh("cracked", vertices, np.asarray(split.faces)))
    assert not adjacency.closed
    # The moved corner's two edges no longer meet the two they were shared with.
    assert adjacency.open_edges == 4


def test_open_quad_reports_its_mesh_and_count_of_open_edges():
    quad = Mesh("quad", np.array([[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1]], dtype=np.float64), np.array([[0, 2, 1], [0, 3, 2]]))
    adjacency = edge_adjacency(quad)
    assert not adjacency.closed
    assert adjacency.open_edges == 4
    assert adjacency.defect() == "mesh 'quad' has 4 open edges"


def test_three_faces_on_one_edge_make_a_non_manifold_edge():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=np.float64)
    fin = Mesh("fins", vertices, np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]))
    adjacency = edge_adjacency(fin)
    assert adjacency.nonmanifold_edges == 1
    assert "1 non-manifold edges" in adjacency.defect()


def test_a_flipped_triangle_makes_its_edges_misoriented():
    box = cube("crate")
    faces = box.faces.copy()
    faces[0] = faces[0, ::-1]
    adjacency = edge_adjacency(Mesh("crate", box.vertices, faces))
    assert not adjacency.closed
    assert adjacency.misoriented_edges == 3
    assert adjacency.defect() == "mesh 'crate' has 3 misoriented edges"


def test_an_inside_out_mesh_still_has_a_closed_silhouette():
    """A consistently wound mesh bounds a volume whichever way it is wound."""
    ball = mesh_of(trimesh.creation.icosphere(subdivisions=2))
    inverted = Mesh("inside-out", ball.vertices, ball.faces[:, ::-1])
    adjacency = edge_adjacency(inverted)
    assert adjacency.closed
    edges = silhouette_edges(adjacency, light_facing(adjacency, sun([0.0, -1.0, 0.3])))
    assert len(edges) > 0 and is_closed_loop_set(edges)
