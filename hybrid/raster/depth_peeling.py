"""Depth peeling (C. Everitt, "Interactive Order-Independent Transparency", NVIDIA 2001): the one home of it.

Every technique that peels takes from here the scene's size that its
one-surface tolerance scales with (:func:`scene_size`, the uniform of
``shaders/depth_peeling.glsl``, whose ``just_behind`` is the tolerance:
depths within ``1e-5 * max(depth, scene_size)`` are one surface):

- the deep shadow map peels the translucent casters from the light
  (:mod:`hybrid.techniques.shadow_maps.deep_shadow_map`,
  ``shaders/translucent_layers.glsl``);
- multi-layer screen-space AO (:mod:`hybrid.techniques.screen_space_ao`)
  peels the G-buffer from the camera with :func:`peel_gbuffer`: the surfaces
  behind each pixel's first, written as the G-buffer is
  (``shaders/gbuffer.glsl`` with ``PEEL``).

The G-buffer's peel finds *solids* along each pixel's view ray, assuming
closed meshes wound outward (every built-in scene's are:
tests/test_scene_file.py) seen from outside. Its surfaces alternate:

- surface 2k - 1 (k >= 1): the *back* of the solid whose front is the
  surface before: the nearest surface facing away from the eye (by its
  winding's normal) more than the tolerance behind it;
- surface 2k: the *front* of the next solid: the nearest surface facing the
  eye no nearer than the tolerance in front of that back, so that a solid
  resting on another (a box on the floor, their faces coincident) is two
  solids that touch, not one with a gap.

Surface 0 is the G-buffer's own (the nearest surface, whichever way it
faces). Where a surface is missing (an open mesh, nothing behind), every
surface after it is missing too. Where meshes interpenetrate, a solid ends
at the first back behind its front: the rest of the union is taken for a
gap.
"""

from dataclasses import dataclass

import numpy as np

from ..scene.transforms import gl_matrix
from .gbuffer import SHADER as GBUFFER_SHADER
from .gbuffer import GBufferTextures, gbuffer_framebuffer
from .shader_loader import load_program

#: The GLSL file of the tolerance, included by every peeling program.
INCLUDE = "depth_peeling.glsl"
BACK, FRONT = -1, 1
# Texture units of the peel program's samplers.
PREVIOUS_POSITIONS_UNIT, PREVIOUS_NORMALS_UNIT = 0, 1


def scene_size(scene):
    """The scene's bounding-box diagonal in world units: the length the peeling tolerance's floor is a share of."""
    low, high = scene.bounds()
    return float(np.linalg.norm(high - low))


def facing(surface):
    """:data:`BACK` or :data:`FRONT`: what peeled surface ``surface`` (1, 2, ...; 0 is the G-buffer's) is of its solid."""
    return BACK if surface % 2 == 1 else FRONT


@dataclass
class GBufferLayers:
    """The surfaces behind the G-buffer's, peeled: two RGBA32F texture arrays with one array layer per surface.

    Layer ``i`` holds surface ``i + 1`` (:func:`facing`) as the G-buffer holds
    its own: ``positions`` xyz the world position, w 1 where there is a
    surface; ``normals`` xyz the unit normal toward the eye, w the linear
    depth; 0 where there is none.
    """

    positions: object
    normals: object
    count: int


def peel_gbuffer(frame, owner, textures, count):
    """The ``count`` surfaces behind the G-buffer ``textures`` (:class:`GBufferTextures`), peeled: a :class:`GBufferLayers`.

    Each surface is one more draw of the scene with the G-buffer's program in
    its ``PEEL`` mode, into GL objects of pass ``owner`` (reused by its
    repeats), then copied on the GPU into its array layer.
    """
    ctx, camera = frame.gl, frame.scene.camera
    size = (camera.width, camera.height)
    program = load_program(ctx, GBUFFER_SHADER, {"PEEL": 1})
    program["view"].write(gl_matrix(camera.view_matrix()))
    program["projection"].write(gl_matrix(camera.projection_matrix()))
    program["eye"].value = tuple(camera.eye)
    program["scene_size"].value = scene_size(frame.scene)
    program["previous_positions"].value, program["previous_normals"].value = PREVIOUS_POSITIONS_UNIT, PREVIOUS_NORMALS_UNIT
    targets = [frame.gl_object(owner, ("peel", i, size), lambda: gbuffer_framebuffer(ctx, size)) for i in (0, 1)]
    arrays = [frame.gl_object(owner, ("layers", what, count, size), lambda: _texture_array(ctx, size, count)) for what in ("positions", "normals")]
    staging = frame.gl_object(owner, ("staging", size), lambda: ctx.buffer(reserve=size[0] * size[1] * 16))
    previous = textures
    ctx.enable(ctx.DEPTH_TEST)
    ctx.disable(ctx.CULL_FACE)
    for i in range(count):
        target = targets[i % 2]
        target.use()
        target.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        previous.position.use(PREVIOUS_POSITIONS_UNIT)
        previous.normal.use(PREVIOUS_NORMALS_UNIT)
        program["facing"].value = facing(i + 1)
        frame.triangle_vao(program).render()
        for attachment, array in enumerate(arrays):
            target.read_into(staging, components=4, attachment=attachment, dtype="f4")
            array.write(staging, viewport=(0, 0, i, *size, 1))
        previous = GBufferTextures(*target.color_attachments[:2])
    return GBufferLayers(*arrays, count)


def _texture_array(ctx, size, count):
    array = ctx.texture_array((*size, count), 4, dtype="f4")
    array.filter = (ctx.NEAREST, ctx.NEAREST)
    return array
