"""A view-dependent sparse voxel opacity clipmap: nested grids centred on the camera, stored as bricks near surfaces.

After A. Panteleev, "Practical real-time voxel-based global illumination
for current GPUs", GTC 2014 (a clipmap: nested grids of the same cell count
centred on the camera, each level's cells twice the last's), with the sparse
storage of C. Crassin, F. Neyret, M. Sainz, S. Green, E. Eisemann,
"Interactive indirect illumination using voxel cone tracing", PG 2011 (a
brick pool reached through an indirection: only the bricks that hold a
surface are stored).

*Levels.* Level ``l`` has ``cells`` cubic cells per side of size
``s_l = cell * 2**l`` (``cell``, the finest, is an option), its origin
snapped to a multiple of ``2 s_l`` around the camera's eye, so every level's
cell faces are faces of the next's and the levels nest. There are as many
levels as it takes for the coarsest to hold the whole scene box around the
eye, and at least enough for the widest cone footprint the AO radius asks
for (:func:`level_count`). Resolution thus follows the camera: a point near
the eye is read at the finest cells, a far one at coarser ones.

*Values.* A cell's opacity is its solid volume fraction estimated from the
scene's signed distance (libigl's exact distance, the fast winding number's
sign, as :mod:`.scene_volume`): at the finest level the dense pyramid's
``clamp(0.5 - sdf / s, 0, 1)`` (the ramp of a plane through the cell); at
a coarser level the mean over its 2x2x2 children of their ramps (one step
of the mip's box filter: the dense pyramid's level 1 exactly, and thin
geometry no longer counted as half a coarse cell). Each level is built
from the field on its own (Panteleev voxelises each level apart), so two
levels agree only as a mip chain's do. A cell whose centre lies farther
than 0.69 s from every surface is wholly empty or wholly solid (children
within 0.433 s of the centre, a child's ramp partial only within s / 4 of
a surface); a brick whose centre lies farther than :data:`BRICK_REACH`
cells from every surface is uniform with its border, and only the bricks
nearer take the field at their cells: the build costs the surface's area
over the cell's, not the volume's cells. (A sign from the winding number
may jump where a mesh is open: a brick there is judged by its centre.)

*Sparse storage.* Each level is cut into bricks of :data:`BRICK`^3 cells.
A brick whose cells and one-cell border are all 0 (empty) or all 1 (solid)
is not stored; the others go to one brick pool (an R32F 3D texture of
``(BRICK + 2)^3``-texel bricks with their border, so hardware trilinear
filtering inside a brick is the dense level's exactly), and the
indirection (an R32F 3D texture, one texel a brick, the levels stacked
along z) holds a stored brick's index in the pool, or -1 (empty) or -2
(solid). ``memory_bytes`` is the two textures' bytes as built;
``stored_cells`` / ``dense_cells`` the cells the pool holds against the
levels' dense count (and the same at the finest level alone).

*Tracing* (shaders/clipmap.glsl): a cone sample of footprint ``d`` reads
level ``log2(d / cell)``, interpolating linearly between the two levels
around it as a mip chain does; a level that does not hold the sample (with
its filter's reach) hands it to the next coarser one, and the march lifts
and steps by that coarser cell (``clip_footprint`` there): resolution
follows the camera.

*Measured* (benchmarks/cone_tracing_resolution.py --grids --across 32 64
128 256 --scenes corner-room pillars --rays 32 --resolution 240x180; 2
loaded cores): corner-room's voxel_ao rmse_occluded falls 0.164 / 0.142 /
0.127 / 0.122 as the finest cell halves from 0.225 to 0.028 (the dense
pyramid at 96: 0.143), the clipmap 0.41 / 1.5 / 6.9 / 26.6 MB as built
(a dense pyramid at the same cell: 0.11 / 0.66 / 4.6 / 34.7 MB), its finest
level holding 1.2% to 3.9% of its dense cells; built in 1.4 / 4.2 / 20 /
165 s. Its error splits (unblurred, occluded pixels, against
hybrid/truth/cone_truth.py) into the cones' own 0.042 (6 cones of 30
degrees, exactly traced: a floor well under gtao's 0.101), the lift's
0.125 and what the voxels and the accumulation add. pillars does not fall
past 64 cells across (0.195 / 0.179 / 0.214 / 0.206): coarse cells lift
their samples a cell more and start a cell out, which offsets the march's
over-occlusion of the ground by the pillars' feet; finer cells reach the
march's own limit. The brick border costs (10/8)^3 = 1.95x the stored
cells, and the indirection is dense over every level: at coarse cells a
dense pyramid is smaller, at 256 cells across the clipmap is.
"""

import math
import zlib
from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.graph import METRICS, Accounting, Pass

