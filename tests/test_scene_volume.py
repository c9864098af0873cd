"""The scene volume (hybrid.techniques.cone_tracing.scene_volume): the fast winding number signs the field as the exact one does; the default grid follows the thinnest caster within the memory budget."""

import re

import numpy as np
import pytest

from hybrid.scene.builtin import builtin_scene
from hybrid.techniques.cone_tracing import scene_volume as sv


@pytest.mark.parametrize("name", ["pillars", "thin-walls", "corner-room"])
def test_the_field_is_the_exact_winding_numbers_float_for_float(name):
    """The fast winding number's sign (Barill et al. 2018) with libigl's exact distance: the same float32 field as igl.signed_distance with the exact winding number."""
    import igl

    scene = builtin_scene(name)
    grid = sv.SceneGrid.over(scene.bounds(), 24)
    vertices, faces = scene.triangles()
    exact, *_ = igl.signed_distance(grid.centres(), np.asarray(vertices, np.float64), np.asarray(faces, np.int64), sign_type=igl.SIGNED_DISTANCE_TYPE_WINDING_NUMBER)
    field = sv.signed_distance_grid(vertices, faces, grid)
    assert (field < 0).any() and np.array_equal(field, exact.reshape(grid.dims[::-1]).astype(np.float32))


def test_pillars_default_grid_takes_four_cells_across_its_thinnest_pillar_with_the_ground_left_out():
    scene = builtin_scene("pillars")
    assert sv.thinnest_caster(scene.meshes) == ("pillar0", pytest.approx(0.8, rel=1e-6), "ground")  # the ground slab is 0.2 thick: the rest stand on it
    resolution, why = sv.default_resolution(scene.meshes, scene.bounds(), 96)
    assert resolution == 120 and sv.SceneGrid.over(scene.bounds(), resolution).cell == pytest.approx(0.8 / sv.CELLS_ACROSS_CASTER)
    assert why.startswith("grid 120 cells (cell 0.2): 4 cells across the thinnest caster, 'pillar0' (0.8") and "16 MiB memory budget" in why


def test_a_caster_too_thin_for_the_budget_gets_the_most_cells_the_budget_allows_and_no_more():
    scene = builtin_scene("thin-walls")  # a roof 0.0125 thick in a scene 12 long: 3840 cells would hold it
    resolution, why = sv.default_resolution(scene.meshes, scene.bounds(), 96)
    bounds = scene.bounds()
    assert sv.volume_bytes(sv.budget_dims(bounds, resolution)) <= sv.MEMORY_BUDGET < sv.volume_bytes(sv.budget_dims(bounds, resolution + 1))
    assert sv.budget_dims(bounds, resolution) == sv.SceneGrid.over(bounds, resolution).dims  # unscaled, the grid built is the one counted
    assert "the most the 16 MiB memory budget allows" in why and "'roof' (0.0125" in why


def test_big_casters_keep_the_floor_and_one_mesh_alone_is_its_own_caster():
    scene = builtin_scene("sphere-over-plane")  # a sphere of diameter 2 in a scene 10 wide: 20 cells would do
    resolution, why = sv.default_resolution(scene.meshes, scene.bounds(), 96)
    assert resolution == 96 and "never coarser than 96 cells" in why and "would take 20 cells" in why
    sphere = scene.meshes[1:]
    assert sv.thinnest_caster(sphere)[:2] == ("sphere", pytest.approx(2.0, rel=1e-3)) and sv.thinnest_caster(sphere)[2] is None


@pytest.mark.parametrize("scale", [1e-4, 1e4])
def test_the_default_grid_is_the_same_at_any_scale_and_its_lengths_scale(scale):
    for name in ("pillars", "thin-walls", "translucent-panes"):
        scene = builtin_scene(name)
        moved = scene.transformed(scale=scale)
        (r0, why0), (r1, why1) = (sv.default_resolution(s.meshes, s.bounds(), 96) for s in (scene, moved))
        lengths = [[float(v) for v in re.findall(r"\((\d[\d.e+-]*)[,)]", why)] for why in (why0, why1)]  # the cell and the caster's side
        assert r0 == r1 and lengths[1] == pytest.approx([v * scale for v in lengths[0]], rel=5e-3), (name, why0, why1)
