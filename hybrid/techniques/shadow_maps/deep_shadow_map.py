"""Shadow maps through translucent casters: the opacity shadow map and the deep shadow map.

A translucent caster lets ``1 - opacity`` of the light through each of its
surfaces; what reaches a receiver is the product over the surfaces in front
of it, a step function of depth along each light ray: Lokovic and Veach's
*visibility function* (T. Lokovic and E. Veach, "Deep Shadow Maps",
SIGGRAPH 2000). Both techniques store that function per texel in layers,
found by depth peeling the translucent casters from the light (Everitt 2001,
``shaders/translucent_layers.glsl``, with the tolerance of
:mod:`hybrid.raster.depth_peeling`):

- layer ``k`` (of ``K``) holds the depth of the ``k``-th nearest translucent
  surface and its transmittance;
- the last layer holds the depth of its nearest surface and the product over
  *every* surface behind the one before: with fewer layers than surfaces,
  the surfaces beyond are merged into it, and a receiver between them is
  darkened by all of them. That is where the error is, and it falls as
  ``K`` grows to the scene's depth complexity.

``opacity_shadow_map`` is ``K = 1``: one depth and the product of every
translucent surface's transmittance (a colour/opacity shadow map as engines
ship them). ``deep_shadow_map`` takes ``layers`` as an option.

The opaque casters go into the family's ordinary depth map (``casters =
"opaque"``), looked up with its biases and filters; the lookup multiplies in
the transmittance of each layer in front of the receiver at the same texel
(``LAYERS`` in ``shaders/shadow_lookup.glsl``), so PCF and Poisson filter
the product. The result is a :class:`~hybrid.core.results.Transmittance`,
compared with the ray-traced transmittance (:mod:`hybrid.compare.transmittance`).
"""

from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.names import resource
from ...core.graph import Accounting, Pass
from ...raster.depth_peeling import scene_size
from ...raster.gl import check_texture_size
from ...raster.light_space import fit_light
from ...raster.shader_loader import load_program
from ...core.results import TRANSLUCENT_SHADOWS, Transmittance
from ...scene.transforms import gl_matrix
from ..technique import option, register
from .family import EMPTY_DEPTH, ShadowLookupPass, ShadowMapFamily, ShadowMapFitPass, ShadowMapOptions, ShadowMapRenderPass, atlas_layout

PEEL_SHADER = "translucent_layers"
PACK_SHADER = "layer_pack"
MAX_LAYERS = 8
#: Filters that go through the lookup's per-texel comparison, which multiplies the layers in.
LAYER_FILTERS = ("none", "pcf", "poisson")


@dataclass(frozen=True)
class TranslucentMapOptions(ShadowMapOptions):
    size: int = option(1024, "texels per side of the map and of each translucent layer")

    def __post_init__(self):
        super().__post_init__()
        if self.filter not in LAYER_FILTERS:
            raise ValueError(f"a map with translucent layers filters with {', '.join(LAYER_FILTERS)}, got '{self.filter}'")


@dataclass(frozen=True)
class DeepShadowMapOptions(TranslucentMapOptions):
    layers: int = option(4, f"translucent layers per texel (1 to {MAX_LAYERS}); the last holds every surface behind the one before")

    def __post_init__(self):
        super().__post_init__()
        if not 1 <= self.layers <= MAX_LAYERS:
            raise ValueError(f"layers must lie in 1..{MAX_LAYERS}, got {self.layers}")


@dataclass
class LayerSet:
    """The translucent layers of one map: an RG32F atlas (depth, transmittance) and each layer's tile."""

    texture: object
    tiles: list


@register
class OpacityShadowMapTechnique(ShadowMapFamily):
    name = "opacity_shadow_map"
    description = "opacity shadow map: an opaque depth map and one translucent layer (nearest depth, product of every transmittance)"
    order = 6
    effect = TRANSLUCENT_SHADOWS
    light_kinds = ("directional", "spot")
    Options = TranslucentMapOptions
    casters = "opaque"

    @property
    def layer_count(self):
        return 1

    def fit(self, frame, light, positions, coverage, depth):
        return [fit_light(light, positions[coverage], frame.scene.bounds(), self.options.size)], [np.inf]

    def light_passes(self, light):
        return [ShadowMapFitPass(self, light), ShadowMapRenderPass(self, light), TranslucentLayersPass(self, light), ShadowLookupPass(self, light)]

    def results(self, scene):
        return [Transmittance(self.name, light.name) for light in self.lights(scene)]

    def _path_lights(self, scene):
        return []  # flicker along a camera path is measured against the binary truth


