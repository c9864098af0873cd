"""PNG previews: exact size for images, valid files for maps, masked NaN/inf harmless."""

import numpy as np
import pytest
from matplotlib.image import imread

from hybrid.report.previews import linear_to_srgb, save_class_map_png, save_heatmap_png, save_image_png

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
H, W = 12, 20


def _assert_png(path):
    assert path.read_bytes().startswith(PNG_SIGNATURE)
    assert imread(path).ndim == 3


def test_image_png_has_the_image_size_and_srgb_encoding(tmp_path):
    path = tmp_path / "image.png"
    rgb = np.zeros((H, W, 3))
    rgb[0, 0] = [1.0, 0.5, 2.0]  # above 1 is clipped
    save_image_png(path, rgb)
    pixels = imread(path)
    assert pixels.shape[:2] == (H, W)
    np.testing.assert_allclose(pixels[0, 0, :3], [1.0, np.round(linear_to_srgb(0.5) * 255) / 255, 1.0])
    assert pixels[1, 1, :3].tolist() == [0.0, 0.0, 0.0]


def test_image_png_refuses_nan(tmp_path):
    rgb = np.zeros((H, W, 3))
    rgb[3, 4, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        save_image_png(tmp_path / "image.png", rgb)


def test_srgb_transfer_end_points():
    np.testing.assert_allclose(linear_to_srgb(np.array([0.0, 1.0])), [0.0, 1.0])
    assert linear_to_srgb(np.array(0.18)) == pytest.approx(0.4613, abs=1e-4)


def test_error_class_png(tmp_path):
    path = tmp_path / "error_class.png"
    classes = np.zeros((H, W), dtype=np.int32)
    classes[:3] = 1
    classes[5, 5] = 3
    labels = {
        0: ("correct", "white"),
        1: ("false shadow (edge)", "tab:red"),
        2: ("false light (edge)", "tab:blue"),
        3: ("false light (bias)", (0.2, 0.8, 0.2)),
    }
    save_class_map_png(path, classes, labels)
    _assert_png(path)


def test_a_maps_pixels_fill_the_pngs_corner_unresampled_at_a_whole_zoom(tmp_path):
    from matplotlib.colors import to_rgb
    from PIL import Image

    from hybrid.report.previews import map_zoom

    rng = np.random.default_rng(1)
    classes = rng.integers(0, 3, size=(H, W))
    labels = {0: ("a", "white"), 1: ("b", "tab:red"), 2: ("c", (0.2, 0.8, 0.2))}
    path = tmp_path / "e.png"
    save_class_map_png(path, classes, labels, receivers=classes > 0)
    png = Image.open(path)
    zoom = int(png.text["Zoom"])
    assert zoom == map_zoom(W) > 1
    corner = np.asarray(png.convert("RGB"))[: H * zoom, : W * zoom]
    colours = np.round(np.array([to_rgb(labels[c][1]) for c in range(3)]) * 255).astype(np.uint8)
    np.testing.assert_array_equal(corner, colours[classes].repeat(zoom, axis=0).repeat(zoom, axis=1))


def test_error_class_png_refuses_unlabelled_class(tmp_path):
    classes = np.full((H, W), 7)
    with pytest.raises(ValueError, match="7"):
        save_class_map_png(tmp_path / "e.png", classes, {0: ("correct", "white")})


@pytest.mark.parametrize("center", [None, 1.0])
@pytest.mark.parametrize("log", [True, False])
def test_heatmap_with_masked_nan_and_inf(tmp_path, log, center):
    path = tmp_path / "d.png"
    values = np.geomspace(0.1, 10.0, H * W).reshape(H, W)
    mask = np.ones((H, W), dtype=bool)
    mask[0] = False
    values[0, 0] = np.nan
    values[0, 1] = np.inf
    values[4, 4] = np.inf  # inside the mask: shown grey as well
    save_heatmap_png(path, values, mask, label="d", log=log, center=center)
    _assert_png(path)


def test_heatmap_with_nothing_to_show(tmp_path):
    path = tmp_path / "empty.png"
    save_heatmap_png(path, np.full((H, W), np.inf), np.zeros((H, W), dtype=bool), label="d", center=1.0)
    _assert_png(path)


def test_heatmap_with_given_limits(tmp_path):
    path = tmp_path / "ao.png"
    values = np.linspace(0.0, 1.0, H * W).reshape(H, W)
    save_heatmap_png(path, values, np.ones((H, W), bool), label="AO", log=False, vmin=0.2, vmax=0.8)
    _assert_png(path)
