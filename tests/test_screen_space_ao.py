"""SSAO, HBAO and GTAO against their matched ray-traced truths, and the AO comparison itself.

The GL tests run the three techniques on tiny images (96 x 72) of the
built-in scene corner-room and of an open plane; the comparison's pieces
(definitions, the halo region, the unresolved rule, the noise tile, the SSAO
kernel) are checked without GL. Multi-layer AO (``layers``, Bavoil & Sainz
2009) is held to the images of before at one layer, bit for bit, and at two
to lower the error on screened-corner, whose posts hide the crease's
occluders, without raising it on corner-room.
"""

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from hybrid.compare.ambient_occlusion import HaloRegionPass
from hybrid.core.names import AO_TRUTH as CLASSIC_TRUTH
from hybrid.pipeline.analysis import Settings, analyze, build_graph, select_techniques
from hybrid.core.results import Definition
from hybrid.truth.ambient_occlusion import AOTruthPass, TruthSampling
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.scene_file import scene_from_dict
from hybrid.techniques.screen_space_ao.family import NOISE_SIZE, noise_tile
from hybrid.techniques import TECHNIQUES
from hybrid.techniques.screen_space_ao.ssao import SSAOOptions, kernel

AO_TECHNIQUES = ("ssao", "hbao", "gtao")
SMALL = (96, 72)
# Each technique's own truth, by its definition.
OWN_TRUTH = {"ssao": "truth.ao.uniform-quadratic", "hbao": "truth.ao.uniform-quadratic", "gtao": "truth.ao.cosine"}
COMPARISON_METRICS = (
    "mae", "rmse", "mean_error", "mae_interval", "rmse_interval", "mae_occluded", "rmse_occluded",
    "mae_halo", "rmse_halo", "mae_interior", "rmse_interior", "occluded_fraction", "excluded_primary_disagreement",
    "mae_classic", "rmse_classic", "definitional_bias_mae", "definitional_bias_rmse",
    "definitional_bias_mean_error", "ssim", "flip", "halo_fraction", "unresolved_fraction", "truth_stderr_rms",
)  # fmt: skip


# A truth fine enough that the techniques' errors are resolved (not within 2x its noise).
FINE_TRUTH = TruthSampling(tolerance=0.012, max_samples=2048)


def _ao_only(scene, seed=0, **overrides):
    scene = replace(scene, techniques=AO_TECHNIQUES)
    techniques = select_techniques(scene, overrides)
    return analyze(scene, techniques, settings=Settings(seed=seed, ao_truth=FINE_TRUTH), repeats=0)


@pytest.fixture(scope="module")
def corner_room(gl_ctx):
    return _ao_only(builtin_scene("corner-room").with_resolution(*SMALL))


def _open_plane_scene():
    return scene_from_dict(
        {
            "name": "open-plane",
            "camera": {"eye": [0, 3, 6], "target": [0, 0, -2], "fov": 60, "resolution": list(SMALL)},
            "mesh": [{"shape": "box", "size": [40, 0.2, 40], "translate": [0, -0.1, 0]}],
            "light": [{"name": "sun", "type": "directional", "direction": [0, -1, 0]}],
        },
        source="test",
    )


@pytest.fixture(scope="module")
def open_plane(gl_ctx):
    return _ao_only(_open_plane_scene())


# -- the techniques -------------------------------------------------------------


@pytest.mark.gl
@pytest.mark.parametrize("technique", AO_TECHNIQUES)
def test_an_open_plane_stays_open(open_plane, technique):
    covered = open_plane.layers["gbuffer.coverage"] > 0.5
    ao = open_plane.layers[f"{technique}.ao"][covered]
    assert ao.mean() >= 0.995 and ao.min() >= 0.97, f"{technique}: mean {ao.mean():.4f}, min {ao.min():.4f}"


@pytest.mark.gl
@pytest.mark.parametrize("technique", AO_TECHNIQUES)
def test_each_technique_is_clearly_closer_to_its_own_truth_than_no_occlusion_is(corner_room, technique):
    metrics = corner_room.document["results"][technique]["metrics"]
    truth = corner_room.layers[f"{OWN_TRUTH[technique]}.ao"]
    covered = corner_room.layers["gbuffer.coverage"] > 0.5
    no_occlusion = np.abs(1.0 - truth[covered]).mean()
    assert isinstance(metrics["mae"], float) and metrics["mae"] < 0.65 * no_occlusion, (metrics["mae"], no_occlusion)
    assert isinstance(metrics["rmse"], float) and metrics["rmse"] < 0.15


