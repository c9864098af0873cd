"""reference.embree_calls (Embree 4's calls in packets from compiled loops) against embreex's EmbreeScene.run: the same answers, bit for bit.

Every query TraceScene makes is asked of a scene built with each binding
on rays of a few scenes: the truths' own rays, random rays, and rays that
graze the meshes: aimed exactly at their vertices and at points on their
edges, run along their edges and in the planes of their faces, and (on
axis-aligned boxes) along a face at the height of an edge.

The one difference: Embree's packet and single-ray code round the
triangle test apart, so a few rays aimed exactly at a vertex or at a point
on an edge (most of them ending there, tfar = 1), about 1 in 10^4, are
answered differently (``benchmarks/embree_binding_agreement.py`` counts
them on every built-in scene, where no truth's answer differs). Exact
rational arithmetic sides with the packets in most of them.
"""

from fractions import Fraction

import numpy as np
import pytest
import trimesh

from hybrid.scene.builtin import builtin_scene
from reference import TraceScene, ambient_occlusion, directional_visibility, embree_calls, embree_rays, offset_ray_origin, point_visibility
from reference.embree_scene import _validate_tfar


def _box(centre, extents):
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(centre)
    return box


def _meshes():
    boxes = [_box([x, 1.5, z], (1.0, 3.0, 1.0)) for x in (-4.0, -1.0, 2.0) for z in (-3.0, 0.0, 3.0)]
    floor = trimesh.Trimesh([[-9, 0, -9], [9, 0, -9], [9, 0, 9], [-9, 0, 9]], [[0, 2, 1], [0, 3, 2]], process=False)
    yield "icosphere", trimesh.creation.icosphere(subdivisions=3)
    yield "boxes on a floor", trimesh.util.concatenate([floor] + boxes)
    for name in ("pillars", "corner-room"):
        vertices, faces = builtin_scene(name).triangles()
        yield name, trimesh.Trimesh(vertices, faces, process=False)


MESHES = dict(_meshes())


def _pair(mesh, **options):
    direct = TraceScene(mesh.vertices, mesh.faces, binding="embree_calls", **options)
    return direct, TraceScene(mesh.vertices, mesh.faces, binding="embreex", **options)


#: The kinds of ray _grazing_rays makes, in its order; the first two are the ones the bindings may answer apart.
KINDS = ("at a vertex", "at an edge point", "along an edge", "in a face's plane", "random", "along a face at an edge")


def _grazing_rays(mesh, n: int, seed: int, kinds: bool = False):
    """(origins, directions, tfar) float64, and with ``kinds`` each ray's index in :data:`KINDS`: rays at vertices and edge points from afar, along edges, in faces' planes, random ones and, on axis-aligned boxes, along a face at an edge's height."""
    rng = np.random.default_rng(seed)
    v32 = mesh.vertices.astype(np.float32).astype(np.float64)  # the corners Embree holds
    faces = mesh.faces[rng.integers(0, len(mesh.faces), n)]
    a, b, c = (v32[faces[:, k]] for k in range(3))
    s = rng.uniform(0.0, 1.0, (n, 1))
    edge_points = (a + s * (b - a)).astype(np.float32).astype(np.float64)
    span = np.ptp(v32, axis=0).max()
    far = rng.normal(size=(n, 3)) * span
    centre = v32.mean(axis=0)
    groups = [
        (far + centre, a - (far + centre), rng.choice([0.999999, 1.0, 1.000001, np.inf], n)),  # at a vertex
        (far + centre, edge_points - (far + centre), rng.choice([1.0, np.inf], n)),  # at a point on an edge
        (a - (b - a), b - a, rng.choice([1.0, 1.5, 2.0, np.inf], n)),  # along an edge, from behind its first corner
        (a - (c - a) * 0.5 - (b - a) * 0.5, (b - a) + (c - a) * 0.25, np.full(n, np.inf)),  # in the face's plane
        (rng.uniform(-1, 1, (n, 3)) * span + centre, rng.normal(size=(n, 3)), rng.uniform(0.0, 2.0, n) * span),  # random
    ]
    if np.allclose(np.abs(mesh.face_normals).max(axis=1), 1.0):  # axis-aligned faces: along a face at an edge's height
        top = v32[:, 1].max()
        o = np.column_stack([np.full(n, v32[:, 0].min() - 1.0), np.full(n, top), rng.uniform(*np.percentile(v32[:, 2], [0, 100]), n)])
        groups.append((o, np.tile([1.0, 0.0, 0.0], (n, 1)), np.full(n, np.inf)))
    origins, directions, tfar = (np.concatenate(x) for x in zip(*groups))
    kind = np.repeat(np.arange(len(groups)), n)
    keep = np.linalg.norm(directions, axis=1) > 0
    rays = origins[keep], directions[keep], tfar[keep]
    return (*rays, kind[keep]) if kinds else rays


