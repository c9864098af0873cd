"""EXR reports: layer naming, row order, metadata, NaN refused, inf kept."""

import numpy as np
import OpenEXR
import pytest

from hybrid.report.exr import read_exr, write_exr

H, W = 5, 7


def _layers():
    rng = np.random.default_rng(0)
    return {
        "shadow_map:sun.visibility": rng.random((H, W), dtype=np.float32),
        "gbuffer.position": rng.normal(size=(H, W, 3)).astype(np.float32),
        "shaded.image": rng.random((H, W, 3), dtype=np.float32),
        "overlay": rng.random((H, W, 4), dtype=np.float32),
    }


def test_round_trip_of_all_layer_kinds_and_metadata(tmp_path):
    path = tmp_path / "report.exr"
    layers = _layers()
    metadata = {"scene": "scenes/box.json", "options": '{"k": 2}', "empty": ""}
    write_exr(path, layers, metadata)

    read_layers, read_metadata = read_exr(path)
    assert read_metadata == metadata
    assert read_layers.keys() == layers.keys()
    for name, array in layers.items():
        assert read_layers[name].dtype == np.float32
        np.testing.assert_array_equal(read_layers[name], array)


def test_channel_names_and_format(tmp_path):
    path = tmp_path / "report.exr"
    write_exr(path, _layers(), {"scene": "box"})
    exr = OpenEXR.File(str(path), separate_channels=True)
    assert set(exr.channels()) == {
        "shadow_map:sun.visibility.Y",
        "gbuffer.position.X", "gbuffer.position.Y", "gbuffer.position.Z",
        "shaded.image.R", "shaded.image.G", "shaded.image.B",
        "overlay.R", "overlay.G", "overlay.B", "overlay.A",
    }
    header = exr.header()
    assert header["compression"] == OpenEXR.ZIP_COMPRESSION
    assert header["lineOrder"] == OpenEXR.INCREASING_Y
    assert header["hybrid/scene"] == "box"
    assert all(c.type() == OpenEXR.FLOAT for c in exr.channels().values())


def test_row_zero_is_the_top_row(tmp_path):
    path = tmp_path / "rows.exr"
    values = np.zeros((H, W), dtype=np.float32)
    values[0] = 1.0  # only the top row is lit
    write_exr(path, {"truth:sun.visibility": values}, {})
    pixels = OpenEXR.File(str(path), separate_channels=True).channels()["truth:sun.visibility.Y"].pixels
    np.testing.assert_array_equal(pixels[0], np.ones(W))
    np.testing.assert_array_equal(pixels[1:], 0.0)


def test_strided_views_are_written_correctly(tmp_path):
    path = tmp_path / "strided.exr"
    base = np.arange(H * W * 2, dtype=np.float32).reshape(H, W, 2)
    write_exr(path, {"view": base[..., 1], "flipped": base[::-1, :, 0]}, {})
    layers, _ = read_exr(path)
    np.testing.assert_array_equal(layers["view"], base[..., 1])
    np.testing.assert_array_equal(layers["flipped"], base[::-1, :, 0])


def test_nan_is_refused_naming_the_layer(tmp_path):
    path = tmp_path / "bad.exr"
    layers = _layers()
    layers["gbuffer.position"][2, 3, 1] = np.nan
    with pytest.raises(ValueError, match=r"gbuffer\.position"):
        write_exr(path, layers, {})
    assert not path.exists()


def test_inf_survives(tmp_path):
    path = tmp_path / "d.exr"
    d = np.ones((H, W), dtype=np.float32)
    d[1, 2] = np.inf
    write_exr(path, {"shadow_map:sun.d": d}, {})
    layers, _ = read_exr(path)
    np.testing.assert_array_equal(layers["shadow_map:sun.d"], d)


def test_layers_must_share_one_size(tmp_path):
    with pytest.raises(ValueError, match="b"):
        write_exr(tmp_path / "x.exr", {"a": np.zeros((2, 2)), "b": np.zeros((3, 2))}, {})


def test_unsupported_shape_is_refused(tmp_path):
    with pytest.raises(ValueError, match="two"):
        write_exr(tmp_path / "x.exr", {"two": np.zeros((2, 2, 2))}, {})


def test_metadata_must_be_strings(tmp_path):
    with pytest.raises(TypeError, match="seed"):
        write_exr(tmp_path / "x.exr", {"a": np.zeros((2, 2))}, {"seed": 0})
