"""EXR reports: layer naming other tools split, HALF where exact, default RGB and Z, row order, metadata, NaN refused, inf kept."""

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
        if name.endswith("image"):  # images are stored as HALF: 11 significant bits
            np.testing.assert_allclose(read_layers[name], array, rtol=2**-11)
        else:
            np.testing.assert_array_equal(read_layers[name], array)


def test_channel_names_split_into_layer_pass_channel_without_a_colon(tmp_path):
    path = tmp_path / "report.exr"
    layers = {**_layers(), "truth.ao.cosine.stderr": np.zeros((H, W), np.float32)}
    write_exr(path, layers, {"scene": "box"})
    exr = OpenEXR.File(str(path), separate_channels=True)
    assert set(exr.channels()) == {
        "shadow_map-sun.visibility.Y",
        "gbuffer.position.X", "gbuffer.position.Y", "gbuffer.position.Z",
        "shaded.image.R", "shaded.image.G", "shaded.image.B",
        "overlay.R", "overlay.G", "overlay.B", "overlay.A",
        "truth_ao_cosine.stderr.Y",
    }  # fmt: skip
    assert not any(":" in name for name in exr.channels())
    header = exr.header()
    assert header["compression"] == OpenEXR.ZIP_COMPRESSION
    assert header["lineOrder"] == OpenEXR.INCREASING_Y
    assert header["hybrid/scene"] == "box"


def test_images_and_exactly_representable_layers_are_half_the_rest_float(tmp_path):
    path = tmp_path / "report.exr"
    codes = np.arange(H * W, dtype=np.float32).reshape(H, W) % 7
    write_exr(path, {**_layers(), "shadow_map:sun.error_class": codes, "mask": (codes > 3).astype(np.float32)}, {})
    types = {name: c.type() for name, c in OpenEXR.File(str(path), separate_channels=True).channels().items()}
    half = {name for name, t in types.items() if t == OpenEXR.HALF}
    assert half == {"shaded.image.R", "shaded.image.G", "shaded.image.B", "shadow_map-sun.error_class.Y", "mask.Y"}
    layers, _ = read_exr(path)
    np.testing.assert_array_equal(layers["shadow_map:sun.error_class"], codes)  # no precision lost


def test_a_default_rgb_a_z_depth_and_camera_matrices_for_other_tools(tmp_path):
    path = tmp_path / "report.exr"
    layers = {**_layers(), "gbuffer.depth": np.linspace(0.5, 50.0, H * W, dtype=np.float32).reshape(H, W)}
    view = np.arange(16, dtype=np.float64).reshape(4, 4)
    write_exr(path, layers, {}, rgb="shaded.image", depth="gbuffer.depth", matrices={"worldToCamera": view, "worldToNDC": 2 * view})
    exr = OpenEXR.File(str(path), separate_channels=True)
    channels = exr.channels()
    assert {"R", "G", "B", "Z"} <= set(channels) and "gbuffer.depth.Y" not in channels
    np.testing.assert_array_equal(channels["Z"].pixels, layers["gbuffer.depth"])
    np.testing.assert_array_equal(exr.header()["worldToCamera"], view.T)  # Imath: row vectors
    read, _ = read_exr(path)
    assert read.keys() == layers.keys()  # the default RGB is a copy, Z is gbuffer.depth again
    np.testing.assert_array_equal(read["gbuffer.depth"], layers["gbuffer.depth"])


def test_an_independent_reader_sees_the_default_rgb_the_depth_and_every_layer(tmp_path):
    oiio = pytest.importorskip("OpenImageIO")
    path = tmp_path / "report.exr"
    layers = {**_layers(), "gbuffer.depth": np.full((H, W), 3.0, np.float32)}
    write_exr(path, layers, {"options": "{}"}, rgb="shaded.image", depth="gbuffer.depth", matrices={"worldToCamera": np.eye(4), "worldToNDC": np.eye(4)})
    image = oiio.ImageInput.open(str(path))
    spec = image.spec()
    pixels = image.read_image("float")
    image.close()
    names = list(spec.channelnames)
    assert names[:3] == ["R", "G", "B"] and spec.z_channel == names.index("Z")
    np.testing.assert_allclose(pixels[..., :3], layers["shaded.image"], rtol=2**-11)
    np.testing.assert_array_equal(pixels[..., spec.z_channel], 3.0)
    for layer in ("shadow_map-sun.visibility", "gbuffer.position", "shaded.image", "overlay"):
        assert any(name.startswith(layer + ".") for name in names), layer
    assert len(spec.getattribute("worldtocamera")) == 16


def test_row_zero_is_the_top_row(tmp_path):
    path = tmp_path / "rows.exr"
    values = np.zeros((H, W), dtype=np.float32)
    values[0] = 1.0  # only the top row is lit
    write_exr(path, {"truth:sun.visibility": values}, {})
    pixels = OpenEXR.File(str(path), separate_channels=True).channels()["truth-sun.visibility.Y"].pixels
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


def test_a_file_cut_short_is_one_error_saying_why_and_openexr_prints_nothing(tmp_path, capfd):
    path = tmp_path / "report.exr"
    write_exr(path, _layers(), {})
    data = path.read_bytes()
    cut = tmp_path / "cut.exr"
    cut.write_bytes(data[: len(data) - len(data) // 10])  # the header whole, the last scanlines gone
    with pytest.raises(ValueError, match="corrupt|Unable|Invalid") as caught:
        read_exr(cut)
    assert "\n" not in str(caught.value)
    printed = capfd.readouterr()
    assert printed.out == "" and printed.err == "", printed  # OpenEXR's core (stderr) and binding (stdout) said nothing
