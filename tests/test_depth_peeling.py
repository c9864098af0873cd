"""Depth peeling of the G-buffer (hybrid.raster.depth_peeling), the layers of multi-layer screen-space AO.

Each peeled surface lies behind the one before and behind the G-buffer's
wherever it exists, and exists only where the one before does; the first
solid's back and the next one's front are where Embree finds them along
each pixel's ray. The tolerance is the one depth peeling shares with the
deep shadow map (shaders/depth_peeling.glsl).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from hybrid.core.graph import run_pass
from hybrid.core.names import COVERAGE, DEPTH, POSITION, TEXTURES
from hybrid.pipeline.frame import Frame
from hybrid.raster.depth_peeling import BACK, facing, peel_gbuffer, scene_size
from hybrid.raster.gbuffer import GBufferPass
from hybrid.raster.gl import read_texture
from hybrid.scene.builtin import builtin_scene

pytestmark = pytest.mark.gl

SIZE = (96, 72)
SURFACES = 4  # the fronts and backs of three solids, the last back left out (layers = 3)
SCENES = ("screened-corner", "corner-room")
# Linear depths the rasteriser and Embree agree on, relative: float32 interpolation against a float64 hit.
AGREEMENT = 1e-4


def _peeled(name):
    scene = builtin_scene(name).with_resolution(*SIZE)
    frame = Frame(scene)
    gbuffer = run_pass(GBufferPass(), frame, {})
    layers = peel_gbuffer(frame, SimpleNamespace(name="test.peel"), gbuffer[TEXTURES], SURFACES)
    return scene, frame, gbuffer, read_texture(layers.positions), read_texture(layers.normals)


@pytest.mark.parametrize("name", SCENES)
def test_each_peeled_surface_lies_behind_the_one_before_wherever_it_exists(gl_ctx, name):
    scene, _, gbuffer, positions, normals = _peeled(name)
    assert positions.shape == (SURFACES, SIZE[1], SIZE[0], 4)
    first, covered_before, depth_before = gbuffer[DEPTH], gbuffer[COVERAGE], gbuffer[DEPTH]
    tolerance = 1e-5 * np.maximum(depth_before, scene_size(scene))
    for i in range(SURFACES):
        covered, depth = positions[i, ..., 3] > 0.5, normals[i, ..., 3]
        assert not (covered & ~covered_before).any(), f"surface {i + 1} where the one before has none"
        assert np.all(depth[covered] > first[covered]), f"surface {i + 1} in front of the G-buffer's"
        if facing(i + 1) == BACK:  # a solid's back: more than the tolerance behind its front
            assert np.all(depth[covered] > depth_before[covered] + tolerance[covered]), i + 1
        else:  # the next solid's front: no nearer than the tolerance in front of that back
            assert np.all(depth[covered] >= depth_before[covered] - tolerance[covered]), i + 1
        assert np.all(positions[i][~covered] == 0) and np.all(normals[i][~covered] == 0)
        covered_before, depth_before = covered, depth
        tolerance = 1e-5 * np.maximum(depth, scene_size(scene))
    backs = positions[0, ..., 3] > 0.5
    assert backs[gbuffer[COVERAGE]].mean() > 0.99, "every mesh is closed: a back behind nearly every front"
    assert (positions[1, ..., 3] > 0.5).mean() > 0.05, "a further solid's front behind some of the image"


@pytest.mark.parametrize("name", SCENES)
def test_the_first_back_and_the_next_front_are_where_embree_finds_them(gl_ctx, name):
    """From the G-buffer's point along the pixel's ray, Embree's next hit is the first solid's back; after it, a hit facing the eye is the next front."""
    scene, frame, gbuffer, positions, normals = _peeled(name)
    covered = gbuffer[COVERAGE]
    eye, forward = scene.camera.eye, scene.camera.forward
    start = gbuffer[POSITION][covered].astype(np.float64)
    direction = start - eye
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    step = 1e-5 * scene_size(scene)  # off the surface just hit (float32 points: 1e-6 off), past no edge a ray grazes
    for i in range(2):
        t, _, normal = frame.trace_scene.first_hit(start + step * direction, direction)
        hit = np.isfinite(t)
        start = start + (step + np.where(hit, t, 0.0))[:, None] * direction
        expected = (start - eye) @ forward
        peeled, depth = positions[i, ..., 3][covered] > 0.5, normals[i, ..., 3][covered]
        agrees = peeled & hit & (np.abs(depth - expected) <= AGREEMENT * expected)
        if i == 0:
            judged = hit  # inside a closed solid the next hit is its back
        else:
            judged = hit & (np.einsum("ij,ij->i", normal, direction) < 0.0) & (positions[0, ..., 3][covered] > 0.5)
        assert judged.mean() > (0.9 if i == 0 else 0.05), (i + 1, judged.mean())
        assert agrees[judged].mean() >= 0.995, (i + 1, agrees[judged].mean())  # as the G-buffer agrees with Embree (tests/test_truth.py)
        assert not (peeled & ~hit).any(), f"surface {i + 1} where Embree finds nothing behind"