#: Cells per side of a brick.
BRICK = 8
#: Texels per side of a stored brick: its cells and a one-cell border.
PADDED = BRICK + 2
#: The most levels a clipmap may have.
MAX_LEVELS = 12
#: Indirection values of bricks the pool does not hold.
EMPTY, SOLID = -1.0, -2.0
#: A cell whose centre is at least this many cells from every surface is uniform (see the module docstring).
UNIFORM_DISTANCE = 0.69


#: The most cells per level side.
MAX_CLIP_CELLS = 512


def default_cells(bounds, eye, cell):
    """Cells per level side for the finest level to hold the scene box around ``eye`` (a multiple of :data:`BRICK`, at most :data:`MAX_CLIP_CELLS`)."""
    low, high = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    farthest = float(np.max(np.maximum(np.abs(high - np.asarray(eye, float)), np.abs(np.asarray(eye, float) - low))))
    return int(min(max(BRICK * math.ceil((2.0 * farthest / cell + 4) / BRICK), 2 * BRICK), MAX_CLIP_CELLS))


def level_count(bounds, eye, cell, cells, footprint):
    """Levels enough for the coarsest to hold the scene box around ``eye`` and for a cone footprint of ``footprint`` (the finest-to-coarsest ratio a trace reads)."""
    low, high = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    eye = np.asarray(eye, float)
    farthest = float(np.max(np.maximum(np.abs(high - eye), np.abs(eye - low))))
    cover = 1 + max(0, math.ceil(math.log2(max(farthest / (0.5 * (cells - 2) * cell), 1.0))))  # half a level's side, less a cell's slack for the snap
    foot = 2 + max(0, math.ceil(math.log2(max(footprint / cell, 1.0))))  # the level of the widest footprint and the one above it
    return min(max(cover, foot), MAX_LEVELS)


def level_origin(eye, size, cells):
    """The origin of a level of ``cells`` cells of ``size`` around ``eye``: snapped to a multiple of twice the cell."""
    return np.floor(np.asarray(eye, float) / (2.0 * size)) * (2.0 * size) - 0.5 * cells * size




def _signed_distance(points, vertices, faces):
    """Signed distances of ``points`` (M, 3): libigl's exact distance, the fast winding number's sign (negative inside), float64."""
    import igl

    if not len(points):
        return np.zeros(0)
    distance, *_ = igl.signed_distance(points, vertices, faces, sign_type=igl.SIGNED_DISTANCE_TYPE_UNSIGNED)
    inside = igl.fast_winding_number(vertices, faces, points) > 0.5
    return np.where(inside, -distance, distance)


_SUB = np.array([[i, j, k] for k in (-0.25, 0.25) for j in (-0.25, 0.25) for i in (-0.25, 0.25)])
#: A brick whose centre is this many cells from every surface is uniform, its border included: its farthest padded cell centre is (PADDED - 1) / 2 * sqrt(3) cells off, and a cell is partial only within UNIFORM_DISTANCE of a surface.
BRICK_REACH = (PADDED - 1) / 2.0 * math.sqrt(3.0) + UNIFORM_DISTANCE


def cell_opacity(vertices, faces, centres, size, level):
    """Opacity of cells of ``size`` at ``centres`` (M, 3): at level 0 the ramp of the centre's signed distance, above it the mean of the ramps of its eight children (the module docstring)."""
    sdf = _signed_distance(centres, vertices, faces)
    if level == 0:
        return np.clip(0.5 - sdf / size, 0.0, 1.0)
    values = (sdf <= 0.0).astype(float)
    near = np.abs(sdf) < UNIFORM_DISTANCE * size
    if near.any():
        subs = (centres[near][:, None, :] + _SUB[None] * size).reshape(-1, 3)
        sub_sdf = _signed_distance(subs, vertices, faces).reshape(-1, 8)
        values[near] = np.clip(0.5 - sub_sdf / (0.5 * size), 0.0, 1.0).mean(axis=1)
    return values


