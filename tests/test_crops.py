"""Crops of the largest error clusters: ranked by the error they hold, the map's own pixels enlarged by a whole zoom."""

import json

import numpy as np
from PIL import Image

from hybrid.report.crops import GAP_PX, crop_zoom, largest_clusters, save_crops_png


def test_clusters_are_ranked_by_the_error_they_hold_not_by_their_size():
    weight = np.zeros((40, 60))
    weight[5:7, 5:10] = 0.1  # 10 pixels, 1.0 in all
    weight[30, 40:43] = 0.9  # 3 pixels, 2.7 in all
    first, second = largest_clusters(weight)
    assert (first.pixels, second.pixels) == (3, 10)
    assert first.weight == np.float64(0.9) * 3
    assert first.box == (30, 31, 40, 43)


def test_diagonal_neighbours_are_one_cluster():
    weight = np.zeros((20, 20))
    weight[[3, 4, 5], [3, 4, 5]] = 1.0
    (cluster,) = largest_clusters(weight)
    assert cluster.pixels == 3


def test_a_window_holds_its_cluster_and_stays_inside_the_map():
    weight = np.zeros((30, 50))
    weight[0:2, 46:50] = 1.0  # in a corner: the window is shifted, not cut
    (cluster,) = largest_clusters(weight)
    y0, y1, x0, x1 = cluster.window
    assert 0 <= y0 and y1 <= 30 and 0 <= x0 and x1 <= 50
    assert y0 <= 0 and y1 >= 2 and x0 <= 46 and x1 >= 50
    assert y1 - y0 == x1 - x0 == 24


def test_the_first_crop_is_the_maps_window_pixel_for_pixel_at_its_zoom(tmp_path):
    rng = np.random.default_rng(3)
    rgb = np.round(rng.random((48, 64, 3)) * 255) / 255
    weight = np.zeros((48, 64))
    weight[20:23, 30:34] = 1.0
    path = tmp_path / "crops.png"
    (cluster,) = save_crops_png(path, rgb, weight, weighted=False)
    png = Image.open(path)
    assert json.loads(png.text["Crops"])[0]["window"] == list(cluster.window)
    y0, y1, x0, x1 = cluster.window
    zoom = crop_zoom(cluster.window)
    expected = np.round(rgb[y0:y1, x0:x1] * 255).astype(np.uint8).repeat(zoom, 0).repeat(zoom, 1)
    shown = np.asarray(png.convert("RGB"))[GAP_PX : GAP_PX + expected.shape[0], GAP_PX : GAP_PX + expected.shape[1]]
    np.testing.assert_array_equal(shown, expected)


def test_nothing_is_written_where_no_pixel_errs(tmp_path):
    path = tmp_path / "crops.png"
    assert save_crops_png(path, np.zeros((10, 10, 3)), np.zeros((10, 10)), weighted=True) == []
    assert not path.exists()
