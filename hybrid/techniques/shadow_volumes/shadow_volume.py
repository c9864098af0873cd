"""Stencil shadow volumes: count, per pixel, the volumes a view ray is inside.

Crow (1977) bounds the region an occluder shadows by faces extruded from its
edges away from the light; Heidmann (1991) counts them with the stencil
buffer: fill the z-buffer from the camera, then per light clear the counter,
add the volume faces that face the camera and subtract those that face away,
where they pass the depth test; a pixel is lit where the count is 0. Everitt
& Kilgard (2002, "Practical and Robust Stenciled Shadow Volumes for
Hardware-Accelerated Rendering") make it robust: *z-fail* (Carmack's
reverse) counts the faces behind the surface instead of in front, which stays
right when the camera is inside a volume, at the price of closing each volume
with a light cap and a dark cap; volumes are extruded to infinity (w = 0) and
the camera's far plane is put there too, so nothing is clipped.

The passes (:meth:`ShadowVolumeTechnique.light_passes`):

- ``shadow_volume.adjacency``: each mesh's edge adjacency
  (:mod:`.silhouette`), once per scene: load-time work, reported with
  the mesh topology under ``results["shadow_volume"]`` but not as cost;
- ``shadow_volume.depth``: the camera's z-fill with the infinite projection
  (its time is the cost shared by all lights, ``results["shadow_volume"]``);
- ``shadow_volume:<light>.volume``: the light's volume on the CPU in float64:
  brute-force silhouettes, extrusion, caps, the choice of z-pass or z-fail;
- ``shadow_volume:<light>.count``: upload, count in an R32F target with
  additive blending (moderngl has no stencil state), read back the count
  ``shadow_volume:<light>.count`` and the visibility
  ``shadow_volume:<light>.visibility`` (1 where the count is 0 or less,
  see :class:`CountPass`).

Self-shadowing. A G-buffer point lies exactly on a surface, and a lit
surface is a light cap of its own volume, so the test must not let a surface
shadow itself. No depth offset is used: the caps are the scene's own
triangles in their own vertex order, drawn with the same vertex stage as the
z-fill (an ``invariant`` position), so a cap's depth equals the stored depth
bit for bit, and the tie is split on purpose. z-pass counts the faces
strictly in front of the surface (LESS), so not the cap it lies on; z-fail
counts the faces at or behind it (GEQUAL), so the cap as it enters the
volume. Either way the surface counts as lying on the light's side of its own
cap: lit. (That is why light caps wound away from the light are not turned
round but counted with the opposite sign: see :class:`ShadowVolume`.) The
same care makes the naive method exact: the quad two neighbouring triangles
share is drawn from identical vertices by both, once each way, and cancels.

Meshes that are not closed (open, non-manifold or misoriented edges:
:attr:`.silhouette.EdgeAdjacency.closed`) have no silhouette volume.
They fall back to per-triangle volumes: every triangle, turned to face the
light, gets its own closed volume, which is exact for any triangle soup, at
the naive method's cost. The volume pass names each such mesh and its count
of bad edges in its metrics (``per_triangle_meshes``); nothing is refused.

Directional lights extrude every vertex to the same point at infinity, so a
side quad is one triangle and the dark cap is a point, left out. A spot light
casts the volume of a point light at its position; its cone is applied by
the receivers (:func:`hybrid.truth.receivers`): a pixel outside it, or facing
away from the light, is no receiver and gets visibility 0.

Options: docs/techniques.md (generated from the options dataclass), or ``hybrid analyze --help``.
"""

from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.names import resource
from ...core.graph import METRICS, Accounting, Deferred, Pass
from ...raster.gl import deferred_read, read_texture
from ...raster.light_space import box_corners
from ...raster.shader_loader import load_program
from ...scene.transforms import gl_matrix, normalize
from ..hard_shadow import HardShadowTechnique
from ..technique import check_one_of, option, register
from .silhouette import edge_adjacency, light_facing, silhouette_edges

SHADER = "shadow_volume"
METHODS = ("silhouette", "naive")
MODES = ("auto", "zpass", "zfail")
# Everitt & Kilgard's tweaked infinite projection: points at infinity land at
# window depth 1 - epsilon/2 instead of exactly 1, so round-off never clips
# them; 2^-22 is still representable in a 24-bit depth buffer.
INFINITE_FAR_EPSILON = 2.0**-22
# The near rectangle is widened by this fraction of its size before the z-pass
# safety test, so that a volume grazing its border still selects z-fail.
NEAR_RECTANGLE_MARGIN = 0.01
# A count is an integer, and lit means a count of 0 or less (see CountPass).
COUNT_THRESHOLD = 0.5