def level_bricks(vertices, faces, bounds, origin, size, cells, level):
    """(kinds, bricks) of one level: (per, per, per) float32 (z, y, x) EMPTY / SOLID / -3 (stored), and {(bz, by, bx): (PADDED,)^3 float32 values (z, y, x) with their border} of the stored ones."""
    per = cells // BRICK
    low, high = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    bz, by, bx = np.indices((per,) * 3).reshape(3, -1)
    corner = np.stack([bx, by, bz], axis=1) * BRICK
    centres = origin + (corner + 0.5 * BRICK) * size
    gap = np.linalg.norm(np.maximum(np.maximum(low - centres, centres - high), 0.0), axis=1)
    kinds = np.full(per**3, EMPTY, np.float32)
    near_box = np.nonzero(gap < BRICK_REACH * size)[0]  # farther from the scene's box than the brick's reach: empty
    sdf = _signed_distance(centres[near_box], vertices, faces)
    kinds[near_box[sdf < 0.0]] = SOLID
    candidates = near_box[np.abs(sdf) < BRICK_REACH * size]
    bricks = {}
    if len(candidates):
        z, y, x = np.indices((PADDED,) * 3).reshape(3, -1) - 1  # the padded cells, z y x order (x fastest)
        offsets = np.stack([x, y, z], axis=1)
        points = origin + (corner[candidates][:, None, :] + offsets[None] + 0.5) * size
        values = cell_opacity(vertices, faces, points.reshape(-1, 3), size, level).reshape(len(candidates), PADDED, PADDED, PADDED).astype(np.float32)
        for i, values_i in zip(candidates, values):
            if np.all(values_i == 0.0):
                kinds[i] = EMPTY
            elif np.all(values_i == 1.0):
                kinds[i] = SOLID
            else:
                kinds[i] = -3.0
                bricks[(int(bz[i]), int(by[i]), int(bx[i]))] = values_i
    return kinds.reshape((per,) * 3), bricks


