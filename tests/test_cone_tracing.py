"""Cone tracing in a scene approximation: the distance field is exact at cell centres, error falls with the grid."""

from dataclasses import replace

import numpy as np
from conftest import traced_ao_definitions
import pytest
import trimesh

from hybrid.pipeline.analysis import build_graph, select_techniques
from hybrid.scene.builtin import builtin_scene
from hybrid.techniques.cone_tracing.scene_volume import SceneGrid, opacity, signed_distance_grid
from hybrid.techniques.cone_tracing.voxel_cones import cone_directions


def test_the_distance_field_of_a_sphere_is_its_exact_distance_at_every_cell_centre():
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    grid = SceneGrid.over(([-1.5] * 3, [1.5] * 3), 24)
    sdf = signed_distance_grid(sphere.vertices, sphere.faces, grid)
    exact = (np.linalg.norm(grid.centres(), axis=1) - 1.0).reshape(grid.dims[::-1])
    np.testing.assert_allclose(sdf, exact, atol=2e-3)  # the icosphere's own deviation from the sphere
    assert (sdf < 0).sum() == (exact < 0).sum()  # the sign: inside is negative


def test_voxel_opacity_is_one_inside_and_zero_half_a_cell_out():
    sdf = np.array([-1.0, -0.5, 0.0, 0.25, 0.5, 2.0], dtype=np.float32)
    np.testing.assert_allclose(opacity(sdf, 1.0), [1.0, 1.0, 0.5, 0.25, 0.0, 0.0])


def test_cone_axes_are_unit_and_cosine_distributed():
    axes = cone_directions(256)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=1), 1.0, rtol=1e-6)
    assert abs(np.mean(axes[:, 2]) - 2.0 / 3.0) < 0.01  # E[cos theta] = 2/3 under the cosine density


def test_techniques_of_one_grid_share_one_volume_whose_build_is_setup():
    scene = replace(builtin_scene("corner-room").with_resolution(32, 24), techniques=("df_ao", "voxel_ao", "df_shadow"))
    graph = build_graph(scene, select_techniques(scene, {"df_shadow": {"grid": 96}}))  # df_shadow's own default follows the slats (tests/test_distance_field.py)
    volumes = [name for name in graph.passes if name.startswith("volume.")]
    assert volumes == ["volume.r96.grid"]
    assert graph.passes[volumes[0]].accounting.is_setup and graph.passes[volumes[0]].accounting.reusable
    assert "truth.ao.cosine" in traced_ao_definitions(graph)  # df_ao and voxel_ao declare the cosine AO


@pytest.fixture(scope="module")
def by_grid(gl_ctx):
    from conftest import run_with

    out = {}
    for grid in (16, 32, 64):
        shadow = run_with("sphere-over-plane", (160, 120), {"df_shadow": {"grid": grid, "sun_angle": 0.0}})
        ao = run_with("corner-room", (96, 72), {"df_ao": {"grid": grid}})
        out[grid] = (shadow["df_shadow:sun"]["metrics"]["misclassified"], ao["df_ao"]["metrics"]["rmse"])
    return out


def test_distance_field_shadow_error_falls_as_the_grid_refines(by_grid):
    errors = [by_grid[g][0] for g in (16, 32, 64)]
    assert errors[0] > errors[1] > errors[2], errors


def test_distance_field_ao_error_falls_as_the_grid_refines(by_grid):
    errors = [by_grid[g][1] for g in (16, 32, 64)]
    assert errors[0] > errors[1] >= errors[2] * 0.98, errors  # toward the estimator's own floor


def test_distance_field_shadows_of_an_area_light_are_soft_results(run_techniques):
    results = run_techniques("spheres-under-area-light", (96, 72), {"df_shadow": {"grid": 48}, "pcss": {}}).document["results"]
    assert "rmse_penumbra" in results["df_shadow:disk"]["metrics"] and "rmse_penumbra" in results["pcss:disk"]["metrics"]


def test_a_roof_a_tenth_of_a_cell_thick_leaks_light_into_the_distance_field_shadow_and_not_into_a_shadow_map(run_techniques):
    results = run_techniques("thin-walls", (96, 72), {"df_shadow": {}, "shadow_map": {}}).document["results"]
    leak, raster = (results[f"{name}:sun"]["metrics"]["false_light"] for name in ("df_shadow", "shadow_map"))
    assert leak > 0.05 and leak > 20 * raster, (leak, raster)  # the shed's shadowed wall reads lit through its roof
