"""The translucent-shadow truth (reference.transmittance): products over crossings, agreement with the hard-shadow truth, bad input."""

import numpy as np
import pytest
import trimesh

from reference import TraceScene, directional_visibility, point_visibility, transmittance

UP = np.array([0.0, 1.0, 0.0])


def _panes(heights_and_opacity, shift=0.0):
    """Thin closed slabs 2 x 0.1 x 2 at the given heights (each shifted in x by ``shift`` per step), over an opaque ground slab."""
    ground = trimesh.creation.box(extents=(10.0, 0.1, 10.0))
    ground.apply_translation((0.0, -0.05, 0.0))
    meshes, alpha = [ground], [np.ones(len(ground.faces))]
    for i, (y, a) in enumerate(heights_and_opacity):
        pane = trimesh.creation.box(extents=(2.0, 0.1, 2.0))
        pane.apply_translation((i * shift, y, 0.0))
        meshes.append(pane)
        alpha.append(np.full(len(pane.faces), a))
    mesh = trimesh.util.concatenate(meshes)
    return TraceScene(mesh.vertices, mesh.faces), np.concatenate(alpha)


def test_each_crossed_surface_keeps_one_minus_its_opacity():
    scene, alpha = _panes([(1.0, 0.3), (2.0, 0.5)], shift=0.5)
    points = np.array([[-0.8, 0.0, 0.0], [0.0, 0.0, 0.0], [1.3, 0.0, 0.0], [3.0, 0.0, 0.0]])
    kept = transmittance(scene, points, UP, alpha, to_light=UP)
    # under the low pane only, under both, under the high one only, under neither; two surfaces a slab
    np.testing.assert_allclose(kept, [0.7**2, 0.7**2 * 0.5**2, 0.5**2, 1.0], rtol=1e-12)


def test_a_point_lights_segment_ends_at_the_light():
    scene, alpha = _panes([(1.0, 0.3), (2.0, 0.5)])
    kept = transmittance(scene, [[0.0, 0.0, 0.0]], UP, alpha, light_position=[0.0, 1.5, 0.0])
    np.testing.assert_allclose(kept, [0.7**2], rtol=1e-12)  # the pane above the light casts nothing


def test_a_surface_of_opacity_zero_casts_nothing_and_an_opaque_one_everything():
    scene, alpha = _panes([(1.0, 0.0), (2.0, 1.0)], shift=3.0)
    kept = transmittance(scene, [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]], UP, alpha, to_light=UP)
    np.testing.assert_array_equal(kept, [1.0, 0.0])


def test_with_every_caster_opaque_it_is_the_hard_shadow_truth():
    from hybrid.scene.builtin import builtin_scene

    scene = builtin_scene("pillars")
    vertices, faces = scene.triangles()
    trace = TraceScene(vertices, faces)
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-10, 10, 4000), np.zeros(4000), rng.uniform(-10, 6, 4000)]).astype(np.float32)
    opaque = np.ones(len(faces))
    sun = -scene.lights[0].direction
    np.testing.assert_array_equal(transmittance(trace, points, UP, opaque, to_light=sun), directional_visibility(trace, points, UP, sun))
    bulb = [0.0, 6.0, -2.0]
    np.testing.assert_array_equal(transmittance(trace, points, UP, opaque, light_position=bulb), point_visibility(trace, points, UP, bulb))


def test_a_ray_that_crosses_more_surfaces_than_allowed_is_an_error_not_a_cut():
    scene, alpha = _panes([(1.0 + 0.3 * i, 0.1) for i in range(5)])  # ten surfaces
    with pytest.raises(ValueError, match="crossed more than 4 surfaces"):
        transmittance(scene, [[0.0, 0.0, 0.0]], UP, alpha, to_light=UP, max_crossings=4)
    np.testing.assert_allclose(transmittance(scene, [[0.0, 0.0, 0.0]], UP, alpha, to_light=UP, max_crossings=10), [0.9**10], rtol=1e-12)


@pytest.mark.parametrize(
    ("opacity", "lights", "message"),
    [
        ("short", {"to_light": UP}, "one value per triangle"),
        ("nan", {"to_light": UP}, r"\[0, 1\]"),
        ("above one", {"to_light": UP}, r"\[0, 1\]"),
        ("ok", {}, "exactly one"),
        ("ok", {"to_light": UP, "light_position": UP}, "exactly one"),
        ("ok", {"to_light": [0.0, 0.0, 0.0]}, "non-zero"),
    ],
)
def test_bad_input_is_one_clear_error(opacity, lights, message):
    scene, alpha = _panes([(1.0, 0.5)])
    alpha = {"short": alpha[:-1], "nan": np.where(alpha < 1, np.nan, alpha), "above one": alpha + 0.5, "ok": alpha}[opacity]
    with pytest.raises(ValueError, match=message):
        transmittance(scene, [[0.0, 0.0, 0.0]], UP, alpha, **lights)