@dataclass(frozen=True)
class ShadowVolumeOptions:
    method: str = option("silhouette", "silhouette (quads on silhouette edges) | naive (3 quads per light-facing triangle)")
    mode: str = option("auto", "zpass | zfail (Carmack's reverse) | auto: zfail where a volume may reach the near plane")

    def __post_init__(self):
        check_one_of("method", self.method, METHODS)
        check_one_of("mode", self.mode, MODES)


@dataclass(frozen=True)
class ShadowVolume:
    """One light's volume, ready to draw: homogeneous float32 triangles (T, 3, 4).

    ``outward`` is wound with outward normals. ``inward`` holds triangles
    whose vertex order is fixed by something else than their facing (a light
    cap keeps its mesh's order, so that its depth matches the z-fill's; a side
    quad starts at its lesser endpoint): they are wound inward and counted
    with the opposite sign.
    """

    zfail: bool
    outward: np.ndarray
    inward: np.ndarray
    silhouette_edges: int
    per_triangle_meshes: tuple  # defects of the meshes that fell back to per-triangle volumes

    @property
    def triangle_count(self):
        return len(self.outward) + len(self.inward)


@register
class ShadowVolumeTechnique(HardShadowTechnique):
    name = "shadow_volume"
    description = "stencil shadow volumes: silhouettes extruded to infinity, z-pass or z-fail, counted in a float target"
    order = 10
    light_kinds = ("directional", "spot", "point")
    Options = ShadowVolumeOptions

    def passes(self, scene, settings):
        shared = [AdjacencyPass(self.name), DepthPass(self.name)]  # once for every light
        return shared + super().passes(scene, settings)

    def light_passes(self, light):
        return [VolumePass(self.name, light, self.options), CountPass(self.name, light)]

    def light_outputs(self, light):
        return (resource(self.name, "count", light.name),)


# --- volume geometry (CPU, float64) -----------------------------------------


def homogeneous(points):
    """(..., 3) points as (..., 4) with w = 1."""
    return np.concatenate([points, np.ones((*points.shape[:-1], 1))], axis=-1)


def at_infinity(points, light):
    """(..., 4) the points at infinity beyond ``points`` seen from ``light``: (p - L, 0), or (d, 0) for a sun."""
    if light.kind == "directional":
        away = np.broadcast_to(normalize(light.direction), points.shape)
    else:
        away = points - light.position
    return np.concatenate([away, np.zeros((*points.shape[:-1], 1))], axis=-1)


def side_triangles(p, q, light):
    """(outward, inward) triangles (K, 3, 4) of the quads extruded from edges ``p -> q`` (N, 3).

    ``p -> q`` is wound as in a face away from the light, so that the quad
    ``(p, q, q_inf, p_inf)`` faces out of the volume; for a directional light
    ``q_inf == p_inf`` and the quad is one triangle. Each quad is emitted from
    its lesser endpoint (in lexicographic order of position): two volumes that
    share an edge (the naive volumes of neighbouring triangles) then draw it
    from identical vertices, once outward and once wound the other way into
    ``inward``, counted with the opposite sign, and the two cancel exactly
    rather than to within rounding.
    """
    forward = _lexicographically_less(p, q)
    lo, hi = np.where(forward[:, None], p, q), np.where(forward[:, None], q, p)
    lo1, hi1, hi_inf = homogeneous(lo), homogeneous(hi), at_infinity(hi, light)
    if light.kind == "directional":
        quads = np.stack([lo1, hi1, hi_inf], axis=1)[None]
    else:
        lo_inf = at_infinity(lo, light)
        quads = np.stack([np.stack([lo1, hi1, hi_inf], axis=1), np.stack([lo1, hi_inf, lo_inf], axis=1)])
    return quads[:, forward].reshape(-1, 3, 4), quads[:, ~forward].reshape(-1, 3, 4)


def _lexicographically_less(p, q):
    """(N,) bool: point ``p[i]`` comes before ``q[i]`` ordered by x, then y, then z."""
    less = np.zeros(len(p), dtype=bool)
    for axis in (2, 1, 0):
        less = np.where(p[:, axis] == q[:, axis], less, p[:, axis] < q[:, axis])
    return less