@pytest.mark.gl
@pytest.mark.parametrize("technique", AO_TECHNIQUES)
def test_comparison_reports_estimator_error_definitional_bias_and_halos_apart(corner_room, technique):
    result = corner_room.document["results"][technique]
    missing = [name for name in COMPARISON_METRICS if name not in result["metrics"]]
    assert not missing, missing
    assert result["options"]["truth"] == OWN_TRUTH[technique]
    assert 0.0 < result["metrics"]["halo_fraction"] < 1.0
    assert result["time_ms"]["wall"] > 0.0


@pytest.mark.gl
def test_report_layers_are_named_as_in_the_design_finite_and_at_the_resolution(corner_room):
    names = [f"{t}.{what}" for t in AO_TECHNIQUES for what in ("ao", "error", "unresolved", "image")]
    names += [f"{CLASSIC_TRUTH}.{what}" for what in ("ao", "stderr", "samples", "image")]
    names += ["truth.ao.uniform-quadratic.ao", "truth.ao.cosine.ao", "ao.halo_region"]
    for name in names:
        layer = corner_room.layers[name]
        assert layer.shape[:2] == SMALL[::-1] and layer.dtype == np.float32, name
        assert np.isfinite(layer).all(), name
    truth, stderr = corner_room.layers["truth.ao.ao"], corner_room.layers["truth.ao.stderr"]
    assert truth.min() >= 0.0 and truth.max() <= 1.0 and stderr.max() <= 0.5


@pytest.mark.gl
def test_every_definition_is_traced_once_from_one_set_of_rays(corner_room):
    results, layers = corner_room.document["results"], corner_room.layers
    assert results[CLASSIC_TRUTH]["metrics"]["rays"] > 0
    for name in (CLASSIC_TRUTH, "truth.ao.uniform-quadratic", "truth.ao.cosine"):
        assert f"{name}.stderr_rms" in results[CLASSIC_TRUTH]["metrics"] and f"{name}.ao" in layers, name
    assert "truth.ao.uniform-linear.ao" not in layers


@pytest.mark.gl
def test_the_same_seed_reproduces_every_ao_layer_bit_for_bit(gl_ctx):
    scene = builtin_scene("corner-room").with_resolution(48, 36)
    first, second, other = (_ao_only(scene, seed=s) for s in (5, 5, 6))
    for name, layer in first.layers.items():
        np.testing.assert_array_equal(layer, second.layers[name], err_msg=name)
    assert not np.array_equal(first.layers["truth.ao.ao"], other.layers["truth.ao.ao"])
    assert not np.array_equal(first.layers["ssao.ao"], other.layers["ssao.ao"])


@pytest.mark.gl
def test_the_classic_sphere_kernel_leaves_a_plane_open_after_its_factor_two(gl_ctx):
    scene = scene_from_dict(
        {
            "name": "plane-from-above",
            "camera": {"eye": [0, 5, 0.5], "target": [0, 0, 0], "fov": 40, "resolution": [48, 36]},
            "mesh": [{"shape": "box", "size": [40, 0.2, 40], "translate": [0, -0.1, 0]}],
            "light": [{"name": "sun", "type": "directional", "direction": [0, -1, 0]}],
        },
        source="test",
    )
    analysis = _ao_only(scene, ssao={"kernel_shape": "sphere"})
    np.testing.assert_allclose(analysis.layers["ssao.ao"], 1.0)


# -- the comparison's pieces, without GL -------------------------------------------


def test_definitions_name_their_truths():
    assert Definition().truth == CLASSIC_TRUTH
    assert Definition("cosine").truth == "truth.ao.cosine"
    assert Definition("uniform", "quadratic").truth == "truth.ao.uniform-quadratic"
    assert Definition("uniform", "none", 2.0).truth == "truth.ao.r2"
    assert Definition("cosine", "linear", 0.5).classic() == Definition("uniform", "none", 0.5)


