"""HBAO: horizon-based ambient occlusion (L. Bavoil, M. Sainz, R. Dimitrov,
"Image-space horizon-based ambient occlusion", SIGGRAPH 2008 talks).

For ``directions`` screen directions around each pixel (rotated per pixel),
``steps`` depth-buffer samples (jittered per pixel) find the horizon above the
surface's tangent; each rise of the horizon from angle h to h' adds
W(d) (sin h' - sin h), W(d) = 1 - d^2/r^2 for the sample at distance d, and AO
is one minus the mean over directions (shaders/hbao.glsl). Without W this is
the solid-angle fraction of the hemisphere under the horizon; with it, the
uniform-weighted AO with the quadratic falloff: HBAO's definition.

With ``layers`` > 1, multi-layer HBAO (L. Bavoil, M. Sainz, "Multi-layer
dual-resolution screen-space ambient occlusion", SIGGRAPH 2009 Talks): at
each step every surface depth-peeled behind the G-buffer's at the sample's
pixel (:mod:`.family`, :mod:`hybrid.raster.depth_peeling`) is a sample
point too, the G-buffer's first and the peeled ones front to back, each
raising the horizon where it lies within r and above it, attenuated by its
own distance: the horizon is the highest over the layers. A surface behind
one more than r away (a post in front of a crease) now counts.

Options: docs/techniques.md (generated from the options dataclass), or ``hybrid analyze --help``.
"""

from dataclasses import dataclass

from ...core.results import Definition
from ..technique import option, register
from .family import AOTechnique, MultiLayerAOOptions, ScreenSpaceAOPass

SHADER = "hbao"


@dataclass(frozen=True)
class HBAOOptions(MultiLayerAOOptions):
    directions: int = option(8, "HBAO screen directions per pixel")
    steps: int = option(6, "HBAO/GTAO depth samples per direction")
    angle_bias: float = option(0.05, "HBAO: radians added to the tangent angle (hides tessellation)")

    def __post_init__(self):
        super().__post_init__()
        if self.directions < 1 or self.steps < 1:
            raise ValueError("directions and steps must be at least 1")


@register
class HBAOTechnique(AOTechnique):
    name = "hbao"
    description = "horizon-based AO: horizons along screen directions, attenuated with distance"
    order = 21
    Options = HBAOOptions

    def definition(self):
        return Definition("uniform", "quadratic", self.options.radius)

    def render_pass(self, settings):
        return HBAOPass(self, settings.seed)


class HBAOPass(ScreenSpaceAOPass):
    shader = SHADER

    def defines(self):
        return {"DIRECTIONS": self.config.directions, "STEPS": self.config.steps, "ANGLE_BIAS": float(self.config.angle_bias)}
