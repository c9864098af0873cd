"""Voxel cone-traced AO (Crassin, Neyret, Sainz, Green, Eisemann, "Interactive indirect illumination using voxel cone tracing", PG 2011).

``cones`` cones over the hemisphere, each of half angle ``aperture`` degrees,
march through the scene's voxel opacity pyramid (:mod:`.scene_volume`) to
the AO radius (shaders/voxel_ao.glsl). The cone axes are a fixed
cosine-distributed set (a golden-angle spiral over the projected disk), so
the mean of their opacities estimates the cosine-weighted AO within the
radius: the definition it declares.

``volume`` picks the opacity the cones read: ``dense``, the scene volume's
mip-mapped pyramid of ``grid`` cells along the scene's longest side
(:mod:`.scene_volume`), or ``clipmap``, the sparse voxel clipmap around the
camera (:mod:`.clipmap`: A. Panteleev, "Practical real-time voxel-based
global illumination for current GPUs", GTC 2014, its nested levels;
Crassin et al.'s bricks near surfaces) of finest cell ``cell`` (world
units; 0: the scene box's longest side over :data:`DEFAULT_CELLS_ACROSS`)
and ``clip_cells`` cells per level side (0: enough for the finest level to
hold the scene around the camera). The march is the same for both: from a
finest cell out, each sample lifted off the surface by a finest cell and
``lift`` footprints (its own surface must not occlude it), steps of half
the footprint; on the clipmap a sample's footprint is at least the cell of
the finest level that holds it. ``step_correction`` takes each sample's
opacity over the half footprint it stands for, ``1 - (1 - a)^(1/2)``
(Crassin et al.'s correction for the step length), so an occluder that two
overlapping steps sample counts once.

Measured on corner-room's occluded pixels at 240x180
(benchmarks/cone_tracing_resolution.py; gtao 0.101, the dense pyramid at
96 cells 0.143): the clipmap at 128 cells across gives 0.127 with ``lift``
1, 0.120 with 0.75, 0.117 with 0.5 and 0.134 with 0.25 (its own surface
occludes it); with 0.5 the error rises again at 256 cells (0.120), with 1
it keeps falling (0.122). Traced exactly (hybrid/truth/cone_truth.py), its
six 30-degree cones err 0.042 there: what loses to gtao is the lift (0.08
to 0.125 against the exact cones) and the march's accumulation, not the
cones. ``step_correction`` lowers pillars' error at 64 cells across (0.179
-> 0.129) and raises corner-room's (0.142 -> 0.168), so it stays off.
"""

import math
from dataclasses import dataclass

import numpy as np

from ...core.results import Definition
from ..screen_space_ao.family import EXTRA_UNIT, NOISE_SIZE, AOOptions, AOTechnique, noise_tile
from ..technique import check_one_of, option, register
from .clipmap import BRICK, MAX_CLIP_CELLS, ClipmapPass, clipmap_uniforms, default_cells, level_count
from .distance_field import DEFAULT_GRID, VolumeAOPass
from .scene_volume import SceneVolumePass

MAX_CONES = 32
#: The clipmap's default finest cell: the scene box's longest side over this many cells.
DEFAULT_CELLS_ACROSS = 128
VOLUMES = ("dense", "clipmap")


@dataclass(frozen=True)
class VoxelAOOptions(AOOptions):
    blur: bool = option(True, "depth-aware box blur over the 4x4 noise tile (the cones turn per pixel)")
    grid: int = option(DEFAULT_GRID, "voxels along the scene's longest side")
    cones: int = option(6, f"cones over the hemisphere (1 to {MAX_CONES})")
    aperture: float = option(30.0, "each cone's half angle, degrees")
    lift: float = option(1.0, "each sample lifted off the surface by a finest cell and this many footprints (its own surface must not occlude it)")
    step_correction: bool = option(False, "take each sample's opacity over the half footprint it stands for (1 - (1 - a)^(1/2)): an occluder two overlapping steps sample counts once")
    volume: str = option("dense", "the opacity the cones read: dense (the scene's mip-mapped pyramid of grid cells) | clipmap (sparse voxel clipmap around the camera, bricks near surfaces)")
    cell: float = option(0.0, f"the clipmap's finest cell, world units; 0: the scene box's longest side over {DEFAULT_CELLS_ACROSS}")
    clip_cells: int = option(0, f"the clipmap's cells per level side (a multiple of {BRICK}, {2 * BRICK} to {MAX_CLIP_CELLS}); 0: enough for the finest level to hold the scene around the camera, at most {MAX_CLIP_CELLS}")

    def __post_init__(self):
        super().__post_init__()
        if not 4 <= self.grid <= 512 or not 1 <= self.cones <= MAX_CONES or not 1.0 <= self.aperture <= 60.0:
            raise ValueError(f"grid must be 4 to 512, cones 1 to {MAX_CONES}, aperture 1 to 60 degrees")
        check_one_of("volume", self.volume, VOLUMES)
        if not 0.0 <= self.lift <= 4.0:
            raise ValueError(f"lift must lie in [0, 4] footprints, got {self.lift}")
        if not self.cell >= 0.0 or self.clip_cells % BRICK or not (self.clip_cells == 0 or 2 * BRICK <= self.clip_cells <= MAX_CLIP_CELLS):
            raise ValueError(f"cell must be >= 0 (0: from the scene) and clip_cells 0 (from the scene) or a multiple of {BRICK} from {2 * BRICK} to {MAX_CLIP_CELLS}")