def test_ao_techniques_need_no_light_and_share_truth_passes():
    scene = replace(builtin_scene("corner-room"), lights=())
    assert all(TECHNIQUES[name].supports(None) for name in AO_TECHNIQUES)
    graph = build_graph(scene, {n: TECHNIQUES[n]() for n in AO_TECHNIQUES}, Settings())
    truth_passes = [p for p in graph.passes.values() if isinstance(p, AOTruthPass)]
    assert len(truth_passes) == 1  # one trace for every definition
    assert sorted(d.truth for d in truth_passes[0].definitions) == [CLASSIC_TRUTH, "truth.ao.cosine", "truth.ao.uniform-quadratic"]
    assert "ssao.ao" in graph.requested and "truth.ao.stderr" in graph.requested


def test_halo_region_is_the_far_surface_around_a_nearer_one():
    depth = np.full((40, 40), 10.0, dtype=np.float32)
    depth[15:25, 15:25] = 5.0  # a near square, 5 in front of the far plane
    coverage = np.ones(depth.shape, dtype=bool)
    camera = SimpleNamespace(height=40, pixels_per_unit=lambda: 40 / (2 * np.tan(np.radians(30.0))))
    frame = SimpleNamespace(scene=SimpleNamespace(camera=camera))
    halo = HaloRegionPass(1.0).execute(frame, {"gbuffer.depth": depth, "gbuffer.coverage": coverage})["ao.halo_region"]
    # r = 1 at depth 10 spans 40 / (2 tan 30 deg) / 10 = 3.46 px.
    assert not halo[15:25, 15:25].any(), "the near square is not its own halo"
    assert halo[20, 12] and halo[20, 27] and not halo[20, 10] and not halo[20, 30]


def test_noise_tile_takes_every_stratum_once_per_channel():
    tile = noise_tile(0, "ssao")
    cells = NOISE_SIZE * NOISE_SIZE
    for channel in range(2):
        strata = np.sort(np.floor(tile[..., channel].ravel() * cells))
        np.testing.assert_array_equal(strata, np.arange(cells))
    assert not np.array_equal(tile, noise_tile(0, "hbao"))
    np.testing.assert_array_equal(tile, noise_tile(0, "ssao"))


@pytest.mark.parametrize("kernel_shape", ("hemisphere", "sphere"))
def test_ssao_kernel_lies_in_the_unit_ball_on_the_normals_side(kernel_shape):
    points = kernel(SSAOOptions(samples=32, kernel_shape=kernel_shape), seed=0)
    assert points.shape == (32, 3)
    assert np.all(np.linalg.norm(points, axis=1) <= 1.0 + 1e-6)
    below = np.mean(points[:, 2] < 0.0)
    assert below == (0.0 if kernel_shape == "hemisphere" else pytest.approx(0.5, abs=0.1))


def test_ssim_of_an_image_under_its_window_takes_the_largest_window_that_fits_and_none_under_3_px():
    """A 6x5 frame (under SSIM's 7 px window) gets a 5 px window, not a traceback; 2 px a side has no SSIM."""
    from hybrid.compare.ambient_occlusion import masked_ssim

    rng = np.random.default_rng(0)
    truth = rng.uniform(0, 1, (5, 6))
    assert masked_ssim(truth, truth, np.ones(truth.shape, bool)) == pytest.approx(1.0)
    assert masked_ssim(truth, 1.0 - truth, np.ones(truth.shape, bool)) < 0.5
    assert masked_ssim(truth[:2, :2], truth[:2, :2], np.ones((2, 2), bool)) is None


# -- multi-layer AO (Bavoil & Sainz 2009): `layers` ----------------------------------

# ssao.ao, hbao.ao and gtao.ao of corner-room at 64x48, seed 0, recorded by the code before `layers` existed
# (commit 3b502e3), with the renderer that drew them.
ONE_LAYER = Path(__file__).parent / "data" / "ao_one_layer.npz"
ONE_LAYER_CASES = {
    "ssao": ("ssao", {}),
    "hbao": ("hbao", {}),
    "gtao": ("gtao", {}),
    "ssao_sphere_noblur": ("ssao", {"kernel_shape": "sphere", "blur": False}),
    "ssao_no_range_check": ("ssao", {"range_check": False}),
}


def _ao_layer(scene, technique, options, seed=0):
    """``<technique>.ao`` alone: the plan of that layer (no truth, no comparison)."""
    from hybrid.core.graph import execute, plan
    from hybrid.pipeline.frame import Frame

    scene = replace(scene, techniques=(technique,))
    graph = build_graph(scene, select_techniques(scene, {technique: options}), Settings(seed=seed))
    run = execute(plan(list(graph.passes.values()), [f"{technique}.ao"]), Frame(scene, seed=seed), repeats=0)
    return np.asarray(run.resources[f"{technique}.ao"])


