"""Shadow maps (Williams 1978): depth from the light, one comparison per receiver.

Two passes: :class:`ShadowMapRenderPass` renders the linear light depth of
the scene into an R32F map whose frustum is fitted to the receivers the
camera sees (:mod:`hybrid.light_space`); :class:`ShadowLookupPass` compares
every G-buffer point with its nearest texel. A third,
:class:`SamplingErrorPass`, computes the metric d for the map.

Depth bias, in units of the texel's world size at the receiver so that it
scales with the map and the scene: ``constant_bias + slope_bias *
min(tan(alpha), max_slope)``; alpha is the angle between the normal and the
light. A texel stores the depth at its centre, and a receiver may lie up to
sqrt(2)/2 texel from it, where a surface tilted by alpha is tan(alpha) deeper
per unit: so ``slope_bias`` >= 0.71 removes acne on planes.

========================  ==========  ==========================================
option                    default     meaning
========================  ==========  ==========================================
``size``                  2048        map resolution R (R x R texels)
``constant_bias``         0.5         bias in texels (covers float rounding)
``slope_bias``            1.0         bias in texels per unit tan(alpha)
``max_slope``             10.0        tan(alpha) is clamped here (grazing light)
========================  ==========  ==========================================
"""

from dataclasses import dataclass

import numpy as np

from .. import gbuffer
from ..gl import read_texture
from ..graph import METRICS, Pass
from ..light_space import LightFrustum, fit_light
from ..sampling_error import analytic_d, measured_d
from ..shader_loader import load_program
from ..hard_shadow import HardShadowTechnique
from ..technique import register, resource
from ..transforms import gl_matrix

DEPTH_SHADER = "shadow_depth"
LOOKUP_SHADER = "shadow_lookup"
# Cleared value of the map: farther than any geometry, so empty texels never shadow.
EMPTY_DEPTH = 3.0e38


@dataclass(frozen=True)
class ShadowMapOptions:
    size: int = 2048
    constant_bias: float = 0.5
    slope_bias: float = 1.0
    max_slope: float = 10.0


@dataclass
class ShadowMap:
    """A rendered map: the R32F texture of linear light depth and its frustum."""

    texture: object
    frustum: LightFrustum


@register
class ShadowMapTechnique(HardShadowTechnique):
    name = "shadow_map"
    description = "uniform shadow map with constant and slope-scaled depth bias"
    light_kinds = ("directional", "spot")
    Options = ShadowMapOptions

    def light_passes(self, light):
        return [
            ShadowMapRenderPass(self.name, light, self.options),
            ShadowLookupPass(self.name, light, self.options),
            SamplingErrorPass(self.name, light),
        ]

    def light_outputs(self, light):
        return tuple(resource(self.name, light.name, what) for what in SamplingErrorPass.WHAT)


class ShadowMapRenderPass(Pass):
    uses_gl = True
    counts_as_cost = True
    repeat_for_timing = True

    def __init__(self, technique, light, options):
        self.light, self.config = light, options
        self.name = f"{technique}:{light.name}.render"
        self.result = f"{technique}:{light.name}"
        self.description = f"render the {options.size}^2 depth map of '{light.name}', fitted to the visible receivers"
        self.inputs = (gbuffer.POSITION, gbuffer.COVERAGE)
        self.outputs = (resource(technique, light.name, "map"),)

    def execute(self, frame, inputs):
        ctx, size = frame.gl, self.config.size
        receivers = inputs[gbuffer.POSITION][inputs[gbuffer.COVERAGE]]
        frustum = fit_light(self.light, receivers, frame.scene.bounds(), size)
        fbo = frame.gl_object(("shadow_map", size), lambda: _map_framebuffer(ctx, size))
        program = load_program(ctx, DEPTH_SHADER)
        program["light_view"].write(gl_matrix(frustum.view))
        program["light_projection"].write(gl_matrix(frustum.projection))
        fbo.use()
        fbo.clear(EMPTY_DEPTH, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)
        frame.triangle_vao(program).render()
        return {self.outputs[0]: ShadowMap(fbo.color_attachments[0], frustum)}


def _map_framebuffer(ctx, size):
    depth = ctx.texture((size, size), 1, dtype="f4")
    depth.filter = (ctx.NEAREST, ctx.NEAREST)
    return ctx.framebuffer(color_attachments=[depth], depth_attachment=ctx.depth_texture((size, size)))


