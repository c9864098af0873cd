"""Scene approximations on a 3D grid, built once per scene: a signed distance field and a voxel opacity pyramid.

The distance field holds, at the centre of every cell of a grid over the
scene's bounds (cubic cells, ``resolution`` along the longest side, two cells
of margin), the signed distance to the nearest triangle, computed exactly by
libigl (an AABB tree; the sign by the winding number, so meshes that are not
watertight get a sign too; they are named in the metrics). Chosen by
measurement over a voxelisation and a Euclidean distance transform: exact
distances at the cell centres instead of errors of up to a cell. The
distance is libigl's unsigned one and the sign its fast winding number
(G. Barill, N. Dickson, R. Schmidt, D. Levin, A. Jacobson, "Fast Winding
Numbers for Soups and Clouds", SIGGRAPH 2018; inside where it exceeds 1/2,
as libigl's exact winding number decides): the same float32 field as the
exact winding number's on pillars, sphere-over-plane,
spheres-under-area-light, translucent-panes, thin-walls, corner-room and
degenerate-triangles at 96 cells, sooner where meshes have many triangles
(on 2 loaded cores: pillars' 250k cells 12.0 s -> 2.0 s, corner-room's
470k 60 s -> 5.1 s; scenes of boxes alone, about 1 s, alike).

*The default grid* (:func:`default_resolution`, for a technique whose
``grid`` option is left at 0) follows the scene's thinnest caster: the
least smallest side of a mesh's bounding box, a ground left out (a mesh
whose box spans the scene's box along its two longest sides: what the
others stand on; it shadows nothing above it). It takes
:data:`CELLS_ACROSS_CASTER` cells across that caster, never fewer than the
technique's floor, and no more than :data:`MEMORY_BUDGET` (16 MiB) allows
the field and its pyramid: about 1.96 million cells, 8 s (thin-walls) to
19 s (corner-room) to build on 2 loaded cores. Pillars gets 120 cells
(cell 0.2, a quarter of its 0.8-wide pillars); thin-walls, corner-room and
the rooms the budget's most. A caster thinner than a cell may vanish from
the field (hybrid.compare.field_errors: *caster thinner than a cell*).

The voxel opacity of a cell is ``clamp(0.5 - sdf / cell, 0, 1)``: 1 inside,
falling to 0 half a cell outside a surface; its mip pyramid (the GPU's box
filter) gives the coverage of ever larger blocks, what a cone of that
diameter sees. A dense 3D texture with mips costs about 8/7 of its base
level; a sparse voxel octree (Crassin et al. 2011) would store only the
cells near surfaces, roughly the surface area over the cell area times a
node's size, at the price of a tree walk per sample. Geometry thinner than
a cell is blurred into partial opacity and may vanish from coarse levels:
the floor the tests state.

Both upload as R32F 3D textures sampled with trilinear filtering; texture
coordinates are ``(p - origin) / extent``.
"""

import math
from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.graph import METRICS, Accounting, Pass

MARGIN_CELLS = 2
#: The default grid's cells across the thinnest caster: sphere tracing leaves 1.5 cells off the surface, so its offset stays under half of that caster.
CELLS_ACROSS_CASTER = 4
#: What the default grid's field and pyramid may take: float32 cells, the pyramid 8/7 of them again (about 1.96 million cells).
MEMORY_BUDGET = 16 * 2**20
#: The finest grid an option or a default may ask for.
MAX_RESOLUTION = 512


@dataclass(frozen=True)
class SceneGrid:
    """A grid of cubic cells over the scene: origin (3,), cell size, dims (nx, ny, nz)."""

    origin: np.ndarray
    cell: float
    dims: tuple

    @classmethod
    def over(cls, bounds, resolution):
        low, high = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
        cell = float((high - low).max()) / resolution
        dims = tuple(int(v) for v in np.ceil((high - low) / cell) + 2 * MARGIN_CELLS)
        return cls(low - MARGIN_CELLS * cell, cell, dims)

    @property
    def extent(self):
        return np.asarray(self.dims) * self.cell

    def centres(self):
        """(nx * ny * nz, 3) cell centres, x fastest (the order a 3D texture takes)."""
        axes = [self.origin[i] + (np.arange(n) + 0.5) * self.cell for i, n in enumerate(self.dims)]
        z, y, x = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
        return np.stack([x, y, z], axis=-1).reshape(-1, 3)


