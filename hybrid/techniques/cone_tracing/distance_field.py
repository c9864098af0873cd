"""Distance-field soft shadows and distance-field AO: cone estimates in the scene's signed distance field.

``df_shadow`` sphere-traces toward each light (shaders/df_shadow.glsl): a
hard-shadow result for a directional, spot or point light (with the sun's
angular radius ``sun_angle`` as its cone), a soft-shadow result for an area
light (its cone from its extent); ``df_ao`` samples the field along the
normal (shaders/df_ao.glsl) and declares the cosine-weighted AO within its
radius. Both read the scene volume of ``grid`` cells along the longest
side, built once per scene (:mod:`.scene_volume`; its time is setup).

``df_shadow``'s grid left at 0 (its default) follows the scene's thinnest
caster within a memory budget (:func:`.scene_volume.default_resolution`;
the trace pass says so in its ``derived`` settings); a grid given as an
option wins. Its march is sphere tracing (J. C. Hart, "Sphere tracing: a
geometric method for the antialiased ray tracing of implicit surfaces",
The Visual Computer 12(10), 1996) with the cone estimate of distance-field
soft shadows (I. Quilez, "penumbra shadows in raymarched SDFs", 2010;
D. Wright, "Dynamic occlusion with signed distance fields", SIGGRAPH 2015
course *Advances in Real-Time Rendering*). A hard-shadow result declares
the field it marched (``HardShadow.field_cell``), and an analysis pass,
never timed, runs the same march again with its diagnostics
(:class:`DFMarchPass`: how each march ended, its steps, its least field
value in cells, how far it got, the sample that set its visibility), which
the distance-field error classes read (:mod:`hybrid.compare.field_errors`).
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
from .scene_volume import MAX_RESOLUTION, MEMORY_BUDGET, SceneGrid, SceneVolumePass, default_resolution, volume_resource, volume_uniforms

DEFAULT_GRID = 96  # df_ao's and voxel_ao's grid, and the floor of df_shadow's default


def bind_volume(volume):
    """Bind the scene volume's textures from ``EXTRA_UNIT`` on; its uniforms."""
    volume.sdf.use(EXTRA_UNIT)
    volume.opacity.use(EXTRA_UNIT + 1)
    return {"distance_field": EXTRA_UNIT, "opacity_pyramid": EXTRA_UNIT + 1, **volume_uniforms(volume)}


@dataclass(frozen=True)
class DFShadowOptions:
    grid: int = option(0, f"distance-field cells along the scene's longest side; 0: four across the scene's thinnest caster (a ground left out), at least {DEFAULT_GRID}, within a {MEMORY_BUDGET // 2**20} MiB memory budget")
    steps: int = option(64, "sphere-tracing steps per pixel")
    sun_angle: float = option(0.27, "a directional light's angular radius in degrees (the sun: 0.27)")

    def __post_init__(self):
        if not (self.grid == 0 or 4 <= self.grid <= MAX_RESOLUTION) or self.steps < 1 or not 0.0 <= self.sun_angle < 45.0:
            raise ValueError(f"grid must be 0 (from the scene) or 4 to {MAX_RESOLUTION}, steps >= 1 and sun_angle in [0, 45)")


@register
class DFShadowTechnique(HardShadowTechnique):
    name = "df_shadow"
    description = "distance-field shadows: sphere tracing toward the light with the cone estimate of the penumbra"
    order = 35
    light_kinds = ("directional", "spot", "point", "area")
    Options = DFShadowOptions

    def grid(self, scene):
        """(cells along the scene's longest side, the derived settings that say where they came from: none where the option gives them)."""
        if self.options.grid:
            return self.options.grid, ()
        resolution, why = default_resolution(scene.meshes, scene.bounds(), DEFAULT_GRID)
        return resolution, (why,)

    def passes(self, scene, settings):
        resolution, derived = self.grid(scene)
        passes = [SceneVolumePass(resolution, scene.bounds())]
        for light in self.lights(scene):
            passes.append(DFShadowPass(self, light, resolution, derived))
            if light.kind != "area":  # a hard-shadow result: the analysis's march, for the distance-field error classes
                passes.append(DFMarchPass(self, light, resolution))
        return passes

    def results(self, scene):
        cell = SceneGrid.over(scene.bounds(), self.grid(scene)[0]).cell
        return [SoftShadow(self.name, light.name) if light.kind == "area" else HardShadow(self.name, light.name, field_cell=cell) for light in self.lights(scene)]


class DFShadowPass(Pass):
    """The technique's own march: the visibility toward one light (timed)."""

    accounting = Accounting.RENDER
    diagnostics = False

    def __init__(self, technique, light, resolution, derived=()):
        self.technique, self.light, self.resolution = technique, light, resolution
        self.name = names.resource(technique.name, "trace", light.name)
        self.result = names.result_key(technique.name, light.name)
        self.description = f"sphere-trace toward '{light.name}' through the distance field ({resolution} cells)"
        self.inputs = (names.TEXTURES, volume_resource(resolution))
        self.outputs = (names.resource(technique.name, "visibility", light.name),)
        self.derived = tuple(derived)

    def execute(self, frame, inputs):
        ctx, camera, options, light = frame.gl, frame.scene.camera, self.technique.options, self.light
        directional = light.kind == "directional"
        defines = {"STEPS": options.steps, "DIRECTIONAL": int(directional), "MARCH_DIAGNOSTICS": int(self.diagnostics)}
        program = load_program(ctx, "df_shadow", defines)
        size = (camera.width, camera.height)
        channels = (1, 4, 4, 4) if self.diagnostics else (1,)
        fbo = frame.gl_object(self, size, lambda: ctx.framebuffer(color_attachments=[ctx.texture(size, n, dtype="f4") for n in channels]))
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
        reads = [deferred_read(texture, n) for texture, n in zip(fbo.color_attachments, channels)]
        return self.read(reads)

    def read(self, reads):
        result = reads[0]
        return {self.outputs[0]: Deferred(lambda: result()[..., 0])}


class DFMarchPass(DFShadowPass):
    """The same march again with its diagnostics, for the distance-field error classes: analysis, not cost.

    Writes, per pixel (0 off the geometry), the layers
    :data:`hybrid.core.results.HardShadow.MARCH` name: ``march_end`` (0 the
    march reached the light or the scene's end, 1 it entered a surface, 2 it
    ran out of its ``steps``), ``march_steps``, ``march_clearance`` (the least
    field value it sampled, in cells), ``march_reach`` (how far along the
    shadow ray from the G-buffer point it got, world units) and
    ``march_point`` and ``march_origin`` (H, W, 3), the sample that set the
    visibility and the point the march left from, and ``march_travel``, how
    far it went from there along its ray. The
    visibility it computes on the way is the timed pass's, which
    tests/test_field_errors.py holds.
    """

    accounting = Accounting.ANALYSIS
    diagnostics = True

    def __init__(self, technique, light, resolution):
        super().__init__(technique, light, resolution)
        self.name = names.resource(technique.name, "march", light.name)
        self.description = f"the march toward '{light.name}' again, recording how it ended and its least clearance (analysis, not cost)"
        self.outputs = tuple(names.resource(technique.name, what, light.name) for what in ("march_visibility", *HardShadow.MARCH))

    def read(self, reads):
        _, march, point, origin = reads
        layers = [lambda: reads[0]()[..., 0], *(lambda i=i: march()[..., i] for i in range(4)), lambda: point()[..., :3], lambda: origin()[..., :3], lambda: origin()[..., 3]]
        return {name: Deferred(layer) for name, layer in zip(self.outputs, layers)}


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
