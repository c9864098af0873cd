"""Scene approximations on a 3D grid, built once per scene: a signed distance field and a voxel opacity pyramid.

The distance field holds, at the centre of every cell of a grid over the
scene's bounds (cubic cells, ``resolution`` along the longest side, two cells
of margin), the signed distance to the nearest triangle, computed exactly by
libigl (an AABB tree; the sign by the winding number, so meshes that are not
watertight get a sign too; they are named in the metrics). Chosen by
measurement over a voxelisation and a Euclidean distance transform: exact
distances at the cell centres instead of errors of up to a cell, in about a
second for 64^3 cells over 5k triangles on 2 cores.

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

from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.graph import METRICS, Accounting, Pass

MARGIN_CELLS = 2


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
    """(nz, ny, nx) float32 signed distances at the cell centres (negative inside), libigl's winding-number sign."""
    import igl

    distance, *_ = igl.signed_distance(
        grid.centres(), np.asarray(vertices, np.float64), np.asarray(faces, np.int64), sign_type=igl.SIGNED_DISTANCE_TYPE_WINDING_NUMBER
    )
    return distance.reshape(grid.dims[::-1]).astype(np.float32)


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
        self.derived = (f"cell size {SceneGrid.over(bounds, resolution).cell:.3g}: the scene box's longest side ({longest:.3g}) over the grid option's {resolution} cells",)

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
        memory = sdf.nbytes + int(sdf.nbytes * 8 / 7)
        not_watertight = [mesh.name for mesh in scene.meshes if not _watertight(mesh)]
        metrics = {"grid_cells": [int(v) for v in grid.dims], "cell_size": grid.cell, "memory_bytes": memory, "meshes_not_watertight": not_watertight}
        return {self.name: SceneVolume(grid, field, pyramid), METRICS: metrics}


def _watertight(mesh):
    import trimesh

    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=True).is_watertight


def volume_uniforms(volume):
    """The uniforms of shaders/scene_volume.glsl."""
    return {"volume_origin": tuple(map(float, volume.grid.origin)), "volume_extent": tuple(map(float, volume.grid.extent)), "cell_size": float(volume.grid.cell)}
