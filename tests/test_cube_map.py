"""The cube shadow map of a point light (hybrid.techniques.shadow_maps.cube_map)."""


import numpy as np
import pytest

from hybrid.core import names
from hybrid.raster.light_space import CUBE_FACES, fit_cube


def _face(directions):
    """The face of each direction's largest component, numbered as CUBE_FACES."""
    axis = np.abs(directions).argmax(axis=1)
    return 2 * axis + (directions[np.arange(len(directions)), axis] < 0)


def test_each_direction_falls_inside_the_face_of_its_largest_component():
    rng = np.random.default_rng(4)
    light = np.array([0.5, 2.0, -1.0])
    points = light + rng.normal(size=(2000, 3)) * rng.uniform(0.1, 5.0, size=(2000, 1))
    faces = fit_cube(light, (light - 10, light + 10), 256)
    chosen = _face(points - light)
    for index, frustum in enumerate(faces):
        texel = frustum.texel_coordinates(points[chosen == index])
        assert np.all((texel >= 0) & (texel <= 256)), index
    assert set(chosen) == set(range(len(CUBE_FACES)))


@pytest.mark.gl
def test_the_lookup_picks_the_face_the_direction_names_and_stays_within_one_percent_of_the_truth(run_scene):
    analysis = run_scene("point-room", (96, 72), cube_map={})
    metrics = analysis.document["results"]["cube_map:bulb"]["metrics"]
    assert metrics["misclassified"] < 0.01
    for key in ("near_map_edge", "misclassified_near_map_edge", "misclassified_away_from_map_edge"):
        assert key in metrics  # the seams are reported apart
    from hybrid.scene.builtin import builtin_scene
    from hybrid.truth.receivers import receivers

    scene = builtin_scene("point-room").with_resolution(96, 72)
    layers = analysis.layers
    mask = receivers(scene.light("bulb"), layers[names.POSITION], layers[names.COVERAGE] > 0.5, layers[names.NORMAL])
    split = layers[names.resource("cube_map", "split", "bulb")][mask]
    expected = _face(layers[names.POSITION][mask].astype(np.float64) - scene.light("bulb").position)
    assert np.mean(split == expected) > 0.999  # float32 ties on a face's diagonal may go either way


@pytest.mark.gl
def test_a_cube_map_is_offered_for_point_lights_only(run_scene):
    from hybrid.core.errors import HybridError

    with pytest.raises(HybridError, match="supports point lights"):
        run_scene("spot-room", (32, 24), cube_map={})
