"""Shadow-map frusta: receivers land inside the map, texel sizes are what d assumes."""

import numpy as np

from hybrid.raster.light_space import FIT_MARGIN, fit_directional, fit_spot
from hybrid.scene.transforms import normalize


def test_directional_fit_puts_every_receiver_inside_the_map():
    rng = np.random.default_rng(0)
    receivers = rng.uniform(-5, 5, (500, 3)) * [1, 0, 1]
    bounds = (np.array([-6.0, -1, -6]), np.array([6.0, 3, 6]))
    frustum = fit_directional([-0.4, -1, -0.3], receivers, bounds, 512)
    uv = frustum.texel_coordinates(receivers)
    assert np.all((uv > 0) & (uv < 512))


def test_directional_texel_size_is_extent_over_resolution():
    receivers = np.array([[-2.0, 0, 0], [2.0, 0, 0]])
    bounds = (np.array([-3.0, -1, -3]), np.array([3.0, 1, 3]))
    frustum = fit_directional([0, -1, 0], receivers, bounds, 100)
    size = frustum.texel_world_size(np.zeros((1, 3)), np.array([0.0, 1, 0]))[0]
    assert np.isclose(size, 4.0 * (1 + 2 * FIT_MARGIN) / 100)
    # a step of one texel size across the map moves one texel
    u0 = frustum.texel_coordinates(np.array([[0.0, 0, 0]]))
    u1 = frustum.texel_coordinates(np.array([[size, 0, 0]]))
    assert np.isclose(np.abs(u1 - u0).max(), 1.0)


def test_spot_texel_world_size_is_its_solid_angle_root_times_distance():
    frustum = fit_spot(np.zeros(3), normalize(np.array([0.0, -1, 0])), 90.0, (np.full(3, -10.0), np.full(3, 10.0)), 200)
    on_axis = np.array([[0.0, -4.0, 0.0]])
    assert np.isclose(frustum.texel_world_size(on_axis, -on_axis)[0], 4.0 * 2.0 * np.tan(np.radians(45)) / 200)
    off_axis = np.array([[4.0, -4.0, 0.0]])  # 45 degrees off the axis
    expected = (2.0 / 200) * np.cos(np.radians(45)) ** 1.5 * np.sqrt(32.0)
    assert np.isclose(frustum.texel_world_size(off_axis, -off_axis)[0], expected)
