"""Screen-space ambient occlusion: the family's options, one render pass per technique, then a blur.

Every member (``ssao``, ``hbao``, ``gtao``) is an :class:`AOTechnique`: it
writes ``<technique>.ao`` and declares the AO definition it estimates
(result kind :class:`hybrid.core.results.AmbientOcclusion`); the analysis compares
it with the ray-traced AO of that definition.

:class:`ScreenSpaceAOPass` runs a technique's full-screen program over the
G-buffer textures (``shaders/ssao.glsl``, ``hbao.glsl``, ``gtao.glsl``, which
share ``ao_common.glsl``) into an R32F image left on the GPU;
:class:`AOResolvePass` blurs it with the depth-aware box of ``ao_blur.glsl``
(or not) and reads it back as ``<technique>.ao``.

SSAO, HBAO and GTAO take ``layers`` (:class:`MultiLayerAOOptions`): with
more than 1, :class:`AOLayersPass` depth-peels the solids behind the
G-buffer's first surface (:func:`hybrid.raster.depth_peeling.peel_gbuffer`)
and the program reads them too, so that occluders the first layer hides
count (L. Bavoil, M. Sainz, "Multi-layer dual-resolution screen-space
ambient occlusion", SIGGRAPH 2009 Talks). Along each pixel's view ray,
``layers`` = L solids, each from a *front* to a *back*: the first front is
the G-buffer's surface; each back the nearest surface facing away from the
eye more than the peeling tolerance (``1e-5 * max(depth, scene size)``,
``shaders/depth_peeling.glsl``) behind its front; each further front the
nearest surface facing the eye no nearer than that tolerance in front of
the back before. The last solid's back is not peeled: 2L - 2 surfaces, one
scene draw each. How each member uses them (its module says more):

- SSAO (a point test; :mod:`.ssao`): a kernel point q is occluded by a
  solid where it lies behind the solid's front and either that front passes
  the range check (as with one layer, the solid's thickness unknown) or q
  lies before the solid's back (inside it, however far the front); the
  union over the solids. Behind a solid whose front fails the range check
  (a post far in front of the crease it hides) the next solid decides, so an
  occluder the first layer hides counts.
- HBAO and GTAO (horizons; :mod:`.hbao`, :mod:`.gtao`): every peeled surface
  at a sample's pixel is a sample point as the first is; the horizon is the
  highest over the layers (the union of their occluders).

``layers = 1`` runs the programs of before, bit for bit
(tests/test_screen_space_ao.py).

Every technique randomises per pixel from a tiled noise texture of
``NOISE_SIZE`` x ``NOISE_SIZE`` texels (as in Bavoil & Sainz 2008 and
Jimenez et al. 2016): a rotation and a jitter, each stratified over the tile
and seeded, so the blur over one tile averages every stratum, and a run is
reproducible bit for bit.
"""

import zlib
from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.graph import Accounting, Deferred, Pass
from ...raster.depth_peeling import peel_gbuffer
from ...raster.gl import deferred_read
from ...raster.shader_loader import load_program
from ...core.results import AMBIENT_OCCLUSION, DEFAULT_AO_RADIUS, SCREEN_RADIUS_LIMIT, AmbientOcclusion
from ...scene.transforms import gl_matrix
from ..technique import Technique, option

BLUR_SHADER = "ao_blur"
# Defines of ao_common.glsl, passed to every program so that Python and GLSL agree.
NOISE_SIZE = 4  # the noise tile is NOISE_SIZE x NOISE_SIZE pixels
COMMON_DEFINES = {"NOISE_SIZE": NOISE_SIZE, "MAX_RADIUS_FRACTION": SCREEN_RADIUS_LIMIT}
# Texture units of the programs' samplers.
POSITIONS_UNIT, NORMALS_UNIT, NOISE_UNIT, AO_UNIT, EXTRA_UNIT = 0, 1, 2, 3, 4
# The peeled layers' arrays: the last two of the 16 units GL 3.3 guarantees, clear of a subclass's from EXTRA_UNIT on.
LAYER_POSITIONS_UNIT, LAYER_NORMALS_UNIT = 14, 15
MAX_LAYERS = 4  # solids along a view ray: 2 * MAX_LAYERS - 2 peeled surfaces at most


@dataclass(frozen=True)
class AOOptions:
    """Options every AO technique has."""

    radius: float = option(DEFAULT_AO_RADIUS, "AO radius r in world units: occluders farther away do not count")
    blur: bool = option(True, "depth-aware box blur over the 4x4 noise tile")

    def __post_init__(self):
        if not self.radius > 0.0:
            raise ValueError(f"radius must be positive, got {self.radius}")


