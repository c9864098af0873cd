"""The uniform shadow map: one map, its frustum fitted to the receivers the camera sees.

Orthographic for a directional light, perspective (the cone) for a spot
light. With ``stabilize`` a directional light's map covers the bounding
sphere of the whole camera frustum, moved in whole texels
(:func:`~hybrid.raster.light_space.fit_directional_stable`, as PSSM's
stable cascades): it no longer shimmers as the camera moves, for texels as
large as the frustum is deep (a spot's map is fixed to its cone already).
Options: those of the family, :class:`.family.ShadowMapOptions`, and
``stabilize``.
"""

from dataclasses import dataclass

import numpy as np

from ...raster.light_space import fit_directional_stable, fit_light, frustum_slice_corners
from ..technique import option, register
from .family import ShadowMapFamily, ShadowMapOptions


@dataclass(frozen=True)
class UniformMapOptions(ShadowMapOptions):
    stabilize: bool = option(False, "directional: no shimmer as the camera moves; the map covers the camera frustum's bounding sphere, moved in whole texels")


@register
class ShadowMapTechnique(ShadowMapFamily):
    name = "shadow_map"
    description = "uniform shadow map (constant, slope-scaled and normal-offset bias; optional PCF)"
    order = 0
    light_kinds = ("directional", "spot")
    Options = UniformMapOptions

    def fit(self, frame, light, positions, coverage, depth):
        camera, options = frame.scene.camera, self.options
        if options.stabilize and light.kind == "directional":
            corners = frustum_slice_corners(camera, camera.near, camera.far)
            return [fit_directional_stable(light.direction, corners, frame.scene.bounds(), options.size)], [np.inf]
        return [fit_light(light, positions[coverage], frame.scene.bounds(), options.size)], [np.inf]

    def fitted_to(self, light):
        if self.options.stabilize and light.kind == "directional":
            return "a square of the camera frustum's bounding sphere, moved in whole texels, its depths spanning the scene's box"
        return super().fitted_to(light)