def dark_cap(corners, light):
    """Triangles (N, 3) projected to infinity from the light; none for a directional light (they are points)."""
    if light.kind == "directional":
        return np.zeros((0, 3, 4))
    return at_infinity(corners, light)


def silhouette_volume(adjacency, light, zfail):
    """(outward, inward, silhouette edge count) of a closed mesh: sides on its silhouette, caps for z-fail."""
    facing = light_facing(adjacency, light)
    edges = silhouette_edges(adjacency, facing)
    vertices = adjacency.vertices
    outward, inward = side_triangles(vertices[edges[:, 0]], vertices[edges[:, 1]], light)
    if zfail:
        corners = vertices[adjacency.faces]
        outward = np.concatenate([outward, homogeneous(corners[facing]), dark_cap(corners[~facing], light)])
    return outward, inward, len(edges)


def triangle_volumes(corners, facing, light, zfail):
    """(outward, inward) per-triangle volumes (Crow 1977) of triangles (N, 3, 3) turned to face the light."""
    toward = np.where(facing[:, None, None], corners, corners[:, [0, 2, 1]])
    a, b, c = toward[:, 0], toward[:, 1], toward[:, 2]
    # Edge a -> b of a light-facing triangle is b -> a in the face beyond it.
    outward, inward = side_triangles(np.concatenate([b, c, a]), np.concatenate([a, b, c]), light)
    if zfail:
        outward = np.concatenate([outward, homogeneous(corners[facing]), dark_cap(toward[:, [0, 2, 1]], light)])
        inward = np.concatenate([inward, homogeneous(corners[~facing])])
    return outward, inward


def build_volume(adjacencies, light, *, method, zfail):
    """The :class:`ShadowVolume` of every mesh for ``light``."""
    outward, inward, edge_count, fallbacks = [], [], 0, []
    for adjacency in adjacencies:
        if adjacency.closed and method == "silhouette":
            out, into, edges = silhouette_volume(adjacency, light, zfail)
            edge_count += edges
        else:
            corners = adjacency.vertices[adjacency.faces]
            facing = light_facing(adjacency, light)
            if adjacency.closed:
                # Naive volumes of a closed mesh: its light-facing triangles
                # already cover everything its other triangles would.
                corners, facing = corners[facing], facing[facing]
            else:
                fallbacks.append(adjacency.defect())
            out, into = triangle_volumes(corners, facing, light, zfail)
        outward.append(out)
        inward.append(into)
    return ShadowVolume(
        zfail=zfail,
        outward=np.concatenate(outward).astype(np.float32),
        inward=np.concatenate(inward).astype(np.float32),
        silhouette_edges=edge_count,
        per_triangle_meshes=tuple(fallbacks),
    )


# --- choosing z-pass or z-fail ----------------------------------------------


def near_rectangle(camera, margin=NEAR_RECTANGLE_MARGIN):
    """The 4 world-space corners (4, 3) of the camera's near-plane rectangle, widened by ``margin``."""
    view = camera.view_matrix()
    right, up, forward = view[0, :3], view[1, :3], -view[2, :3]
    half_height = camera.near * np.tan(np.radians(camera.fov_y) / 2.0) * (1.0 + margin)
    half_width = half_height * camera.aspect
    center = camera.eye + forward * camera.near
    return np.array([center + sx * half_width * right + sy * half_height * up for sx in (-1, 1) for sy in (-1, 1)])


def near_plane_may_be_shadowed(camera, light, meshes, scene_bounds):
    """Whether any mesh may shadow the camera's near rectangle: then z-pass can miscount, and z-fail is needed.

    The points of the near rectangle that a mesh shadows lie in the convex
    hull of the rectangle and the light (for a directional light, the
    rectangle swept toward it past the scene), the near-clip volume of
    McGuire et al. (2003, "Fast, Practical and Robust Shadows"); a mesh that
    does not meet it cannot shadow the rectangle. Each mesh's bounding box
    is tested against that hull by separating axes, so the answer is
    conservative: True may be a false alarm, False is certain.
    """
    corners = near_rectangle(camera)
    if light.kind == "directional":
        toward = -normalize(light.direction)
        lo, hi = scene_bounds
        reach = 2.0 * (np.linalg.norm(hi - lo) + np.linalg.norm(camera.eye - (lo + hi) / 2.0)) + camera.near
        hull = np.concatenate([corners, corners + reach * toward])
        directions = [corners[1] - corners[0], corners[2] - corners[0], toward]
    else:
        hull = np.concatenate([corners, light.position[None]])
        directions = [corners[1] - corners[0], corners[2] - corners[0], *(corners - light.position)]
    directions += list(np.eye(3))
    for mesh in meshes:
        box = box_corners((mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)))
        if _convex_sets_overlap(hull, box, directions):
            return True
    return False


