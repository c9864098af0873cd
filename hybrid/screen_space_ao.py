"""The GL side of screen-space ambient occlusion: one render pass per technique, then a blur.

:class:`ScreenSpaceAOPass` runs a technique's full-screen program over the
G-buffer textures (``shaders/ssao.glsl``, ``hbao.glsl``, ``gtao.glsl``, which
share ``ao_common.glsl``) into an R32F image left on the GPU;
:class:`AOResolvePass` blurs it with the depth-aware box of ``ao_blur.glsl``
(or not) and reads it back as ``<technique>.ao``.

Every technique randomises per pixel from a tiled noise texture of
``NOISE_SIZE`` x ``NOISE_SIZE`` texels (as in Bavoil & Sainz 2008 and
Jimenez et al. 2016): a rotation and a jitter, each stratified over the tile
and seeded, so the blur over one tile averages every stratum, and a run is
reproducible bit for bit.
"""

import zlib

import numpy as np

from . import gbuffer
from .gl import deferred_read
from .graph import Deferred, Pass
from .shader_loader import load_program
from .transforms import gl_matrix

BLUR_SHADER = "ao_blur"
# Defines of ao_common.glsl, passed to every program so that Python and GLSL agree.
NOISE_SIZE = 4  # the noise tile is NOISE_SIZE x NOISE_SIZE pixels
MAX_RADIUS_FRACTION = 0.25  # a kernel's screen radius is clamped to this fraction of the height
COMMON_DEFINES = {"NOISE_SIZE": NOISE_SIZE, "MAX_RADIUS_FRACTION": MAX_RADIUS_FRACTION}
# Texture units of the programs' samplers.
POSITIONS_UNIT, NORMALS_UNIT, NOISE_UNIT, AO_UNIT = 0, 1, 2, 3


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

    uses_gl = True
    counts_as_cost = True
    repeat_for_timing = True
    shader = None

    def __init__(self, technique, seed):
        self.technique, self.seed = technique, seed
        self.config = technique.options
        self.name = f"{technique.name}.render"
        self.result = technique.name
        self.description = f"{technique.name}: {technique.description} (shaders/{self.shader}.glsl)"
        self.inputs = (gbuffer.TEXTURES,)
        self.outputs = (f"{technique.name}.raw",)

    def defines(self):
        return {}

    def uniforms(self, frame):
        return {}

    def execute(self, frame, inputs):
        ctx, camera = frame.gl, frame.scene.camera
        program = load_program(ctx, self.shader, {**COMMON_DEFINES, **self.defines()})
        noise = frame.gl_object((self.name, "noise", self.seed), lambda: _noise_texture(ctx, self.seed, self.technique.name))
        fbo = frame.gl_object((self.name, camera.width, camera.height), lambda: _r32f_framebuffer(ctx, camera))
        _set(program, {**camera_uniforms(camera), "radius": self.config.radius, **self.uniforms(frame)})
        _set(program, {"positions": POSITIONS_UNIT, "normals": NORMALS_UNIT, "noise": NOISE_UNIT})
        textures = inputs[gbuffer.TEXTURES]
        textures.position.use(POSITIONS_UNIT)
        textures.normal.use(NORMALS_UNIT)
        noise.use(NOISE_UNIT)
        _draw_fullscreen(frame, program, fbo)
        return {self.outputs[0]: fbo.color_attachments[0]}


class AOResolvePass(Pass):
    """``<technique>.ao``: the raw AO, blurred over one noise tile where the technique asks, read back."""

    uses_gl = True
    counts_as_cost = True
    repeat_for_timing = True

    def __init__(self, technique):
        self.blur = technique.options.blur
        self.name = f"{technique.name}.resolve"
        self.result = technique.name
        what = f"depth-aware {NOISE_SIZE}x{NOISE_SIZE} blur, then read back" if self.blur else "read back"
        self.description = f"{technique.name}: {what}"
        self.inputs = (f"{technique.name}.raw", gbuffer.TEXTURES)
        self.outputs = (f"{technique.name}.ao",)

    def execute(self, frame, inputs):
        raw = inputs[self.inputs[0]]
        if self.blur:
            raw = self._blurred(frame, raw, inputs[gbuffer.TEXTURES])
        ao = deferred_read(raw, 1)  # read back after timing: analysis, not the technique
        return {self.outputs[0]: Deferred(lambda: ao()[..., 0])}

    def _blurred(self, frame, raw, textures):
        ctx, camera = frame.gl, frame.scene.camera
        program = load_program(ctx, BLUR_SHADER, COMMON_DEFINES)
        fbo = frame.gl_object((self.name, camera.width, camera.height), lambda: _r32f_framebuffer(ctx, camera))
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
        "pixels_per_unit": pixels_per_unit(camera),
    }


def pixels_per_unit(camera):
    """The focal length in pixels, H / (2 tan(fov/2)): a length L at depth z spans L * this / z pixels."""
    return camera.height / (2.0 * np.tan(np.radians(camera.fov_y) / 2.0))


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
