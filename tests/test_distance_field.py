"""df_shadow (hybrid.techniques.cone_tracing.distance_field): its grid follows the scene where no option gives it, says so, and declares the field it marched."""

from dataclasses import replace

import pytest

from hybrid.core.graph import plan
from hybrid.core.results import HardShadow, SoftShadow
from hybrid.pipeline.analysis import build_graph, select_techniques
from hybrid.scene.builtin import builtin_scene
from hybrid.techniques.cone_tracing.distance_field import DFShadowOptions, DFShadowTechnique
from hybrid.techniques.cone_tracing.scene_volume import SceneGrid


def _graph(name, options=None):
    scene = replace(builtin_scene(name), techniques=("df_shadow",))
    return scene, build_graph(scene, select_techniques(scene, {"df_shadow": options or {}}))


def test_left_at_0_the_grid_is_the_scenes_and_the_trace_says_where_it_came_from():
    scene, graph = _graph("pillars")
    assert "volume.r120.grid" in graph.passes  # four cells across the 0.8-wide pillars over a side of 24
    derived = plan(list(graph.passes.values()), graph.requested).derived()
    (line,) = [line for line in derived if line.startswith("df_shadow:sun.trace: ")]
    assert "grid 120 cells (cell 0.2): 4 cells across the thinnest caster, 'pillar0'" in line
    (result,) = DFShadowTechnique().results(scene)
    assert isinstance(result, HardShadow) and result.field_cell == pytest.approx(SceneGrid.over(scene.bounds(), 120).cell)


def test_a_grid_given_as_an_option_wins_and_nothing_is_derived_for_it():
    scene, graph = _graph("pillars", {"grid": 48})
    assert "volume.r48.grid" in graph.passes and not any(name.startswith("volume.r120") for name in graph.passes)
    assert graph.passes["df_shadow:sun.trace"].derived == ()
    (result,) = select_techniques(scene, {"df_shadow": {"grid": 48}})["df_shadow"].results(scene)
    assert result.field_cell == pytest.approx(24.0 / 48)


def test_an_area_lights_soft_result_has_no_march_to_explain():
    scene, graph = _graph("spheres-under-area-light", {"grid": 16})
    (result,) = DFShadowTechnique(DFShadowOptions(grid=16)).results(scene)
    assert isinstance(result, SoftShadow) and not any(name.endswith(".march") for name in graph.passes)


@pytest.mark.parametrize("grid", [2, 3, 513, -1])
def test_a_grid_is_0_or_4_to_512(grid):
    with pytest.raises(ValueError, match="grid must be 0"):
        DFShadowOptions(grid=grid)