@dataclass
class ClipmapLevels:
    """The CPU side of a built clipmap: per level its origin and cell size; the brick indirection and pool (float32)."""

    cell: float
    cells: int
    origins: np.ndarray  # (L, 3) float64
    index: np.ndarray  # (L * cells / BRICK, cells / BRICK, cells / BRICK) float32 (z, y, x): pool brick, EMPTY or SOLID
    pool: np.ndarray  # (pz * PADDED, py * PADDED, px * PADDED) float32 (z, y, x)
    pool_bricks: tuple  # (px, py, pz)

    @property
    def levels(self):
        return len(self.origins)

    def size(self, level):
        return self.cell * 2.0**level

    def brick_counts(self):
        """(L,) stored bricks per level."""
        per = self.cells // BRICK
        return (self.index.reshape(self.levels, per, per, per) >= 0).sum(axis=(1, 2, 3))

    def dense_level(self, level):
        """(cells, cells, cells) float32 opacity of ``level`` read back from the bricks: what the dense level held."""
        per = self.cells // BRICK
        out = np.empty((self.cells,) * 3, np.float32)
        px, py, _ = self.pool_bricks
        for bz in range(per):
            for by in range(per):
                for bx in range(per):
                    k = self.index[level * per + bz, by, bx]
                    sl = (slice(bz * BRICK, (bz + 1) * BRICK), slice(by * BRICK, (by + 1) * BRICK), slice(bx * BRICK, (bx + 1) * BRICK))
                    if k < 0:
                        out[sl] = 1.0 if k == SOLID else 0.0
                    else:
                        k = int(k)
                        x0, y0, z0 = (k % px) * PADDED + 1, ((k // px) % py) * PADDED + 1, (k // (px * py)) * PADDED + 1
                        out[sl] = self.pool[z0 : z0 + BRICK, y0 : y0 + BRICK, x0 : x0 + BRICK]
        return out


def pack_bricks(levels, cells):
    """(index, pool, pool_bricks) of the levels' (kinds, bricks): every stored brick (with its border) in one pool."""
    per = cells // BRICK
    index = np.concatenate([kinds for kinds, _ in levels]).astype(np.float32)
    stored = []
    for l, (_, bricks) in enumerate(levels):
        for (bz, by, bx), values in sorted(bricks.items()):
            index[l * per + bz, by, bx] = len(stored)
            stored.append(values)
    count = max(len(stored), 1)
    px = py = max(1, math.ceil(count ** (1.0 / 3.0)))
    pz = (count + px * py - 1) // (px * py)
    pool = np.zeros((pz * PADDED, py * PADDED, px * PADDED), np.float32)
    for k, brick in enumerate(stored):
        x0, y0, z0 = (k % px) * PADDED, ((k // px) % py) * PADDED, (k // (px * py)) * PADDED
        pool[z0 : z0 + PADDED, y0 : y0 + PADDED, x0 : x0 + PADDED] = brick
    return index, pool, (px, py, pz)


def build_clipmap(vertices, faces, bounds, eye, cell, cells, levels):
    """The :class:`ClipmapLevels` of a scene's triangles around ``eye``: finest cell ``cell``, ``cells`` per level side, ``levels`` levels."""
    if cells % BRICK or cells < 2 * BRICK:
        raise ValueError(f"clip cells must be a multiple of {BRICK}, at least {2 * BRICK}, got {cells}")
    vertices, faces = np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    built, origins = [], []
    for l in range(levels):
        size = cell * 2.0**l
        origin = level_origin(eye, size, cells)
        built.append(level_bricks(vertices, faces, bounds, origin, size, cells, l))
        origins.append(origin)
    index, pool, bricks = pack_bricks(built, cells)
    return ClipmapLevels(float(cell), cells, np.array(origins), index, pool, bricks)


def texture_bytes(texture):
    """Bytes of a moderngl texture as allocated (width x height x depth x components x 4: R32F)."""
    width, height, depth = texture.size
    return width * height * depth * texture.components * 4


@dataclass
class Clipmap:
    """The GPU side: the levels and their two textures."""

    levels: ClipmapLevels
    index: object  # R32F 3D texture, nearest
    pool: object  # R32F 3D texture, trilinear


def clipmap_resource(cell, cells, eye):
    """The clipmap of finest cell ``cell``, ``cells`` per level side, around ``eye``: ``clipmap.c<cell>.n<cells>.e<eye hash>.grid``."""
    code = f"{cell:.6g}".replace(".", "p").replace("-", "m")
    eye_code = format(zlib.crc32(np.asarray(eye, np.float64).tobytes()), "08x")
    return names.resource(f"clipmap.c{code}.n{cells}.e{eye_code}", "grid")


class ClipmapPass(Pass):
    """Build the scene's sparse voxel clipmap around the camera, once (setup: timed, reported apart, reused)."""

    accounting = Accounting.SCENE_SETUP
    shared = True

    def __init__(self, cell, cells, levels, bounds, eye, derived=()):
        self.cell, self.cells, self.levels, self.eye = cell, cells, levels, np.asarray(eye, float)
        self.name = clipmap_resource(cell, cells, eye)
        self.result = names.parse(self.name).subject
        self.description = f"sparse voxel opacity clipmap around the camera: {levels} levels of {cells}^3 cells, finest {cell:.3g}, bricks of {BRICK}^3 near surfaces (libigl)"
        self.outputs = (self.name,)
        self.derived = tuple(derived) + (f"{levels} levels: the coarsest ({cell * 2 ** (levels - 1) * cells:.3g} across) holds the scene box around the eye and the widest cone footprint",)

    def execute(self, frame, inputs):
        ctx, scene = frame.gl, frame.scene
        built = build_clipmap(*scene.triangles(), scene.bounds(), self.eye, self.cell, self.cells, self.levels)
        index, pool = upload(ctx, built)
        return {self.name: Clipmap(built, index, pool), METRICS: clipmap_metrics(built, index, pool, scene.bounds())}


def upload(ctx, built):
    """(indirection, pool): the :class:`ClipmapLevels` as R32F 3D textures, the indirection nearest, the pool trilinear."""
    per = built.cells // BRICK
    index = ctx.texture3d((per, per, per * built.levels), 1, built.index.tobytes(), dtype="f4")
    index.filter = (ctx.NEAREST, ctx.NEAREST)
    index.repeat_x = index.repeat_y = index.repeat_z = False
    pz, py, px = built.pool.shape
    pool = ctx.texture3d((px, py, pz), 1, built.pool.tobytes(), dtype="f4")
    pool.filter = (ctx.LINEAR, ctx.LINEAR)
    pool.repeat_x = pool.repeat_y = pool.repeat_z = False
    return index, pool


def clipmap_metrics(built, index, pool, bounds):
    """The clipmap's metrics: memory as built, stored against dense cells (all levels, the finest), and a dense pyramid's bytes at the same finest cell."""
    from .scene_volume import SceneGrid, volume_bytes

    counts = built.brick_counts()
    span = float(np.subtract(bounds[1], bounds[0]).max())
    dims = SceneGrid.over(bounds, max(1, round(span / built.cell))).dims
    return {
        "cell_size": built.cell,
        "clip_levels": built.levels,
        "clip_cells": built.cells,
        "memory_bytes": texture_bytes(index) + texture_bytes(pool),
        "stored_cells": int(counts.sum()) * BRICK**3,
        "dense_cells": built.levels * built.cells**3,
        "finest_stored_cells": int(counts[0]) * BRICK**3,
        "finest_dense_cells": built.cells**3,
        "bricks_per_level": [int(c) for c in counts],
        "dense_pyramid_bytes": int(4 * np.prod(dims) * 8 / 7),
    }


def clipmap_uniforms(clipmap):
    """The uniforms of shaders/clipmap.glsl (its textures bound by the caller)."""
    built = clipmap.levels
    origins = np.zeros((MAX_LEVELS, 3), np.float32)
    origins[: built.levels] = built.origins
    return {"clip_origins": origins.tobytes(), "clip_cell": float(built.cell), "pool_bricks": tuple(int(v) for v in built.pool_bricks)}