def _convex_sets_overlap(a, b, edge_directions):
    """Separating-axis test of two convex hulls of points, given every edge direction of both.

    The face normals of both hulls and the crosses of their edges are among
    the pairwise crosses of the edge directions; touching counts as overlap.
    """
    directions = np.asarray(edge_directions, dtype=np.float64)
    i, j = np.triu_indices(len(directions), k=1)
    axes = np.concatenate([directions, np.cross(directions[i], directions[j])])
    pa, pb = a @ axes.T, b @ axes.T
    separated = (pa.max(axis=0) < pb.min(axis=0)) | (pb.max(axis=0) < pa.min(axis=0))
    return not separated.any()


def uses_zfail(mode, scene, light):
    """The counting mode an option asks for: z-fail for "zfail", and for "auto" where z-pass may fail."""
    if mode == "auto":
        return near_plane_may_be_shadowed(scene.camera, light, scene.meshes, scene.bounds())
    return mode == "zfail"


# --- the passes ---------------------------------------------------------------


class AdjacencyPass(Pass):
    """Edge adjacency of every mesh: load-time work, once per scene, so not timed as the technique's cost."""

    accounting = Accounting.SCENE  # depends on the scene alone

    def __init__(self, technique):
        self.name = resource(technique, "adjacency")
        self.result = technique
        self.description = "edge adjacency, coplanar groups and open edges of every mesh (once per scene)"
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        adjacencies = [edge_adjacency(mesh) for mesh in frame.scene.meshes]
        not_closed = [adjacency.defect() for adjacency in adjacencies if not adjacency.closed]
        metrics = {"meshes": len(adjacencies), "meshes_not_closed": not_closed}
        return {self.outputs[0]: adjacencies, METRICS: metrics}


@dataclass
class ZBuffer:
    """The camera's z-fill for the volumes: its framebuffer (R32F counter + depth) and projection."""

    framebuffer: object
    projection: np.ndarray


def volume_projection(camera):
    """The camera's projection with the far plane at infinity, tweaked by :data:`INFINITE_FAR_EPSILON`."""
    projection = camera.projection_matrix(far=np.inf)
    projection[2, 2] += INFINITE_FAR_EPSILON
    projection[2, 3] += INFINITE_FAR_EPSILON * camera.near
    return projection


class DepthPass(Pass):
    """The camera's z-buffer under the infinite projection, shared by every light's count."""

    accounting = Accounting.SCENE_RENDER  # depends on the scene alone; the counts never write depth

    def __init__(self, technique):
        self.name = resource(technique, "depth")
        self.result = technique
        self.description = "fill the camera's z-buffer with an infinite far plane (shared by every light)"
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        ctx, camera = frame.gl, frame.scene.camera
        fbo = frame.gl_object(self, "counter", lambda: _count_framebuffer(ctx, camera))
        projection = volume_projection(camera)
        program = load_program(ctx, SHADER, {"DEPTH_ONLY": 1})
        _set_camera(program, camera, projection)
        fbo.depth_mask = True
        fbo.use()
        fbo.clear(0.0, depth=1.0)
        ctx.disable(ctx.BLEND | ctx.CULL_FACE)
        ctx.enable(ctx.DEPTH_TEST)
        ctx.depth_func = "<"
        frame.triangle_vao(program).render()  # vec3 positions arrive as vec4 with w = 1
        return {self.outputs[0]: ZBuffer(fbo, projection)}


def _count_framebuffer(ctx, camera):
    size = (camera.width, camera.height)
    return ctx.framebuffer(color_attachments=[ctx.texture(size, 1, dtype="f4")], depth_attachment=ctx.depth_texture(size))


