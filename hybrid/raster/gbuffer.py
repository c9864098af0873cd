"""The G-buffer pass: what the camera sees, per pixel, as float32 world data.

Every comparison in hybrid is made at the surface points and normals this
pass stores, so that a measured error belongs to the technique and not to
primary visibility (docs/design.md, "Truth conventions", *Where truth is
evaluated*). Primary visibility is
checked on its own by :class:`hybrid.truth.primary.PrimaryVisibilityPass`.
"""

from dataclasses import dataclass

import numpy as np

from ..core.names import COVERAGE, DEPTH, GBUFFER, NORMAL, POSITION, TEXTURES, TRIANGLE
from ..core.graph import Accounting, Deferred, Pass
from ..scene.transforms import gl_matrix
from .gl import deferred_read
from .shader_loader import load_program

SHADER = "gbuffer"


@dataclass
class GBufferTextures:
    """The G-buffer left on the GPU for screen-space passes: RGBA32F position (w = coverage) and normal (w = depth)."""

    position: object
    normal: object


class GBufferPass(Pass):
    name = GBUFFER
    description = "rasterise the scene from the camera: position, normal, depth, coverage"
    inputs = ()
    outputs = (POSITION, NORMAL, DEPTH, COVERAGE, TRIANGLE, TEXTURES)
    result = GBUFFER
    accounting = Accounting.SCENE_RENDER

    def execute(self, frame, inputs):
        ctx, camera = frame.gl, frame.scene.camera
        fbo = frame.gl_object(self, (camera.width, camera.height), lambda: gbuffer_framebuffer(ctx, (camera.width, camera.height)))
        position, normal, triangle = fbo.color_attachments
        program = load_program(ctx, SHADER)
        program["view"].write(gl_matrix(camera.view_matrix()))
        program["projection"].write(gl_matrix(camera.projection_matrix()))
        program["eye"].value = tuple(camera.eye)
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)
        frame.triangle_vao(program).render()
        return _deferred_outputs(position, normal, triangle)


def _deferred_outputs(position, normal, triangle):
    """The G-buffer's CPU copies, read back after the pass is timed (the technique itself keeps them on the GPU)."""
    pos4, nrm4, tri = deferred_read(position, 4), deferred_read(normal, 4), deferred_read(triangle, 1)

    def covered():
        return pos4()[..., 3] > 0.5

    return {
        POSITION: Deferred(lambda: pos4()[..., :3]),
        NORMAL: Deferred(lambda: nrm4()[..., :3]),
        DEPTH: Deferred(lambda: np.where(covered(), nrm4()[..., 3], np.inf).astype(np.float32)),
        COVERAGE: Deferred(covered),
        TRIANGLE: Deferred(lambda: np.where(covered(), tri()[..., 0], -1).astype(np.int64)),
        TEXTURES: GBufferTextures(position, normal),
    }


def gbuffer_framebuffer(ctx, size):
    """The G-buffer's render target: position, normal and triangle attachments (as :class:`GBufferTextures` reads them) and a depth texture."""
    position = ctx.texture(size, 4, dtype="f4")
    normal = ctx.texture(size, 4, dtype="f4")
    triangle = ctx.texture(size, 1, dtype="f4")
    return ctx.framebuffer(color_attachments=[position, normal, triangle], depth_attachment=ctx.depth_texture(size))
