"""The report's previews of cascades, shadow-volume counts, AO regions and error clusters hold the layers' own pixels."""

import json

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image
from typer.testing import CliRunner

from hybrid.cli import app
from hybrid.compare.ambient_occlusion import HALO, HALO_OCCLUDED, REGION_LABELS
from hybrid.compare.error_classes import MISCLASSIFIED
from hybrid.report.exr import read_exr

W, H = 160, 120


@pytest.fixture(scope="module")
def report(tmp_path_factory, gl_ctx):
    """pillars with PSSM, shadow volumes and SSAO at 160x120: (folder, layers, metrics.json)."""
    out = tmp_path_factory.mktemp("write")
    done = CliRunner().invoke(app, ["analyze", "pillars", "-t", "pssm", "-t", "shadow_volume", "-t", "ssao", "--resolution", f"{W}x{H}", "--repeats", "0", "-q", "--out", str(out)])
    assert done.exit_code == 0, done.output or repr(done.exception)
    layers, _ = read_exr(out / "report.exr")
    return out, layers, json.loads((out / "metrics.json").read_text())


def _map(path):
    """The map part of a preview PNG (its top-left corner), at one pixel per map pixel."""
    png = Image.open(path)
    zoom = int(png.text["Zoom"])
    return np.asarray(png.convert("RGB"))[: H * zoom : zoom, : W * zoom : zoom]


def _is(pixels, colour):
    return np.all(pixels == np.round(np.array(to_rgb(colour)) * 255).astype(np.uint8), axis=-1)


@pytest.mark.gl
def test_the_cascade_map_shows_each_covered_pixel_in_the_colour_of_the_split_it_reads(report):
    import matplotlib

    out, layers, _ = report
    split, covered = np.round(layers["pssm:sun.split"]).astype(int), layers["gbuffer.coverage"] > 0.5
    pixels = _map(out / "pssm-sun.split.png")
    for k in np.unique(split[covered]):
        assert np.array_equal(_is(pixels, matplotlib.colormaps["tab10"](k)[:3]), covered & (split == k)), k


@pytest.mark.gl
def test_the_shadow_volume_count_map_shades_exactly_the_pixels_inside_a_volume(report):
    out, layers, _ = report
    count, covered = np.round(layers["shadow_volume:sun.count"]).astype(int), layers["gbuffer.coverage"] > 0.5
    lit = _is(_map(out / "shadow_volume-sun.count.png"), "#d9d9d9")
    assert np.array_equal(lit, covered & (count == 0))
    assert (covered & (count > 0)).any()


@pytest.mark.gl
def test_the_ao_region_map_holds_the_halo_share_metrics_json_reports(report):
    out, layers, metrics = report
    pixels = _map(out / "ssao.regions.png")
    halo = _is(pixels, REGION_LABELS[HALO][1]) | _is(pixels, REGION_LABELS[HALO_OCCLUDED][1])
    compared = (layers["gbuffer.coverage"] > 0.5) & (layers["gbuffer.primary_agreement"] > 0.5)
    assert halo.sum() / compared.sum() == pytest.approx(metrics["results"]["ssao"]["metrics"]["halo_fraction"], abs=1e-12)


@pytest.mark.gl
def test_the_crops_enlarge_the_largest_cluster_of_misclassified_pixels(report):
    out, layers, metrics = report
    crops = json.loads(Image.open(out / "pssm-sun.crops.png").text["Crops"])
    assert 1 <= len(crops) <= 3
    sizes = [c["pixels"] for c in crops]
    assert sizes == sorted(sizes, reverse=True)
    assert sum(sizes) <= metrics["results"]["pssm:sun"]["metrics"]["misclassified_pixels"]
    y0, y1, x0, x1 = crops[0]["box"]
    classes = layers["pssm:sun.error_class"][y0:y1, x0:x1]
    assert np.isin(np.round(classes), MISCLASSIFIED).sum() >= sizes[0]  # the box holds its cluster