@dataclass(frozen=True)
class MultiLayerAOOptions(AOOptions):
    """The options of the screen-space members that read depth layers (SSAO, HBAO, GTAO)."""

    layers: int = option(1, f"solids along each view ray (1 to {MAX_LAYERS}): 1 the G-buffer alone; more depth-peel 2 x layers - 2 surfaces behind it (Bavoil & Sainz 2009)")

    def __post_init__(self):
        super().__post_init__()
        if not 1 <= self.layers <= MAX_LAYERS:
            raise ValueError(f"layers must lie in 1..{MAX_LAYERS}, got {self.layers}")


def layer_count(options):
    """The solids a technique's program reads along each view ray: its ``layers``, or 1 where it has none."""
    return getattr(options, "layers", 1)


def peeled_surfaces(layers):
    """The surfaces peeled behind the G-buffer's for ``layers`` solids: each solid's back and the next one's front."""
    return 2 * layers - 2


class AOTechnique(Technique):
    """Base of the screen-space AO techniques.

    Subclasses set ``Options`` (an :class:`AOOptions`) and implement
    :meth:`definition` (the AO they estimate) and :meth:`render_pass` (a
    :class:`ScreenSpaceAOPass` writing ``<name>.raw``).
    """

    effect = AMBIENT_OCCLUSION

    @classmethod
    def supports(cls, light):
        """AO needs no light: it applies to every scene, whatever its lights."""
        return True

    def definition(self):
        raise NotImplementedError

    def render_pass(self, settings):
        raise NotImplementedError

    def passes(self, scene, settings):
        peel = [AOLayersPass(self)] if layer_count(self.options) > 1 else []
        return [*peel, self.render_pass(settings), AOResolvePass(self)]

    def results(self, scene):
        return [AmbientOcclusion(self.name, self.definition())]


def noise_tile(seed, stream):
    """(NOISE_SIZE, NOISE_SIZE, 2) float32: per texel a rotation and a jitter fraction in [0, 1).

    Each channel takes every one of the NOISE_SIZE^2 strata once, in a random
    order and at a random place within its stratum; ``stream`` (a
    technique's name) keeps the techniques' tiles independent.
    """
    rng = np.random.default_rng([seed, zlib.crc32(stream.encode())])
    cells = NOISE_SIZE * NOISE_SIZE
    channels = [(rng.permutation(cells) + rng.random(cells)) / cells for _ in range(2)]
    return np.stack(channels, axis=-1).reshape(NOISE_SIZE, NOISE_SIZE, 2).astype(np.float32)


class ScreenSpaceAOPass(Pass):
    """A technique's AO program over the G-buffer: ``<technique>.raw``, an R32F texture.

    Subclasses set ``shader`` and return their ``#define``s and extra
    uniforms from :meth:`defines` and :meth:`uniforms`.
    """

    accounting = Accounting.RENDER
    shader = None
    stand_ins = None  # {hybrid's stub: a user's file}, where a user's technique brings its own

    def __init__(self, technique, seed):
        self.technique, self.seed = technique, seed
        self.config = technique.options
        self.name = names.resource(technique.name, "render")
        self.result = technique.name
        self.description = f"{technique.name}: {technique.description} (shaders/{self.shader}.glsl)"
        self.layers = layer_count(technique.options)
        self.inputs = (names.TEXTURES,) + ((layers_resource(technique),) if self.layers > 1 else ())
        self.outputs = (names.resource(technique.name, "raw"),)

    def defines(self):
        return {}

    def uniforms(self, frame, inputs):
        """Extra uniforms (and textures a subclass binds itself, from unit ``EXTRA_UNIT`` on)."""
        return {}

    def execute(self, frame, inputs):
        ctx, camera = frame.gl, frame.scene.camera
        layered = {"LAYERS": self.layers} if self.layers > 1 else {}  # layers = 1: the program of before, as it was
        program = load_program(ctx, self.shader, {**COMMON_DEFINES, **self.defines(), **layered}, stand_ins=self.stand_ins)
        noise = frame.gl_object(self, ("noise", self.seed), lambda: _noise_texture(ctx, self.seed, self.technique.name))
        fbo = frame.gl_object(self, (camera.width, camera.height), lambda: _r32f_framebuffer(ctx, camera))
        _set(program, {**camera_uniforms(camera), "radius": self.config.radius, **self.uniforms(frame, inputs)})
        _set(program, {"positions": POSITIONS_UNIT, "normals": NORMALS_UNIT, "noise": NOISE_UNIT})
        textures = inputs[names.TEXTURES]
        textures.position.use(POSITIONS_UNIT)
        textures.normal.use(NORMALS_UNIT)
        noise.use(NOISE_UNIT)
        if self.layers > 1:
            peeled = inputs[self.inputs[1]]
            _set(program, {"layer_positions": LAYER_POSITIONS_UNIT, "layer_normals": LAYER_NORMALS_UNIT})
            peeled.positions.use(LAYER_POSITIONS_UNIT)
            peeled.normals.use(LAYER_NORMALS_UNIT)
        _draw_fullscreen(frame, program, fbo)
        return {self.outputs[0]: fbo.color_attachments[0]}