def _touches(mesh, o, d, t) -> bool:
    """Whether the closed segment o + s d, s in [0, t], meets a closed triangle of ``mesh`` (float32 corners), in exact rational arithmetic (a ray in a triangle's plane meets none, as in Embree)."""
    o, d = [Fraction(float(x)) for x in o], [Fraction(float(x)) for x in d]
    end = Fraction(float(t)) if np.isfinite(t) else None
    corners = mesh.vertices.astype(np.float32).astype(np.float64)
    for face in mesh.faces:
        a, b, c = ([Fraction(float(x)) for x in corners[k]] for k in face)
        e1, e2, s = [b[i] - a[i] for i in range(3)], [c[i] - a[i] for i in range(3)], [o[i] - a[i] for i in range(3)]
        p = [d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2], d[0] * e2[1] - d[1] * e2[0]]
        q = [s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2], s[0] * e1[1] - s[1] * e1[0]]
        det = sum(e1[i] * p[i] for i in range(3))
        if det == 0:
            continue
        u, v, at = sum(s[i] * p[i] for i in range(3)) / det, sum(d[i] * q[i] for i in range(3)) / det, sum(e2[i] * q[i] for i in range(3)) / det
        if u >= 0 and v >= 0 and u + v <= 1 and at >= 0 and (end is None or at <= end):
            return True
    return False


@pytest.fixture(scope="module", params=list(MESHES))
def scenes(request):
    mesh = MESHES[request.param]
    return (mesh, *_pair(mesh))


def test_the_direct_binding_loads_embree_4_from_embreex_and_traces_in_packets():
    scene = TraceScene([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0, 1, 2]])
    assert scene.binding == "embree_calls"
    assert scene._calls.version.startswith("4.") and scene._calls.width in (1, 4, 8)
    assert "embreex.libs" in str(embree_calls.library().path) or "embreex" in str(embree_calls.library().path)
    assert TraceScene([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0, 1, 2]], binding="embreex").binding == "embreex"
    with pytest.raises(ValueError, match="binding"):
        TraceScene([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0, 1, 2]], binding="optix")


def test_occlusion_is_the_same_bit_for_bit_but_for_a_few_rays_aimed_exactly_at_a_vertex_or_an_edge(scenes):
    mesh, direct, embreex = scenes
    origins, directions, tfar, kind = _grazing_rays(mesh, 4000, seed=1, kinds=True)
    blocked = embreex.occluded(origins, directions, tfar)
    assert 0.05 < blocked.mean() < 0.95
    ours = direct.occluded(origins, directions, tfar)
    aimed = kind < 2
    assert np.array_equal(ours[~aimed], blocked[~aimed])
    assert np.mean(ours[aimed] != blocked[aimed]) <= 1e-3
    assert np.array_equal(direct.raw_occluded(origins, directions, tfar), ours)
    o, d = (x.astype(np.float32) for x in (origins, directions))
    t = np.minimum(tfar, np.finfo(np.float32).max).astype(np.float32)
    codes = direct.occlusion_codes_prepared(o, d, t.copy())
    assert codes.dtype == np.int32 and np.array_equal(codes == 0, ours)
    assert np.array_equal(embreex.occlusion_codes_prepared(o, d, t.copy())[~aimed], codes[~aimed])
    # The AO truth's layout: origins and directions as transposed (3, N) arrays.
    assert np.array_equal(direct.occlusion_codes_prepared(np.ascontiguousarray(o.T).T, np.ascontiguousarray(d.T).T, t.copy()), codes)


def test_where_the_bindings_differ_exact_arithmetic_sides_with_the_packets_at_least_as_often():
    mesh = MESHES["boxes on a floor"]
    direct, embreex = _pair(mesh)
    origins, directions, tfar = _grazing_rays(mesh, 20000, seed=7)
    ours, theirs = direct.occluded(origins, directions, tfar), embreex.occluded(origins, directions, tfar)
    differ = np.flatnonzero(ours != theirs)
    assert len(differ) <= 1e-4 * len(origins)
    o, d = embree_rays(origins, directions)
    t = _validate_tfar(tfar, len(o))
    exact = np.array([_touches(mesh, o[i], d[i], t[i]) for i in differ], bool)
    assert np.sum(exact == ours[differ]) >= np.sum(exact == theirs[differ])


def test_shared_directions_trace_as_coherent_packets_with_the_same_answers(scenes):
    mesh, direct, embreex = scenes
    origins, _, _ = _grazing_rays(mesh, 3000, seed=2)
    for direction in ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.3, 0.8, -0.2]):
        d = np.float32(direction) / np.linalg.norm(np.float32(direction))
        o = origins.astype(np.float32)
        shared = np.broadcast_to(d, o.shape)
        out_direct, out_embreex = np.empty(len(o), np.float32), np.empty(len(o), np.float32)
        direct.escaped_prepared(o, shared, out_direct)
        embreex.escaped_prepared(o, shared, out_embreex)
        assert np.array_equal(out_direct, out_embreex) and 0.0 < out_direct.mean() < 1.0
        assert np.array_equal(direct.occluded(o, d, np.inf), embreex.occluded(o, d, np.inf))


