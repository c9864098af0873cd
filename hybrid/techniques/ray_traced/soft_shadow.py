"""Ray-traced soft shadows at a budget: the raster G-buffer plus N shadow rays per pixel toward the area light.

The seed's hybrid rendering: primary visibility from the rasteriser, shadows
from rays. Each receiver traces ``rays`` rays to points of the light (the
truth's own sampler, :func:`reference.area_light_visibility`, with its own
seed stream, so its error is the estimator's alone), optionally followed by
a 3x3 cross-bilateral filter (``filter = true``): a neighbour is averaged in
with weight 1 where its normal is within 25 degrees and its depth within 2%
of the pixel's, else 0. Its device is named in metrics.json: Embree on this
machine's CPU, with the scene's thread count, so its cost sits on the same
Pareto charts as the raster techniques' with that said.
"""

import os
from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.graph import METRICS, Accounting, Pass
from ...core.results import SOFT_SHADOWS, SoftShadow
from ..hard_shadow import HardShadowTechnique
from ..technique import option, register

STREAM = 0x5EED  # the technique's seed stream, apart from the truth's
MAX_RAYS = 1 << 16  # a budget past this is no real-time technique, and its point set alone would fill memory
FILTER_NORMAL_COS = np.cos(np.radians(25.0))
FILTER_DEPTH_FRACTION = 0.02


@dataclass(frozen=True)
class RayTracedSoftOptions:
    rays: int = option(16, "shadow rays per pixel toward the light (a Sobol' net where a power of two)")
    filter: bool = option(False, "3x3 cross-bilateral filter of the result (normals within 25 deg, depth within 2%)")

    def __post_init__(self):
        if not 1 <= self.rays <= MAX_RAYS:
            raise ValueError(f"rays must be from 1 to {MAX_RAYS} (the truth itself traces at most max_samples, 2048 by default), got {self.rays}")


@register
class RayTracedSoftTechnique(HardShadowTechnique):
    name = "rt_soft"
    description = "ray-traced soft shadows at a budget: G-buffer plus N Embree shadow rays per pixel"
    order = 32
    effect = SOFT_SHADOWS
    light_kinds = ("area",)
    Options = RayTracedSoftOptions

    def light_passes(self, light):
        return [RayTracedSoftPass(self, light)]

    def results(self, scene):
        return [SoftShadow(self.name, light.name) for light in self.lights(scene)]


class RayTracedSoftPass(Pass):
    accounting = Accounting.RENDER

    def __init__(self, technique, light):
        self.light, self.config = light, technique.options
        self.name = names.resource(technique.name, "trace", light.name)
        self.result = names.result_key(technique.name, light.name)
        self.description = f"{self.config.rays} Embree shadow rays per pixel to '{light.name}'" + (", filtered" if self.config.filter else "")
        self.inputs = (names.POSITION, names.NORMAL, names.DEPTH, names.receivers(light.name))
        self.outputs = (names.resource(technique.name, "visibility", light.name),)

    def options(self):
        return {"device": f"Embree on the CPU ({os.cpu_count()} threads)"}

    def execute(self, frame, inputs):
        from reference import AreaLightGeometry, area_light_visibility  # Embree: loaded when rays are traced, not when techniques are listed

        positions, normals, depth, mask = (inputs[name] for name in self.inputs)
        estimate = area_light_visibility(
            frame.trace_scene, positions[mask], normals[mask], AreaLightGeometry(**self.light.geometry), samples=self.config.rays, seed=[frame.seed, STREAM], replicates=1
        )
        visibility = np.zeros(mask.shape, dtype=np.float32)
        visibility[mask] = estimate.visibility
        if self.config.filter:
            visibility = cross_bilateral(visibility, normals, depth, mask)
        return {self.outputs[0]: visibility, METRICS: {"rays": int(estimate.rays)}}


def cross_bilateral(values, normals, depth, mask):
    """3x3 average over neighbours on the same surface (normal and depth close), receivers only."""
    total = np.zeros(values.shape, dtype=np.float64)
    weight = np.zeros(values.shape, dtype=np.float64)
    height, width = values.shape
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            ys = slice(max(dy, 0), height + min(dy, 0))
            xs = slice(max(dx, 0), width + min(dx, 0))
            yt = slice(max(-dy, 0), height + min(-dy, 0))
            xt = slice(max(-dx, 0), width + min(-dx, 0))
            same = mask[yt, xt] & mask[ys, xs]
            same &= np.einsum("ijk,ijk->ij", normals[yt, xt], normals[ys, xs]) >= FILTER_NORMAL_COS
            with np.errstate(invalid="ignore"):
                same &= np.abs(depth[ys, xs] - depth[yt, xt]) <= FILTER_DEPTH_FRACTION * depth[yt, xt]
            total[yt, xt] += np.where(same, values[ys, xs], 0.0)
            weight[yt, xt] += same
    return np.where(mask, total / np.maximum(weight, 1.0), 0.0).astype(np.float32)
