"""Distance-field soft shadows and distance-field AO: cone estimates in the scene's signed distance field.

``df_shadow`` sphere-traces toward each light (shaders/df_shadow.glsl): a
hard-shadow result for a directional, spot or point light (with the sun's
angular radius ``sun_angle`` as its cone), a soft-shadow result for an area
light (its cone from its extent); ``df_ao`` samples the field along the
normal (shaders/df_ao.glsl) and declares the cosine-weighted AO within its
radius. Both read the scene volume of ``grid`` cells along the longest
side, built once per scene (:mod:`.scene_volume`; its time is setup).
"""

import math
from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.graph import Accounting, Deferred, Pass
from ...raster.gl import deferred_read
from ...raster.shader_loader import load_program
from ...core.results import Definition, HardShadow, SoftShadow
from ..hard_shadow import HardShadowTechnique
from ..screen_space_ao.family import EXTRA_UNIT, AOOptions, AOTechnique, ScreenSpaceAOPass
from ..technique import option, register
from .scene_volume import SceneVolumePass, volume_resource, volume_uniforms

DEFAULT_GRID = 96


def bind_volume(volume):
    """Bind the scene volume's textures from ``EXTRA_UNIT`` on; its uniforms."""
    volume.sdf.use(EXTRA_UNIT)
    volume.opacity.use(EXTRA_UNIT + 1)
    return {"distance_field": EXTRA_UNIT, "opacity_pyramid": EXTRA_UNIT + 1, **volume_uniforms(volume)}


@dataclass(frozen=True)
class DFShadowOptions:
    grid: int = option(DEFAULT_GRID, "distance-field cells along the scene's longest side")
    steps: int = option(64, "sphere-tracing steps per pixel")
    sun_angle: float = option(0.27, "a directional light's angular radius in degrees (the sun: 0.27)")

    def __post_init__(self):
        if not 4 <= self.grid <= 512 or self.steps < 1 or not 0.0 <= self.sun_angle < 45.0:
            raise ValueError("grid must be 4 to 512, steps >= 1 and sun_angle in [0, 45)")


@register
class DFShadowTechnique(HardShadowTechnique):
    name = "df_shadow"
    description = "distance-field shadows: sphere tracing toward the light with the cone estimate of the penumbra"
    order = 35
    light_kinds = ("directional", "spot", "point", "area")
    Options = DFShadowOptions

    def passes(self, scene, settings):
        return [SceneVolumePass(self.options.grid, scene.bounds())] + super().passes(scene, settings)

    def light_passes(self, light):
        return [DFShadowPass(self, light)]

    def results(self, scene):
        kinds = {"area": SoftShadow}
        return [kinds.get(light.kind, HardShadow)(self.name, light.name) for light in self.lights(scene)]


class DFShadowPass(Pass):
    accounting = Accounting.RENDER

    def __init__(self, technique, light):
        self.technique, self.light = technique, light
        self.name = names.resource(technique.name, "trace", light.name)
        self.result = names.result_key(technique.name, light.name)
        self.description = f"sphere-trace toward '{light.name}' through the distance field ({technique.options.grid} cells)"
        self.inputs = (names.TEXTURES, volume_resource(technique.options.grid))
        self.outputs = (names.resource(technique.name, "visibility", light.name),)

    def execute(self, frame, inputs):
        ctx, camera, options, light = frame.gl, frame.scene.camera, self.technique.options, self.light
        directional = light.kind == "directional"
        program = load_program(ctx, "df_shadow", {"STEPS": options.steps, "DIRECTIONAL": int(directional)})
        fbo = frame.gl_object(self, (camera.width, camera.height), lambda: ctx.framebuffer(color_attachments=[ctx.texture((camera.width, camera.height), 1, dtype="f4")]))
        volume = inputs[self.inputs[1]]
        low, high = frame.scene.bounds()
        values = {
            "positions": 0,
            "normals": 1,
            **bind_volume(volume),
            "cone": math.tan(math.radians(options.sun_angle)),
            "light_radius": 0.5 * getattr(light, "extent", 0.0),
            "max_distance": float(np.linalg.norm(np.asarray(high) - np.asarray(low))),
        }
        if directional:
            values["to_light"] = tuple(-light.direction / np.linalg.norm(light.direction))
        else:
            values["light_position"] = tuple(map(float, light.position))
        for key, value in values.items():
            if key in program:
                program[key].value = value
        textures = inputs[names.TEXTURES]
        textures.position.use(0)
        textures.normal.use(1)
        fbo.use()
        ctx.disable(ctx.DEPTH_TEST)
        frame.fullscreen_vao(program).render(vertices=3)
        result = deferred_read(fbo.color_attachments[0], 1)
        return {self.outputs[0]: Deferred(lambda: result()[..., 0])}


@dataclass(frozen=True)
class DFAOOptions(AOOptions):
    blur: bool = option(False, "depth-aware box blur over the 4x4 noise tile (no noise here: off)")
    grid: int = option(DEFAULT_GRID, "distance-field cells along the scene's longest side")
    steps: int = option(6, "distance-field samples along the normal")

    def __post_init__(self):
        super().__post_init__()
        if not 4 <= self.grid <= 512 or self.steps < 1:
            raise ValueError("grid must be 4 to 512 and steps >= 1")


@register
class DFAOTechnique(AOTechnique):
    name = "df_ao"
    description = "distance-field AO: the scene's distance field sampled along the normal"
    order = 36
    Options = DFAOOptions

    def definition(self):
        return Definition("cosine", "none", self.options.radius)

    def passes(self, scene, settings):
        return [SceneVolumePass(self.options.grid, scene.bounds())] + super().passes(scene, settings)

    def render_pass(self, settings):
        return VolumeAOPass(self, settings.seed, "df_ao", {"STEPS": self.options.steps})


class VolumeAOPass(ScreenSpaceAOPass):
    """An AO program over the G-buffer that also reads the scene volume."""

    def __init__(self, technique, seed, shader, defines, uniforms=None):
        self.shader, self._defines, self._uniforms = shader, defines, uniforms or {}
        super().__init__(technique, seed)
        self.inputs = (*self.inputs, volume_resource(technique.options.grid))

    def defines(self):
        return self._defines

    def uniforms(self, frame, inputs):
        return {**bind_volume(inputs[self.inputs[-1]]), **self._uniforms}