def signed_distance_grid(vertices, faces, grid):
    """(nz, ny, nx) float32 signed distances at the cell centres (negative inside): libigl's exact distance, the fast winding number's sign."""
    import igl

    centres, v, f = grid.centres(), np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    distance, *_ = igl.signed_distance(centres, v, f, sign_type=igl.SIGNED_DISTANCE_TYPE_UNSIGNED)
    inside = igl.fast_winding_number(v, f, centres) > 0.5  # as libigl's exact winding number signs it: 1 - 2 w < 0
    return np.where(inside, -distance, distance).reshape(grid.dims[::-1]).astype(np.float32)


def volume_bytes(dims):
    """The bytes of a field of ``dims`` cells and its pyramid (the ``memory_bytes`` metric)."""
    field = 4 * int(np.prod(dims))
    return field + int(field * 8 / 7)


def thinnest_caster(meshes):
    """(name, thickness, ground): the mesh whose bounding box's smallest side is the least, a ground left out (the module docstring), and the ground's name or None."""
    boxes = [(np.asarray(m.vertices, np.float64).min(axis=0), np.asarray(m.vertices, np.float64).max(axis=0)) for m in meshes]
    low, high = np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)
    span = high - low
    across = np.argsort(span)[1:]  # the scene box's two longest axes
    grounds = [i for i, (lo, hi) in enumerate(boxes) if np.all(hi[across] - lo[across] >= span[across] * (1.0 - 1e-6))]
    left_out = grounds if len(grounds) < len(meshes) else []
    sides = [float((hi - lo).min()) if i not in left_out else math.inf for i, (lo, hi) in enumerate(boxes)]
    thinnest = next(i for i, side in enumerate(sides) if side <= min(sides) * (1.0 + 1e-6))  # of equals the first, whatever rounding says
    ground = meshes[left_out[0]].name if len(left_out) == 1 else None
    return meshes[thinnest].name, sides[thinnest], ground


def default_resolution(meshes, bounds, floor):
    """(cells along the longest side, the sentence saying where they came from): the module docstring's default grid."""
    name, thickness, ground = thinnest_caster(meshes)
    longest = float(np.subtract(bounds[1], bounds[0]).max())
    # ratio * (1 - 1e-6): a ratio float32 rounding puts a hair above a whole number (120.00001) is that number, scaled or not
    wanted = math.ceil(CELLS_ACROSS_CASTER * longest / thickness * (1.0 - 1e-6)) if thickness > 0 else math.inf
    fits = _largest_within_budget(bounds)
    resolution = int(min(max(wanted, floor), fits))
    cell = SceneGrid.over(bounds, resolution).cell
    caster = f"'{name}' ({thickness:.3g}, its box's smallest side{f'; {ground!r}, spanning the scene, left out' if ground else ''})"
    head = f"grid {resolution} cells (cell {cell:.3g})"
    if resolution == fits == MAX_RESOLUTION and wanted > fits:
        why = f"the finest grid there is; {CELLS_ACROSS_CASTER} cells across the thinnest caster, {caster}, would take more than {MAX_RESOLUTION} cells"
    elif resolution == fits and wanted > fits:
        why = f"the most the {MEMORY_BUDGET // 2**20} MiB memory budget allows the field and its pyramid; {CELLS_ACROSS_CASTER} cells across the thinnest caster, {caster}, would take {'more than ' + str(MAX_RESOLUTION) if wanted > MAX_RESOLUTION else wanted} cells"
    elif resolution == floor and wanted < floor:
        why = f"never coarser than {floor} cells; {CELLS_ACROSS_CASTER} cells across the thinnest caster, {caster}, would take {wanted} cells"
    else:
        why = f"{CELLS_ACROSS_CASTER} cells across the thinnest caster, {caster}, within the {MEMORY_BUDGET // 2**20} MiB memory budget"
    return resolution, f"{head}: {why}"