def cone_directions(count):
    """``count`` unit axes in tangent space (z = normal), cosine-distributed: a golden-angle spiral on the disk, lifted."""
    k = np.arange(count) + 0.5
    r = np.sqrt(k / count)
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1.0 - r * r)], axis=1).astype(np.float32)


def pixel_turns(seed, height, width):
    """(H, W) float32: the turn (a fraction of a circle) of each pixel's cones, as the program reads it from the noise tile (GL window coordinates there; row 0 at the top here)."""
    tile = noise_tile(seed, "voxel_ao")
    rows = (height - 1 - np.arange(height)) % NOISE_SIZE
    return tile[rows[:, None], (np.arange(width) % NOISE_SIZE)[None, :], 0]


@register
class VoxelAOTechnique(AOTechnique):
    name = "voxel_ao"
    description = "voxel cone-traced AO: cones through the scene's voxel opacity pyramid"
    order = 37
    Options = VoxelAOOptions

    def definition(self):
        return Definition("cosine", "none", self.options.radius)

    def clipmap_settings(self, scene):
        """(finest cell, cells per level side, levels, the derived settings that say where the cell and the cells came from) of the clipmap on ``scene``."""
        options = self.options
        longest = float(np.subtract(scene.bounds()[1], scene.bounds()[0]).max())
        cell = options.cell or longest / DEFAULT_CELLS_ACROSS
        derived = () if options.cell else (f"finest clipmap cell {cell:.3g}: the scene box's longest side ({longest:.3g}) over {DEFAULT_CELLS_ACROSS}",)
        cells = options.clip_cells or default_cells(scene.bounds(), scene.camera.eye, cell)
        if not options.clip_cells:
            derived += (f"{cells} clipmap cells per level side: the finest level holds the scene box around the camera{'' if cells < MAX_CLIP_CELLS else f' (at most {MAX_CLIP_CELLS})'}",)
        footprint = 2.0 * options.radius * math.tan(math.radians(options.aperture)) * 2.0  # the widest footprint and the level interpolation above it
        return cell, cells, level_count(scene.bounds(), scene.camera.eye, cell, cells, footprint), derived

    def passes(self, scene, settings):
        if self.options.volume == "clipmap":
            cell, cells, levels, derived = self.clipmap_settings(scene)
            volume = ClipmapPass(cell, cells, levels, scene.bounds(), scene.camera.eye, derived)
            self._clipmap = (volume.name, cells, levels)
            return [volume] + super().passes(scene, settings)
        return [SceneVolumePass(self.options.grid, scene.bounds())] + super().passes(scene, settings)

    def render_pass(self, settings):
        uniforms = {"cone_directions": cone_directions(self.options.cones).tobytes(), "aperture": math.tan(math.radians(self.options.aperture)), "lift": float(self.options.lift)}
        if self.options.volume == "clipmap":
            name, cells, levels = self._clipmap
            return ClipmapAOPass(self, settings.seed, name, {"CONES": self.options.cones, "STEP_CORRECTION": int(self.options.step_correction), "CLIPMAP": 1, "CLIP_LEVELS": levels, "CLIP_CELLS": cells, "BRICK": BRICK}, uniforms)
        corrected = {"STEP_CORRECTION": 1} if self.options.step_correction else {}  # off: the program of before
        return VolumeAOPass(self, settings.seed, "voxel_ao", {"CONES": self.options.cones, **corrected}, uniforms)


class ClipmapAOPass(VolumeAOPass):
    """voxel_ao's program reading the sparse clipmap (shaders/clipmap.glsl) instead of the dense pyramid."""

    def __init__(self, technique, seed, clipmap, defines, uniforms):
        super().__init__(technique, seed, "voxel_ao", defines, uniforms)
        self.inputs = (*self.inputs[:-1], clipmap)

    def uniforms(self, frame, inputs):
        clipmap = inputs[self.inputs[-1]]
        clipmap.index.use(EXTRA_UNIT)
        clipmap.pool.use(EXTRA_UNIT + 1)
        return {"clip_index": EXTRA_UNIT, "clip_pool": EXTRA_UNIT + 1, **clipmap_uniforms(clipmap), **self._uniforms}