def test_closest_hits_and_distances_are_the_same_bit_for_bit(scenes):
    mesh, direct, embreex = scenes
    origins, directions, tfar = _grazing_rays(mesh, 3000, seed=3)
    ours, theirs = direct.first_hit(origins, directions), embreex.first_hit(origins, directions)
    assert 0.05 < np.mean(ours[1] >= 0) < 0.95
    for a, b in zip(ours, theirs):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    o, d = (x.astype(np.float32) for x in (origins, directions))
    t = np.minimum(tfar, np.finfo(np.float32).max).astype(np.float32)
    assert np.array_equal(direct.distance_prepared(o, d, t.copy()), embreex.distance_prepared(o, d, t.copy()))


def test_the_fused_offset_and_trace_gives_the_visibility_of_the_offset_origins(scenes):
    mesh, direct, embreex = scenes
    rng = np.random.default_rng(4)
    faces = rng.integers(0, len(mesh.faces), 20_000)
    w = rng.dirichlet([1.0, 1.0, 1.0], len(faces))
    points = np.einsum("ij,ijk->ik", w, mesh.vertices[mesh.faces[faces]]).astype(np.float32)
    normals = mesh.face_normals[faces].astype(np.float32)
    for to_light in ([0.2, 1.0, 0.1], [-0.55, 1.0, -0.45], [1.0, 0.0, 0.0]):
        lit = directional_visibility(direct, points, normals, to_light)
        assert np.array_equal(lit, directional_visibility(embreex, points, normals, to_light))
        l32 = (np.asarray(to_light) / np.linalg.norm(to_light)).astype(np.float32)
        raw = embreex.raw_occluded(offset_ray_origin(points, normals, l32, scale=embreex.offset_scale), l32, np.inf)
        assert np.array_equal(lit, (~raw).astype(np.float32))
    light = np.asarray(mesh.vertices).mean(axis=0) + [0.0, np.ptp(mesh.vertices[:, 1]), 0.0]
    assert np.array_equal(point_visibility(direct, points.astype(np.float64), normals, light), point_visibility(embreex, points.astype(np.float64), normals, light))


def test_the_fused_offset_raises_what_the_offset_raises():
    mesh = MESHES["icosphere"]
    direct, embreex = _pair(mesh)
    points = np.zeros((5000, 3))
    normals = np.tile([0.0, 1.0, 0.0], (5000, 1))
    points[4000, 1] = np.nan
    normals[100] = 0.0  # a zero normal early, a NaN point late: the points' error comes first, as offset_ray_origin says
    for scene in (direct, embreex):
        with pytest.raises(ValueError, match="points contain NaN"):
            directional_visibility(scene, points, normals, [0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="points contain NaN"):
        offset_ray_origin(points, normals, [0.0, 1.0, 0.0])


def test_the_ao_truth_is_the_same_with_either_binding():
    mesh = MESHES["corner-room"]
    direct, embreex = _pair(mesh)
    rng = np.random.default_rng(5)
    faces = rng.integers(0, len(mesh.faces), 300)
    points = mesh.triangles_center[faces]
    normals = mesh.face_normals[faces]
    for radius in (0.5, np.inf):
        a = ambient_occlusion(direct, points, normals, radius=radius, samples=64, seed=1)
        b = ambient_occlusion(embreex, points, normals, radius=radius, samples=64, seed=1)
        assert np.array_equal(a.ao, b.ao) and np.array_equal(a.stderr, b.stderr)


def test_a_scene_that_cannot_load_the_library_falls_back_to_embreex_with_the_reason(monkeypatch):
    from reference import embree_scene

    def unavailable(*args, **kwargs):
        raise embree_calls.Unavailable("libembree4 has no symbol rtcOccluded8 (a test)")

    monkeypatch.setattr(embree_calls, "Scene", unavailable)
    monkeypatch.setattr(embree_scene, "_FALLBACK_WARNED", [])
    triangle = ([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[0, 1, 2]])
    with pytest.warns(RuntimeWarning, match="embreex.*rtcOccluded8"):
        scene = TraceScene(*triangle)
    assert scene.binding == "embreex"
    assert scene.occluded([[0.2, 0.2, 1.0]], [0.0, 0.0, -1.0], np.inf).tolist() == [True]
    with pytest.raises(embree_calls.Unavailable):
        TraceScene(*triangle, binding="embree_calls")


def test_empty_queries_and_an_empty_mesh():
    direct = TraceScene(np.zeros((0, 3)), np.zeros((0, 3), int), binding="embree_calls")
    rays = np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]])
    assert direct.occluded(*rays, np.inf).tolist() == [False]
    t, prim, normal = direct.first_hit(*rays)
    assert t.tolist() == [np.inf] and prim.tolist() == [-1] and normal.tolist() == [[0.0, 0.0, 0.0]]
    empty = np.zeros((0, 3))
    assert direct.occluded(empty, empty, np.inf).shape == (0,)
    assert directional_visibility(direct, empty, empty, [0.0, 1.0, 0.0]).shape == (0,)
