"""The soft-shadow members of the shadow-map family: one perspective map from the area light's centre.

Each writes the light's visible fraction as it estimates it (result kind
:class:`hybrid.core.results.SoftShadow`), compared with the area light's
ray-traced truth; the map is fitted by :func:`hybrid.raster.light_space.fit_area`.
"""

from dataclasses import dataclass

import numpy as np

from ...raster.light_space import fit_area
from ...core.results import SOFT_SHADOWS, SoftShadow
from ..shadow_maps.family import ShadowMapFamily, ShadowMapOptions
from ..technique import option, register


class MapFromCentre(ShadowMapFamily):
    """Base: the family's atlas and lookup with a map fitted from the light's centre; results are soft."""

    effect = SOFT_SHADOWS
    light_kinds = ("area",)
    texels = False

    def fit(self, frame, light, positions, coverage, depth):
        return [fit_area(light, positions[coverage], frame.scene.bounds(), self.options.size)], [np.inf]

    def results(self, scene):
        return [SoftShadow(self.name, light.name) for light in self.lights(scene)]


@dataclass(frozen=True)
class PCFSoftOptions(ShadowMapOptions):
    size: int = option(1024, "texels per side of the map from the light's centre")
    filter: str = option("pcf", "none | pcf (NxN box) | bilinear | poisson: the fixed blur standing in for a penumbra")
    filter_width: int = option(5, "the blur's width in texels (fixed: it does not follow the blocker's distance)")


@register
class PCFSoftTechnique(MapFromCentre):
    name = "pcf_soft"
    description = "PCF as penumbra: a shadow map from the area light's centre, blurred by a fixed kernel"
    order = 30
    Options = PCFSoftOptions


@dataclass(frozen=True)
class PCSSOptions(ShadowMapOptions):
    size: int = option(1024, "texels per side of the map from the light's centre")
    filter: str = option("pcss", "pcss: blocker search, penumbra by similar triangles, variable PCF")
    samples: int = option(32, "PCSS filter taps (and blocker-search taps up to 16)")

    def __post_init__(self):
        super().__post_init__()
        if self.filter != "pcss":
            raise ValueError("pcss takes filter = pcss only (for the fixed blur see pcf_soft)")


@register
class PCSSTechnique(MapFromCentre):
    """Percentage-closer soft shadows (R. Fernando, "Percentage-closer soft shadows", SIGGRAPH 2005 sketch)."""

    name = "pcss"
    description = "percentage-closer soft shadows: blocker search, penumbra by similar triangles, variable PCF"
    order = 31
    Options = PCSSOptions