@register
class DeepShadowMapTechnique(OpacityShadowMapTechnique):
    name = "deep_shadow_map"
    description = "deep shadow map (Lokovic & Veach 2000): an opaque depth map and `layers` depth-peeled translucent layers"
    order = 7
    Options = DeepShadowMapOptions

    @property
    def layer_count(self):
        return self.options.layers


class TranslucentLayersPass(Pass):
    """Peel the translucent casters from the light into the technique's layers, in front of its opaque map."""

    accounting = Accounting.RENDER

    def __init__(self, technique, light):
        self.technique, self.light = technique, light
        name = technique.name
        self.name = resource(name, "peel", light.name)
        self.result = names.result_key(name, light.name)
        self.description = f"depth-peel {technique.layer_count} translucent layer(s) of '{light.name}' and keep each layer's transmittance"
        self.inputs = (resource(name, "frusta", light.name), resource(name, "map", light.name))
        self.outputs = (resource(name, "layers", light.name),)

    def execute(self, frame, inputs):
        ctx, size, count = frame.gl, self.technique.options.size, self.technique.layer_count
        (frustum,), _ = inputs[self.inputs[0]]
        opaque = inputs[self.inputs[1]].color
        atlas, tiles = atlas_layout(count, size)
        check_texture_size(ctx, *atlas, f"{self.technique.name} layer atlas ({count} layers of {size}^2)")
        target = frame.gl_object(self, ("atlas", atlas), lambda: _framebuffer(ctx, atlas, 2))
        depths = [frame.gl_object(self, ("depth", i, size), lambda: _framebuffer(ctx, (size, size), 1)) for i in (0, 1)]
        kept = frame.gl_object(self, ("transmittance", size), lambda: _framebuffer(ctx, (size, size), 1))
        peel = [load_program(ctx, PEEL_SHADER, {"MODE": mode}) for mode in (0, 1)]
        pack = load_program(ctx, PACK_SHADER, {})
        for program in peel:
            program["light_view"].write(gl_matrix(frustum.view))
            program["light_projection"].write(gl_matrix(frustum.projection))
            program["scene_size"].value = scene_size(frame.scene)
        target.use()
        target.clear(EMPTY_DEPTH, 1.0, 0.0, 0.0)
        ctx.disable(ctx.DEPTH_TEST | ctx.CULL_FACE)
        try:
            for k, tile in enumerate(tiles):
                current, previous = depths[k % 2], depths[(k + 1) % 2]
                textures = {"opaque": opaque, "previous": previous.color_attachments[0], "current": current.color_attachments[0]}
                values = {"layer": k, "last": int(k == count - 1)}
                ctx.enable(ctx.BLEND)
                self._draw(frame, peel[0], current, EMPTY_DEPTH, (ctx.MIN, (ctx.ONE, ctx.ONE)), textures, values)
                self._draw(frame, peel[1], kept, 1.0, (ctx.FUNC_ADD, (ctx.ZERO, ctx.SRC_COLOR)), textures, values)
                ctx.disable(ctx.BLEND)
                target.use()
                target.viewport = (*tile, size, size)
                current.color_attachments[0].use(0)
                kept.color_attachments[0].use(1)
                pack["layer_depth"].value, pack["layer_transmittance"].value, pack["tile"].value = 0, 1, tile
                frame.fullscreen_vao(pack).render(vertices=3)
        finally:
            ctx.disable(ctx.BLEND)
            ctx.blend_equation = ctx.FUNC_ADD
            ctx.blend_func = ctx.SRC_ALPHA, ctx.ONE_MINUS_SRC_ALPHA
        target.viewport = (0, 0, *atlas)
        return {self.outputs[0]: LayerSet(target.color_attachments[0], tiles)}

    def _draw(self, frame, program, fbo, clear, blend, textures, values):
        """One peeling draw of the translucent casters into ``fbo``, cleared to ``clear``, with ``blend`` (equation, function), its ``textures`` and uniform ``values``."""
        ctx = frame.gl
        fbo.use()
        fbo.clear(clear, 0.0, 0.0, 0.0)
        ctx.blend_equation, ctx.blend_func = blend
        for unit, (name, texture) in enumerate(textures.items()):
            if name in program:  # MODE 0 does not read this layer's depth
                texture.use(unit)
                program[name].value = unit
        for name, value in values.items():
            if name in program:
                program[name].value = value
        vao = frame.triangle_vao(program, "translucent")
        if vao is not None:
            vao.render()


def _framebuffer(ctx, shape, components):
    color = ctx.texture(shape, components, dtype="f4")
    color.filter = (ctx.NEAREST, ctx.NEAREST)
    return ctx.framebuffer(color_attachments=[color])