@pytest.mark.gl
@pytest.mark.parametrize("case", ONE_LAYER_CASES)
def test_one_layer_is_the_ao_of_before_bit_for_bit(gl_ctx, case):
    from hybrid.raster.gl import renderer_name

    recorded = np.load(ONE_LAYER)
    if renderer_name(gl_ctx) != str(recorded["renderer"]):
        pytest.skip(f"recorded with {recorded['renderer']}, not {renderer_name(gl_ctx)}: another driver rounds otherwise")
    technique, options = ONE_LAYER_CASES[case]
    ao = _ao_layer(builtin_scene("corner-room").with_resolution(64, 48), technique, {**options, "layers": 1})
    np.testing.assert_array_equal(ao, recorded[case])


@pytest.mark.parametrize("technique", AO_TECHNIQUES)
def test_only_more_than_one_layer_peels_and_the_peel_is_the_techniques_cost(technique):
    scene = builtin_scene("screened-corner")
    passes = {layers: build_graph(scene, {technique: TECHNIQUES[technique].with_options(layers=layers)}, Settings()).passes for layers in (1, 3)}
    assert f"{technique}.peel" not in passes[1]
    peel = passes[3][f"{technique}.peel"]
    assert peel.count == 4 and peel.result == technique and peel.accounting.is_cost
    assert f"{technique}.layers" in passes[3][f"{technique}.render"].inputs


@pytest.mark.parametrize("options", [{"layers": 0}, {"layers": 5}, {"layers": 2, "range_check": False}])
def test_layers_out_of_range_or_without_the_range_check_are_refused(options):
    with pytest.raises(ValueError, match="layers"):
        TECHNIQUES["ssao"].with_options(**options)


@pytest.mark.gl
@pytest.mark.parametrize("technique", AO_TECHNIQUES)
def test_an_open_plane_stays_open_with_layers(open_plane, technique):
    """The slab's underside, peeled behind the plane, occludes nothing above it."""
    covered = open_plane.layers["gbuffer.coverage"] > 0.5
    ao = _ao_layer(_open_plane_scene(), technique, {"layers": 3})[covered]
    assert ao.mean() >= 0.995 and ao.min() >= 0.97, f"{technique}: mean {ao.mean():.4f}, min {ao.min():.4f}"


@pytest.fixture(scope="module")
def layered(gl_ctx):
    """``layered(scene, technique, layers)``: that run's metrics, every run of a scene on one truth (FINE_TRUTH, 96x72)."""
    from hybrid.pipeline.frame import Frame

    runs, shared = {}, {}

    def run(name, technique, layers):
        if (name, technique, layers) not in runs:
            scene = builtin_scene(name).with_resolution(*SMALL)
            frame, reuse = shared.setdefault(name, (Frame(scene, seed=0), {}))
            scene = replace(scene, techniques=(technique,))
            settings = Settings(seed=0, ao_truth=FINE_TRUTH)
            analysis = analyze(scene, select_techniques(scene, {technique: {"layers": layers}}), settings=settings, repeats=0, frame=frame, reuse=reuse)
            runs[name, technique, layers] = analysis.document["results"][technique]["metrics"]
        return runs[name, technique, layers]

    return run


@pytest.mark.gl
@pytest.mark.parametrize("technique", ("ssao", "hbao"))
def test_two_layers_find_the_occluders_screened_corners_posts_hide(layered, technique):
    """Beside each post the crease's occluders lie behind the post, which one layer drops (more than r in front)."""
    one, two = layered("screened-corner", technique, 1), layered("screened-corner", technique, 2)
    assert two["rmse_occluded"] < 0.9 * one["rmse_occluded"], (one["rmse_occluded"], two["rmse_occluded"])
    assert two["rmse_halo"] < 0.9 * one["rmse_halo"], (one["rmse_halo"], two["rmse_halo"])


@pytest.mark.gl
@pytest.mark.parametrize("technique", ("ssao", "hbao"))
def test_two_layers_are_no_worse_on_corner_room(layered, technique):
    one, two = layered("corner-room", technique, 1), layered("corner-room", technique, 2)
    assert two["rmse_occluded"] <= one["rmse_occluded"], (one["rmse_occluded"], two["rmse_occluded"])
    assert two["rmse"] <= one["rmse"], (one["rmse"], two["rmse"])