def _set_camera(program, camera, projection):
    program["view"].write(gl_matrix(camera.view_matrix()))
    program["projection"].write(gl_matrix(projection))


class VolumePass(Pass):
    """One light's volume on the CPU: silhouettes (or naive quads), extrusion to infinity, caps for z-fail."""

    accounting = Accounting.RENDER

    def __init__(self, technique, light, options):
        self.light, self.config = light, options
        self.name = resource(technique, "volume", light.name)
        self.result = names.result_key(technique, light.name)
        self.description = f"extrude the {options.method} volume of '{light.name}' to infinity ({options.mode})"
        self.inputs = (resource(technique, "adjacency"),)
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        zfail = uses_zfail(self.config.mode, frame.scene, self.light)
        volume = build_volume(inputs[self.inputs[0]], self.light, method=self.config.method, zfail=zfail)
        metrics = {
            "mode_used": "zfail" if zfail else "zpass",
            "silhouette_edges": volume.silhouette_edges,
            "volume_triangles": volume.triangle_count,
            "per_triangle_meshes": list(volume.per_triangle_meshes),
        }
        return {self.outputs[0]: volume, METRICS: metrics}


class CountPass(Pass):
    """Count one light's volume faces against the z-buffer; lit where the count is 0 or less.

    The count is the number of volumes a surface point lies in (their
    winding number), never negative for closed, outward-wound volumes. A
    negative count therefore means a face was counted whose partner was not:
    a tie at an edge both share with the surface (a pixel on a caster's
    outline), or, in z-pass, a volume the near plane cut open. The point is
    outside the volume that was miscounted, so it is lit: a stencil buffer,
    which wraps -1 to 255, cannot tell this, a float counter can.
    """

    accounting = Accounting.RENDER

    def __init__(self, technique, light):
        self.light = light
        self.name = resource(technique, "count", light.name)
        self.result = names.result_key(technique, light.name)
        self.description = f"count the volume faces of '{light.name}' in a float target (additive blending)"
        self.inputs = (resource(technique, "volume", light.name), resource(technique, "depth"), names.receivers(light.name))
        self.outputs = (resource(technique, "visibility", light.name), resource(technique, "count", light.name))

    def execute(self, frame, inputs):
        counter = draw_count(frame.gl, frame.scene.camera, inputs[self.inputs[1]], inputs[self.inputs[0]])
        count = deferred_read(counter, 1)  # read back after timing: analysis, not the technique

        def visibility():
            return (inputs[self.inputs[2]] & (count()[..., 0] < COUNT_THRESHOLD)).astype(np.float32)

        return {self.outputs[0]: Deferred(visibility), self.outputs[1]: Deferred(lambda: count()[..., 0])}


def count_volume(ctx, camera, zbuffer, volume):
    """:func:`draw_count`, then the count read back, (H, W) float32."""
    return read_texture(draw_count(ctx, camera, zbuffer, volume), 1)[..., 0]


def draw_count(ctx, camera, zbuffer, volume):
    """Draw ``volume`` into the counter of ``zbuffer`` (depth kept); returns the R32F counter texture."""
    program = load_program(ctx, SHADER)
    _set_camera(program, camera, zbuffer.projection)
    fbo = zbuffer.framebuffer
    fbo.depth_mask = False  # also keeps the z-fill through the clear
    fbo.use()
    fbo.clear(0.0)
    ctx.disable(ctx.CULL_FACE)
    ctx.enable(ctx.DEPTH_TEST | ctx.BLEND)
    ctx.blend_func = ctx.ONE, ctx.ONE
    ctx.depth_func = ">=" if volume.zfail else "<"
    front_weight = -1.0 if volume.zfail else 1.0
    try:
        _draw(ctx, program, volume.outward, front_weight)
        _draw(ctx, program, volume.inward, -front_weight)
    finally:
        ctx.depth_func = "<"
        ctx.blend_func = ctx.DEFAULT_BLENDING
        ctx.disable(ctx.BLEND)
        fbo.depth_mask = True
    return fbo.color_attachments[0]


def _draw(ctx, program, triangles, front_weight):
    if not len(triangles):
        return
    program["front_face_weight"].value = front_weight
    buffer = ctx.buffer(np.ascontiguousarray(triangles).tobytes())
    vao = ctx.vertex_array(program, [(buffer, "4f", "in_position")])
    vao.render()  # triangles
    vao.release()
    buffer.release()
