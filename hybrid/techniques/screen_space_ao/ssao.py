"""SSAO: a kernel of points around each surface point, tested against the depth buffer.

Two kernel shapes (option ``kernel_shape``):

- ``sphere``: the classic of Crytek (M. Mittring, "Finding next gen:
  CryEngine 2", SIGGRAPH 2007 course): points in a sphere around P, no normal
  needed; half of them lie under a plane, so AO = min(1, 2 x the unoccluded
  fraction);
- ``hemisphere``: the normal-oriented hemisphere with a range check
  (L. Bavoil, M. Sainz, "Screen space ambient occlusion", NVIDIA 2008):
  AO = the unoccluded fraction, an occluder counting only within r in depth.

The kernel has ``samples`` points: directions uniform over the hemisphere (or
sphere) and distances s with P(s > t) = w(t) for the ``falloff`` w, from a
scrambled Sobol' set seeded by the analysis seed; each pixel rotates it about
its normal by its noise texel (shaders/ssao.glsl). So, up to the screen-space
approximations, it estimates the uniform-weighted AO with that falloff: its
definition, the one it is compared with.

With ``layers`` > 1, multi-layer SSAO (L. Bavoil, M. Sainz, "Multi-layer
dual-resolution screen-space ambient occlusion", SIGGRAPH 2009 Talks): the
depth-peeled solids behind the G-buffer's surface (:mod:`.family`,
:mod:`hybrid.raster.depth_peeling`) decide a kernel point's test too. The
rule, per point q at the pixel it projects to, solid after solid along that
pixel's ray (each from a front to a back, the last one's back not peeled):

- q in front of the solid's front: open (every later solid lies behind);
- q behind the front, and the front within r in depth of the shaded point
  (the range check): occluded, as with one layer;
- q behind the front, the front beyond the range check, and q before the
  solid's back: occluded (inside a solid: hidden from any point outside);
- q behind the solid's back: the next solid decides; with none peeled
  behind, open; behind the last front, one layer's rule.

So occlusion is the union over the layers, and a layer only adds where one
layer's range check dropped an occluder: a post more than r in front hides
the crease behind it, whose floor and wall occlude the crease beside the
post. The space between a solid's back and the next front is taken as open
only where the solid's front fails the range check: taking it open behind
every solid (the front-to-back interval alone) was worse on corner-room
(128x96: rmse_occluded 0.149 -> 0.200 at 2 layers, against 0.149 -> 0.140
for this rule), since a point behind a near solid is mostly hidden from the
shaded point by that solid. Without the range check one layer already takes
everything behind the first surface as occluded: ``layers`` > 1 is refused
there.

Options: docs/techniques.md (generated from the options dataclass), or ``hybrid analyze --help``.
"""

import math
from dataclasses import dataclass

import numpy as np

from ...core.results import Definition
from ..technique import option, register
from .family import AOTechnique, MultiLayerAOOptions, ScreenSpaceAOPass

SHADER = "ssao"
KERNELS = ("hemisphere", "sphere")
FALLOFFS = ("quadratic", "linear")
MAX_SAMPLES = 64
# Seed stream of the kernel, apart from the noise tile's.
KERNEL_STREAM = 0x55A0


@dataclass(frozen=True)
class SSAOOptions(MultiLayerAOOptions):
    samples: int = option(16, f"SSAO kernel points per pixel (1 to {MAX_SAMPLES})")
    kernel_shape: str = option("hemisphere", "SSAO kernel: hemisphere (normal-oriented) | sphere (Crytek, no normals)")
    falloff: str = option("quadratic", "SSAO kernel distances: quadratic (w = 1 - (t/r)^2) | linear (w = 1 - t/r)")
    range_check: bool = option(True, "SSAO: ignore occluders more than r away in depth")

    def __post_init__(self):
        super().__post_init__()
        if self.kernel_shape not in KERNELS or self.falloff not in FALLOFFS:
            raise ValueError(f"kernel_shape must be one of {', '.join(KERNELS)} and falloff one of {', '.join(FALLOFFS)}")
        if not 1 <= self.samples <= MAX_SAMPLES:
            raise ValueError(f"samples must be 1 to {MAX_SAMPLES}, got {self.samples}")
        if self.layers > 1 and not self.range_check:
            raise ValueError(f"layers above 1 change nothing without the range check (one layer then hides everything behind the first surface), got layers {self.layers} with range_check false")


@register
class SSAOTechnique(AOTechnique):
    name = "ssao"
    description = "screen-space AO: a rotated kernel of points tested against the depth buffer"
    order = 20
    Options = SSAOOptions

    def definition(self):
        return Definition("uniform", self.options.falloff, self.options.radius)

    def render_pass(self, settings):
        return SSAOPass(self, settings.seed)


class SSAOPass(ScreenSpaceAOPass):
    shader = SHADER

    def defines(self):
        return {
            "KERNEL_SIZE": self.config.samples,
            "SPHERE": self.config.kernel_shape == "sphere",
            "RANGE_CHECK": self.config.range_check,
        }

    def uniforms(self, frame, inputs):
        return {"kernel": kernel(self.config, self.seed).tobytes()}


def kernel(options, seed):
    """(samples, 3) float32 kernel points in tangent space (z = normal), within the unit sphere.

    Directions uniform over the hemisphere (z = u1) or the sphere (z = 2 u1 - 1);
    distances s = sqrt(u3) (quadratic falloff) or u3 (linear), so that a
    point beyond an occluder at distance t has probability w(t).
    """
    from scipy.stats import qmc  # heavy: imported when a kernel is made, not when techniques are listed

    m = math.ceil(math.log2(options.samples))
    rng = np.random.default_rng([seed, KERNEL_STREAM])
    u = qmc.Sobol(3, scramble=True, **_rng_keyword(rng)).random_base2(m)[: options.samples]
    z = u[:, 0] if options.kernel_shape == "hemisphere" else 2.0 * u[:, 0] - 1.0
    rho = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = 2.0 * np.pi * u[:, 1]
    distance = np.sqrt(u[:, 2]) if options.falloff == "quadratic" else u[:, 2]
    points = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1) * distance[:, None]
    return points.astype(np.float32)


def _rng_keyword(rng):
    """scipy >= 1.15 takes ``rng``; older versions ``seed``."""
    import inspect

    from scipy.stats import qmc

    return {"rng": rng} if "rng" in inspect.signature(qmc.Sobol).parameters else {"seed": rng}
