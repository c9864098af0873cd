"""The uniform shadow map: one map, its frustum fitted to the receivers the camera sees.

Orthographic for a directional light, perspective (the cone) for a spot
light. Options: those of the family, :class:`.family.ShadowMapOptions`.
"""

import numpy as np

from ...raster.light_space import fit_light
from .family import ShadowMapFamily
from ..technique import register


@register
class ShadowMapTechnique(ShadowMapFamily):
    name = "shadow_map"
    description = "uniform shadow map (constant, slope-scaled and normal-offset bias; optional PCF)"
    order = 0
    light_kinds = ("directional", "spot")

    def fit(self, frame, light, positions, coverage, depth):
        frustum = fit_light(light, positions[coverage], frame.scene.bounds(), self.options.size)
        return [frustum], [np.inf]
