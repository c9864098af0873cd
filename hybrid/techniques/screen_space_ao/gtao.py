"""GTAO: ground-truth ambient occlusion (J. Jimenez, X. Wu, A. Pesce, A. Jarabo,
"Practical real-time strategies for accurate indirect occlusion", SIGGRAPH
2016 course).

For ``slices`` planes through the eye and each pixel (rotated per pixel),
``steps`` depth-buffer samples per side find the two horizons within r; the
cosine-weighted visibility between them, about the normal projected into the
slice, is integrated in closed form, and AO is the mean over slices
(shaders/gtao.glsl). Its definition: the cosine-weighted AO within r, no
falloff.

Options: docs/techniques.md (generated from the options dataclass), or ``hybrid analyze --help``.
"""

from dataclasses import dataclass

from ...core.results import Definition
from ..technique import option, register
from .family import AOOptions, AOTechnique, ScreenSpaceAOPass

SHADER = "gtao"


@dataclass(frozen=True)
class GTAOOptions(AOOptions):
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
