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


# -- the maps' colours are matplotlib's, without matplotlib ------------------------------------------


@pytest.mark.parametrize("name", ["viridis", "RdBu_r", "Greys", "tab10"])
def test_each_lookup_table_is_matplotlibs_colormap_in_8_bits(name):
    import matplotlib

    from hybrid.report.colours import LUTS

    colormap = matplotlib.colormaps[name]
    np.testing.assert_array_equal(LUTS[name], np.round(colormap(np.arange(colormap.N))[:, :3] * 255))


def test_a_colour_is_read_as_matplotlib_reads_it():
    from matplotlib.colors import to_rgb

    from hybrid.compare import partial_shadow
    from hybrid.compare.ambient_occlusion import REGION_LABELS
    from hybrid.compare.error_classes import CLASS_LABELS
    from hybrid.report.colours import to_rgb8

    used = [colour for labels in (CLASS_LABELS, REGION_LABELS, partial_shadow.CLASS_LABELS) for _, colour in labels.values()]
    others = ["white", "black", "tab:red", "tab:grey", "0.6", "#abc", (0.2, 0.8, 0.2), (0.1, 0.2, 0.3, 0.5), "red", "C1", "xkcd:sky blue"]
    for colour in used + others:
        np.testing.assert_array_equal(to_rgb8(colour), np.round(np.array(to_rgb(colour)) * 255), err_msg=str(colour))
    with pytest.raises(ValueError):
        to_rgb8("not a colour")


def _matplotlib_heatmap(values, mask, *, log, vmin=None, vmax=None, center=None):
    """The heat map's pixels as the matplotlib drawing of them computed them (Normalize / LogNorm, viridis / RdBu_r, grey 0.6)."""
    import matplotlib
    import matplotlib.colors as mcolors

    shown = mask & np.isfinite(values) & ((values > 0) if log else True)
    data = values[shown]
    low = vmin if vmin is not None else (data.min() if data.size else 1.0)
    high = vmax if vmax is not None else (data.max() if data.size else 1.0)
    if high <= low:
        low, high = (low / 2, high * 2) if log else (low - 0.5, high + 0.5)
    if center is not None:
        if log:
            ratio = max(high / center, center / low)
            low, high = center / ratio, center * ratio
        else:
            half = max(high - center, center - low)
            low, high = center - half, center + half
    norm = mcolors.LogNorm(low, high) if log else mcolors.Normalize(low, high)
    rgb = np.empty((*values.shape, 3))
    rgb[:] = 0.6
    rgb[shown] = matplotlib.colormaps["viridis" if center is None else "RdBu_r"](norm(data))[..., :3]
    return np.round(rgb * 255).astype(np.uint8)


@pytest.mark.parametrize(
    "log, limits, center",
    [(True, {}, None), (True, {}, 1.0), (False, {}, None), (False, {}, 0.0), (False, {"vmin": 0.2, "vmax": 0.8}, None), (True, {"vmin": 0.5}, 1.0)],
)
def test_a_heat_maps_pixels_are_those_matplotlib_drew(tmp_path, log, limits, center):
    from PIL import Image

    rng = np.random.default_rng(5)
    values = rng.lognormal(0.0, 1.5, (H, W)) * (1 if log else rng.choice([-1, 1], (H, W)))
    values[0, :3] = [np.nan, np.inf, 0.0]
    mask = rng.random((H, W)) > 0.1
    path = tmp_path / "d.png"
    drawn = save_heatmap_png(path, values, mask, label="d", log=log, center=center, **limits)
    expected = _matplotlib_heatmap(values, mask, log=log, center=center, **limits)
    np.testing.assert_array_equal(drawn, expected)
    png = Image.open(path)
    zoom = int(png.text["Zoom"])
    np.testing.assert_array_equal(np.asarray(png.convert("RGB")), expected.repeat(zoom, axis=0).repeat(zoom, axis=1))


