"""Voxel cone-traced AO (Crassin, Neyret, Sainz, Green, Eisemann, "Interactive indirect illumination using voxel cone tracing", PG 2011).

``cones`` cones over the hemisphere, each of half angle ``aperture`` degrees,
march through the scene's voxel opacity pyramid (:mod:`.scene_volume`) to
the AO radius (shaders/voxel_ao.glsl). The cone axes are a fixed
cosine-distributed set (a golden-angle spiral over the projected disk), so
the mean of their opacities estimates the cosine-weighted AO within the
radius: the definition it declares.
"""

import math
from dataclasses import dataclass

import numpy as np

from ...core.results import Definition
from ..screen_space_ao.family import AOOptions, AOTechnique
from ..technique import option, register
from .distance_field import DEFAULT_GRID, VolumeAOPass
from .scene_volume import SceneVolumePass

MAX_CONES = 32


@dataclass(frozen=True)
class VoxelAOOptions(AOOptions):
    blur: bool = option(True, "depth-aware box blur over the 4x4 noise tile (the cones turn per pixel)")
    grid: int = option(DEFAULT_GRID, "voxels along the scene's longest side")
    cones: int = option(6, f"cones over the hemisphere (1 to {MAX_CONES})")
    aperture: float = option(30.0, "each cone's half angle, degrees")

    def __post_init__(self):
        super().__post_init__()
        if not 4 <= self.grid <= 512 or not 1 <= self.cones <= MAX_CONES or not 1.0 <= self.aperture <= 60.0:
            raise ValueError(f"grid must be 4 to 512, cones 1 to {MAX_CONES}, aperture 1 to 60 degrees")


def cone_directions(count):
    """``count`` unit axes in tangent space (z = normal), cosine-distributed: a golden-angle spiral on the disk, lifted."""
    k = np.arange(count) + 0.5
    r = np.sqrt(k / count)
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1.0 - r * r)], axis=1).astype(np.float32)


@register
class VoxelAOTechnique(AOTechnique):
    name = "voxel_ao"
    description = "voxel cone-traced AO: cones through the scene's voxel opacity pyramid"
    order = 37
    Options = VoxelAOOptions

    def definition(self):
        return Definition("cosine", "none", self.options.radius)

    def passes(self, scene, settings):
        return [SceneVolumePass(self.options.grid, scene.bounds())] + super().passes(scene, settings)

    def render_pass(self, settings):
        uniforms = {"cone_directions": cone_directions(self.options.cones).tobytes(), "aperture": math.tan(math.radians(self.options.aperture))}
        return VolumeAOPass(self, settings.seed, "voxel_ao", {"CONES": self.options.cones}, uniforms)
