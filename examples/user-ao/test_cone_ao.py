"""The user-AO example: normal_cone_ao.glsl against the cosine AO truth it declares, from a test."""

from pathlib import Path

from hybrid.techniques import resolve
from hybrid.testing import assert_close_to_truth

HERE = Path(__file__).parent


def test_cone_ao_rmse_on_occluded_pixels_stays_under_its_bound():
    name = resolve([str(HERE / "normal_cone_ao.glsl")])[0]
    assert_close_to_truth(str(HERE / "scene.toml"), name, metric="rmse_occluded", max_error=0.3)