def test_a_maps_png_is_the_map_alone_with_its_legend_in_its_text(tmp_path):
    from PIL import Image

    from hybrid.report.previews import map_zoom, read_legend

    classes = np.zeros((H, W), dtype=np.int32)
    classes[:3] = 1
    classes[11] = 2  # outside the receivers: its count alone
    labels = {0: ("correct", "white"), 1: ("false shadow", "tab:red"), 2: ("not a receiver", "#303030"), 3: ("unused", "0.5")}
    save_class_map_png(tmp_path / "c.png", classes, labels, receivers=classes != 2)
    png = Image.open(tmp_path / "c.png")
    assert png.size == (W * map_zoom(W), H * map_zoom(W))
    legend = read_legend(png.text)
    receivers = H * W - W
    assert legend["title"] == f"share of {receivers} receivers"
    assert [entry["text"] for entry in legend["entries"]] == [
        f"correct: {100 * (receivers - 3 * W) / receivers:.2f} %, {receivers - 3 * W} px",
        f"false shadow: {100 * 3 * W / receivers:.2f} %, {3 * W} px",
        f"not a receiver: {W} px",
        "unused: 0.00 %, 0 px",
    ]
    assert [entry["colour"] for entry in legend["entries"]] == ["#ffffff", "#d62728", "#303030", "#808080"]

    values = np.geomspace(0.01, 10.0, H * W).reshape(H, W)
    save_heatmap_png(tmp_path / "d.png", values, np.ones((H, W), bool), label="d", center=1.0)
    bar = read_legend(Image.open(tmp_path / "d.png").text)
    assert (bar["label"], bar["scale"], bar["beyond"]) == ("d", "log", "neither")
    assert bar["low"] == pytest.approx(0.01) and bar["high"] == pytest.approx(100.0)  # symmetric in ratio about 1
    assert [text for _, text in bar["ticks"]] == ["0.01", "0.1", "1", "10", "100"]
    assert bar["ticks"][2][0] == pytest.approx(0.5)
    assert bar["colours"][0] == "#053061" and bar["colours"][-1] == "#67001f"  # RdBu_r's ends
    assert bar["grey"].startswith("grey: 0 px")
    save_heatmap_png(tmp_path / "e.png", values - 1.0, np.ones((H, W), bool), label="AO error", log=False, vmin=-1.0, vmax=1.0, center=0.0)
    bar = read_legend(Image.open(tmp_path / "e.png").text)
    assert (bar["scale"], bar["beyond"], bar["low"], bar["high"]) == ("linear", "max", -1.0, 1.0)  # errors up to 9 lie above the given scale


def test_colour_bar_ticks_are_round_values_inside_the_bar():
    from hybrid.report.previews import colour_bar_ticks

    ticks = colour_bar_ticks(-0.5, 0.5, log=False)
    assert [text for _, text in ticks] == ["\u22120.4", "\u22120.2", "0", "0.2", "0.4"]  # minus signs, as matplotlib writes them
    assert [position for position, _ in ticks] == pytest.approx([0.1, 0.3, 0.5, 0.7, 0.9])
    assert [text for _, text in colour_bar_ticks(0.2, 0.8, log=False)] == ["0.2", "0.4", "0.6", "0.8"]
    assert [text for _, text in colour_bar_ticks(0.01, 100.0, log=True)] == ["0.01", "0.1", "1", "10", "100"]
    assert [text for _, text in colour_bar_ticks(0.3, 3.0, log=True)] == ["0.5", "1", "2"]  # under two decades: 1, 2 and 5 times them
    assert [text for _, text in colour_bar_ticks(1e-6, 1e3, log=True)] == ["1e\u22126", "0.0001", "0.01", "1", "100"]  # every other decade
    for low, high, log in [(0.0, 1.0, False), (1e-3, 7.0, True), (-3.7, 12.1, False), (0.81, 0.82, True)]:
        ticks = colour_bar_ticks(low, high, log)
        assert ticks and all(0.0 <= position <= 1.0 for position, _ in ticks)


def test_drawing_every_kind_of_map_and_its_crops_imports_no_matplotlib(tmp_path):
    import subprocess
    import sys

    code = f"""
import sys
import numpy as np
from hybrid.report.previews import save_class_map_png, save_heatmap_png, save_image_png
from hybrid.report.crops import save_crops_png
from hybrid.report.write import _count_label, _splits
from hybrid.compare.error_classes import CLASS_LABELS
folder = {str(tmp_path)!r}
values = np.linspace(-1, 1, 48 * 64).reshape(48, 64)
rgb = save_heatmap_png(folder + "/e.png", values, np.ones(values.shape, bool), label="e", log=False, center=0.0)
save_heatmap_png(folder + "/d.png", np.abs(values) + 0.1, np.ones(values.shape, bool), label="d", center=1.0)
save_class_map_png(folder + "/c.png", (values > 0).astype(int) + 1, CLASS_LABELS)
save_image_png(folder + "/i.png", np.zeros((48, 64, 3)))
assert save_crops_png(folder + "/x.png", rgb, np.abs(values) > 0.9, weighted=True)
_count_label(3)
_splits(__import__("pathlib").Path(folder) / "s.png", "pssm:sun.split", np.where(values > 0, 1.0, 0.0), {{}}, np.ones(values.shape, bool))
print(sorted(m for m in sys.modules if m.split(".")[0] == "matplotlib"))
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


def test_an_images_8_bit_codes_are_the_srgb_formulas_at_every_step_and_between():
    from hybrid.report.previews import _srgb_tables, srgb8

    steps = np.unique(_srgb_tables()[1][np.isfinite(_srgb_tables()[1])])
    assert len(steps) == 255  # where each code 1 .. 255 begins
    around = np.concatenate([np.nextafter(steps, -1.0), steps, np.nextafter(steps, 2.0)])
    rng = np.random.default_rng(11)
    values = np.concatenate([around, rng.random(10**6), np.linspace(0.0, 1.0, 2**20 + 1), rng.random(10**5) * 0.005, [-1.0, 2.0, np.inf]])
    formula = np.round(linear_to_srgb(np.clip(values, 0.0, 1.0)) * 255.0).astype(np.uint8)
    np.testing.assert_array_equal(srgb8(values), formula)
    assert srgb8(values.reshape(-1, 1)).shape == (len(values), 1)
