"""GTAO: ground-truth ambient occlusion (J. Jimenez, X. Wu, A. Pesce, A. Jarabo,
"Practical real-time strategies for accurate indirect occlusion", SIGGRAPH
2016 course).

For ``slices`` planes through the eye and each pixel (rotated per pixel),
``steps`` depth-buffer samples per side find the two horizons within r; the
cosine-weighted visibility between them, about the normal projected into the
slice, is integrated in closed form, and AO is the mean over slices
(shaders/gtao.glsl). Its definition: the cosine-weighted AO within r, no
falloff.

With ``layers`` > 1, as multi-layer HBAO (L. Bavoil, M. Sainz, "Multi-layer
dual-resolution screen-space ambient occlusion", SIGGRAPH 2009 Talks):
every surface depth-peeled behind the G-buffer's at a sample's pixel
(:mod:`.family`, :mod:`hybrid.raster.depth_peeling`) is a sample point too,
and each horizon is the highest over the layers within r. Along one pixel's
ray a deeper point never lies above a nearer one in the slice (its angle
from the view vector grows with depth), so a peeled surface counts only
where the surfaces in front of it lie beyond r.

Options: docs/techniques.md (generated from the options dataclass), or ``hybrid analyze --help``.
"""

from dataclasses import dataclass

from ...core.results import Definition
from ..technique import option, register
from .family import AOTechnique, MultiLayerAOOptions, ScreenSpaceAOPass

SHADER = "gtao"


@dataclass(frozen=True)
class GTAOOptions(MultiLayerAOOptions):
    slices: int = option(4, "GTAO slices per pixel (two horizons each)")
    steps: int = option(6, "HBAO/GTAO depth samples per direction")

    def __post_init__(self):
        super().__post_init__()
        if self.slices < 1 or self.steps < 1:
            raise ValueError("slices and steps must be at least 1")


@register
class GTAOTechnique(AOTechnique):
    name = "gtao"
    description = "ground-truth AO: cosine-weighted horizon integral over view-aligned slices"
    order = 22
    Options = GTAOOptions

    def definition(self):
        return Definition("cosine", "none", self.options.radius)

    def render_pass(self, settings):
        return GTAOPass(self, settings.seed)


class GTAOPass(ScreenSpaceAOPass):
    shader = SHADER

    def defines(self):
        return {"SLICES": self.config.slices, "STEPS": self.config.steps}