class ShadowLookupPass(Pass):
    uses_gl = True
    counts_as_cost = True
    repeat_for_timing = True

    def __init__(self, technique, light, options):
        self.light, self.config = light, options
        self.name = f"{technique}:{light.name}.lookup"
        self.result = f"{technique}:{light.name}"
        self.description = f"compare every G-buffer point with its nearest texel of '{light.name}''s map"
        self.inputs = (gbuffer.TEXTURES, resource(technique, light.name, "map"))
        self.outputs = (resource(technique, light.name, "visibility"), resource(technique, light.name, "texel"))

    def execute(self, frame, inputs):
        ctx, camera = frame.gl, frame.scene.camera
        shadow_map, textures = inputs[self.inputs[1]], inputs[gbuffer.TEXTURES]
        frustum = shadow_map.frustum
        program = load_program(ctx, LOOKUP_SHADER, {"ORTHOGRAPHIC": int(frustum.orthographic)})
        _set_uniforms(program, self.light, frustum, self.config)
        fbo = frame.gl_object(("lookup", camera.width, camera.height), lambda: _lookup_framebuffer(ctx, camera))
        fbo.use()
        textures.position.use(0)
        textures.normal.use(1)
        shadow_map.texture.use(2)
        ctx.disable(ctx.DEPTH_TEST)
        ctx.vertex_array(program, []).render(vertices=3)
        result = read_texture(fbo.color_attachments[0], 4)
        return {self.outputs[0]: result[..., 0], self.outputs[1]: result[..., 1:3]}


def _set_uniforms(program, light, frustum, options):
    values = {
        "positions": 0,
        "normals": 1,
        "shadow_map": 2,
        "map_size": float(frustum.size),
        "texel_size": frustum.texel_size,
        "texel_angle": frustum.texel_angle,
        "constant_bias": options.constant_bias,
        "slope_bias": options.slope_bias,
        "max_slope": options.max_slope,
    }
    if light.kind == "directional":
        values["to_light"] = tuple(-light.direction / np.linalg.norm(light.direction))
    else:
        values["light_position"] = tuple(light.position)
    for name, value in values.items():
        if name in program:
            program[name].value = value
    program["light_view"].write(gl_matrix(frustum.view))
    program["light_projection"].write(gl_matrix(frustum.projection))


def _lookup_framebuffer(ctx, camera):
    return ctx.framebuffer(color_attachments=[ctx.texture((camera.width, camera.height), 4, dtype="f4")])


class SamplingErrorPass(Pass):
    """The metric d of a shadow map per pixel: analytic with its two factors, and measured."""

    # d_valid: the receivers counted in d's statistics (light not grazing).
    WHAT = ("d", "d_perspective", "d_projective", "d_measured", "d_valid")

    def __init__(self, technique, light):
        self.light = light
        self.name = f"{technique}:{light.name}.sampling_error"
        self.result = f"{technique}:{light.name}"
        self.description = "the sampling-error metric d (Stamminger & Drettakis), analytic and measured"
        self.inputs = (
            gbuffer.POSITION,
            gbuffer.NORMAL,
            gbuffer.COVERAGE,
            resource(technique, light.name, "map"),
            resource(technique, light.name, "texel"),
        )
        self.outputs = tuple(resource(technique, light.name, what) for what in self.WHAT)

    def execute(self, frame, inputs):
        from ..truth import receivers

        camera = frame.scene.camera
        positions, normals = inputs[gbuffer.POSITION], inputs[gbuffer.NORMAL]
        mask = receivers(self.light, positions, inputs[gbuffer.COVERAGE])
        frustum = inputs[self.inputs[3]].frustum
        points = positions[mask].astype(np.float64)
        analytic = analytic_d(
            points,
            normals[mask],
            camera.eye,
            camera.pixel_angle()[mask],
            self.light.to_light(points),
            frustum.texel_world_size(points),
        )
        layers = {}
        for what, key in zip(("d", "perspective", "projective"), self.outputs[:3]):
            layer = np.full(mask.shape, np.inf)
            layer[mask] = analytic[what]
            layers[key] = layer
        valid = np.zeros(mask.shape, dtype=bool)
        valid[mask] = analytic["valid"]
        d_meas, meas_valid = measured_d(inputs[self.inputs[4]], positions, normals, mask, layers[self.outputs[1]])
        layers[self.outputs[3]] = d_meas
        layers = {key: value.astype(np.float32) for key, value in layers.items()}
        d = layers[self.outputs[0]][valid]
        metrics = {
            "d_median": float(np.median(d)) if d.size else float("inf"),
            "d_p95": float(np.percentile(d, 95)) if d.size else float("inf"),
            "d_above_1": float((d > 1).mean()) if d.size else 0.0,
            "d_masked": float(1 - valid[mask].mean()) if mask.any() else 0.0,
        }
        return {**layers, self.outputs[4]: valid, METRICS: metrics}