def budget_dims(bounds, resolution):
    """The grid's cells per axis as the budget counts them: :meth:`SceneGrid.over`'s, but a side a hair over a whole number of cells (float rounding) is that number, so that the count is the same at any scale."""
    span = np.subtract(bounds[1], bounds[0]).astype(np.float64)
    cell = float(span.max()) / resolution
    return tuple(int(v) for v in np.ceil(span / cell * (1.0 - 1e-6)) + 2 * MARGIN_CELLS)


def _largest_within_budget(bounds):
    """The most cells along the longest side (at most :data:`MAX_RESOLUTION`) whose field and pyramid fit :data:`MEMORY_BUDGET`."""
    low, high = 4, MAX_RESOLUTION
    if volume_bytes(budget_dims(bounds, high)) <= MEMORY_BUDGET:
        return high
    while high - low > 1:  # the bytes grow with the resolution
        middle = (low + high) // 2
        low, high = (middle, high) if volume_bytes(budget_dims(bounds, middle)) <= MEMORY_BUDGET else (low, middle)
    return low


def opacity(sdf, cell):
    """Voxel opacity: 1 inside, falling to 0 half a cell outside a surface."""
    return np.clip(0.5 - sdf / cell, 0.0, 1.0).astype(np.float32)


@dataclass
class SceneVolume:
    """The GPU side: the 3D textures and the grid they cover."""

    grid: SceneGrid
    sdf: object  # R32F 3D texture, trilinear
    opacity: object  # R32F 3D texture with mips, trilinear


def volume_resource(resolution):
    """The scene volume of ``resolution`` cells along the longest side: ``volume.r<N>``."""
    return names.resource(f"volume.r{resolution}", "grid")


class SceneVolumePass(Pass):
    """Build the distance field and the opacity pyramid of the scene, once (setup: timed, reported apart, reused)."""

    accounting = Accounting.SCENE_SETUP
    shared = True  # every technique of this grid reads the one volume

    def __init__(self, resolution, bounds):
        self.resolution = resolution
        self.name = volume_resource(resolution)
        self.result = names.parse(self.name).subject  # its build time is its own result's setup
        self.description = f"signed distance field and voxel opacity pyramid, {resolution} cells along the longest side (libigl)"
        self.outputs = (self.name,)
        longest = float(np.subtract(bounds[1], bounds[0]).max())
        self.derived = (f"cell size {SceneGrid.over(bounds, resolution).cell:.3g}: the scene box's longest side ({longest:.3g}) over {resolution} cells",)

    def execute(self, frame, inputs):
        ctx, scene = frame.gl, frame.scene
        grid = SceneGrid.over(scene.bounds(), self.resolution)
        sdf = signed_distance_grid(*scene.triangles(), grid)
        field = ctx.texture3d(grid.dims, 1, sdf.tobytes(), dtype="f4")
        field.filter = (ctx.LINEAR, ctx.LINEAR)
        field.repeat_x = field.repeat_y = field.repeat_z = False
        pyramid = ctx.texture3d(grid.dims, 1, opacity(sdf, grid.cell).tobytes(), dtype="f4")
        pyramid.build_mipmaps()
        pyramid.filter = (ctx.LINEAR_MIPMAP_LINEAR, ctx.LINEAR)
        pyramid.repeat_x = pyramid.repeat_y = pyramid.repeat_z = False
        memory = volume_bytes(grid.dims)
        not_watertight = [mesh.name for mesh in scene.meshes if not _watertight(mesh)]
        metrics = {"grid_cells": [int(v) for v in grid.dims], "cell_size": grid.cell, "memory_bytes": memory, "meshes_not_watertight": not_watertight}
        return {self.name: SceneVolume(grid, field, pyramid), METRICS: metrics}


def _watertight(mesh):
    import trimesh

    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=True).is_watertight


def volume_uniforms(volume):
    """The uniforms of shaders/scene_volume.glsl."""
    return {"volume_origin": tuple(map(float, volume.grid.origin)), "volume_extent": tuple(map(float, volume.grid.extent)), "cell_size": float(volume.grid.cell)}