def layers_resource(technique):
    """``<technique>.layers``: the surfaces its :class:`AOLayersPass` peels."""
    return names.resource(technique.name, "layers")


class AOLayersPass(Pass):
    """``<technique>.layers``: the solids behind the G-buffer's surface, depth-peeled for a multi-layer technique (a :class:`~hybrid.raster.depth_peeling.GBufferLayers`)."""

    accounting = Accounting.RENDER  # the technique's own work: it draws the scene again per surface

    def __init__(self, technique):
        layers = layer_count(technique.options)
        self.count = peeled_surfaces(layers)
        self.name = names.resource(technique.name, "peel")
        self.result = technique.name
        self.description = f"{technique.name}: depth-peel {self.count} surface(s) behind the G-buffer's: {layers} solids along each view ray, each one's back and the next one's front (the last one's back left out)"
        self.inputs = (names.TEXTURES,)
        self.outputs = (layers_resource(technique),)

    def execute(self, frame, inputs):
        return {self.outputs[0]: peel_gbuffer(frame, self, inputs[names.TEXTURES], self.count)}


class AOResolvePass(Pass):
    """``<technique>.ao``: the raw AO, blurred over one noise tile where the technique asks, read back."""

    accounting = Accounting.RENDER

    def __init__(self, technique):
        self.blur = technique.options.blur
        self.name = names.resource(technique.name, "resolve")
        self.result = technique.name
        what = f"depth-aware {NOISE_SIZE}x{NOISE_SIZE} blur, then read back" if self.blur else "read back"
        self.description = f"{technique.name}: {what}"
        self.inputs = (names.resource(technique.name, "raw"), names.TEXTURES)
        self.outputs = (names.resource(technique.name, "ao"),)

    def execute(self, frame, inputs):
        raw = inputs[self.inputs[0]]
        if self.blur:
            raw = self._blurred(frame, raw, inputs[names.TEXTURES])
        ao = deferred_read(raw, 1)  # read back after timing: analysis, not the technique
        return {self.outputs[0]: Deferred(lambda: ao()[..., 0])}

    def _blurred(self, frame, raw, textures):
        ctx, camera = frame.gl, frame.scene.camera
        program = load_program(ctx, BLUR_SHADER, COMMON_DEFINES)
        fbo = frame.gl_object(self, (camera.width, camera.height), lambda: _r32f_framebuffer(ctx, camera))
        _set(program, {**camera_uniforms(camera), "positions": POSITIONS_UNIT, "normals": NORMALS_UNIT, "ao_raw": AO_UNIT})
        textures.position.use(POSITIONS_UNIT)
        textures.normal.use(NORMALS_UNIT)
        raw.use(AO_UNIT)
        _draw_fullscreen(frame, program, fbo)
        return fbo.color_attachments[0]


def camera_uniforms(camera):
    """The view-space uniforms of ``ao_common.glsl``."""
    return {
        "view": gl_matrix(camera.view_matrix()),
        "projection": gl_matrix(camera.projection_matrix()),
        "viewport": (float(camera.width), float(camera.height)),
        "pixels_per_unit": camera.pixels_per_unit(),
    }


def _set(program, values):
    """Set the uniforms the program uses (the compiler drops unused ones)."""
    for name, value in values.items():
        if name not in program:
            continue
        if isinstance(value, bytes):
            program[name].write(value)
        else:
            program[name].value = value


def _draw_fullscreen(frame, program, fbo):
    ctx = frame.gl
    vao = frame.fullscreen_vao(program)
    fbo.use()
    ctx.disable(ctx.DEPTH_TEST)
    vao.render(vertices=3)


def _r32f_framebuffer(ctx, camera):
    return ctx.framebuffer(color_attachments=[ctx.texture((camera.width, camera.height), 1, dtype="f4")])


def _noise_texture(ctx, seed, stream):
    tile = noise_tile(seed, stream)
    texture = ctx.texture((NOISE_SIZE, NOISE_SIZE), 2, tile.tobytes(), dtype="f4")
    texture.filter = (ctx.NEAREST, ctx.NEAREST)
    return texture
