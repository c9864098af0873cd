"""The sampling-error metric d: analytic against measured, its scaling with the map, and grazing light."""

import numpy as np
import pytest

from hybrid.pipeline.analysis import analyze, select_techniques
from hybrid.compare.sampling_error import GRAZING_COS, d_from_factors, measured_d, receiver_factors
from hybrid.scene.scene_file import scene_from_dict

pytestmark = pytest.mark.gl


def cos_alpha(layers, light):
    positions, normals = layers["gbuffer.position"], layers["gbuffer.normal"]
    covered = layers["gbuffer.coverage"] > 0.5
    cos = np.zeros(covered.shape)
    cos[covered] = np.einsum("ij,ij->i", normals[covered], light.to_light(positions[covered].astype(np.float64)))
    return cos


@pytest.mark.parametrize("scene_name", ["sphere-over-plane", "pillars", "spot-room"])
def test_measured_d_agrees_with_analytic_within_5_percent_on_planar_receivers(run_scene, scene_name):
    from hybrid.scene.builtin import builtin_scene

    light = builtin_scene(scene_name).lights[0]
    layers = run_scene(scene_name, (240, 180), shadow_map={"size": 1024}).layers
    key = f"shadow_map:{light.name}"
    d, measured = layers[key + ".d"], layers[key + ".d_measured"]
    # measured d is finite only where a same-plane neighbour exists on both screen axes
    checked = (layers[key + ".d_valid"] > 0.5) & np.isfinite(measured) & (cos_alpha(layers, light) > 0.2)
    assert checked.sum() > 5000, "too few planar receiver pixels to compare"
    relative = np.abs(measured[checked] / d[checked] - 1.0)
    assert relative.max() < 0.05, f"worst relative difference {relative.max():.4f}"


def test_d_halves_when_the_map_size_doubles(run_scene):
    small = run_scene("pillars", (160, 120), shadow_map={"size": 512}).layers
    large = run_scene("pillars", (160, 120), shadow_map={"size": 1024}).layers
    valid = small["shadow_map:sun.d_valid"] > 0.5
    for layer in ("shadow_map:sun.d", "shadow_map:sun.d_measured"):
        finite = valid & np.isfinite(small[layer]) & np.isfinite(large[layer])
        ratio = large[layer][finite] / small[layer][finite]
        assert np.all(np.abs(ratio - 0.5) < 0.01), f"{layer}: ratio in [{ratio.min()}, {ratio.max()}]"


def grazing_scene(direction):
    return scene_from_dict(
        {
            "name": "grazing",
            "camera": {"eye": [0, 3, 6], "target": [0, 0, 0], "resolution": [96, 72]},
            "mesh": [{"shape": "box", "size": [10, 0.2, 10], "translate": [0, -0.1, 0]}],
            "light": [{"name": "sun", "type": "directional", "direction": direction}],
        },
        source="test",
    )


@pytest.mark.parametrize("direction", [[1, -1e-4, 0], [0.3, 1.0, 0.2]], ids=["grazing", "from-below"])
def test_grazing_or_back_light_gives_infinite_masked_d_never_nan(gl_ctx, direction):
    scene = grazing_scene(direction)
    analysis = analyze(scene, select_techniques(scene, {"shadow_map": {"size": 256}}), repeats=0)
    layers, metrics = analysis.layers, analysis.document["results"]["shadow_map:sun"]["metrics"]
    top = (layers["gbuffer.coverage"] > 0.5) & (layers["gbuffer.normal"][..., 1] > 0.99)
    for what in ("d", "d_projective", "d_measured", "d_perspective"):
        assert not np.isnan(layers[f"shadow_map:sun.{what}"]).any(), what
    assert np.isinf(layers["shadow_map:sun.d"][top]).all()
    assert not (layers["shadow_map:sun.d_valid"][top] > 0.5).any()
    if direction[1] < 0:  # grazing: the top face is most of the image, a receiver, and masked
        assert metrics["d_masked"] > 0.5
    else:  # from below: no visible face looks at the light, so there is no receiver at all
        assert metrics["receivers"] == 0 and metrics["misclassified"] == "no receivers"  # not a perfect 0.0


def test_d_statistics_over_texels_seen_edge_on_are_infinite_never_nan():
    """A user's frustum for another light sees the receivers edge-on: d is infinite there, and its percentiles with it (numpy made inf - inf NaN)."""
    from hybrid.compare.sampling_error import _agreement, _d_statistics

    statistics = _d_statistics("d", np.array([0.5, np.inf, np.inf, np.inf]))
    assert statistics["d_p95"] == np.inf and statistics["d_median"] == np.inf and statistics["d_above_1"] == 0.75
    d, measured = np.array([np.inf, np.inf, 2.0]), np.array([np.inf, 1.0, 2.0])
    assert _agreement(d, measured, np.ones(3, bool)) == {"d_measured_rel_error_p95": 0.95}  # 1 - 1/inf, and 0: the finite pixels only


def test_analytic_d_factors_multiply_and_mask_grazing_points():
    points = np.zeros((3, 3))
    normals = np.tile([0.0, 1.0, 0.0], (3, 1))
    eye = np.array([0.0, 3.0, 4.0])  # r_i = 5, cos(beta) = 0.6
    to_light = np.array([[0.0, 1.0, 0.0], [0.6, 0.8, 0.0], [1.0, 0.0, 0.0]])
    # As the passes compute it: ReceiverGeometryPass the receivers' factors, SamplingErrorPass d from the texel's world size.
    eye_footprint, projective, valid = receiver_factors(points, normals, eye, np.full(3, 0.01), to_light)
    d, perspective = d_from_factors(np.full(3, 0.1), eye_footprint, projective)
    np.testing.assert_allclose(eye_footprint, 5 * 0.01)  # r_i * theta_i
    np.testing.assert_allclose(perspective, 0.1 / (5 * 0.01))
    np.testing.assert_allclose(projective[:2], [0.6 / 1.0, 0.6 / 0.8])
    np.testing.assert_allclose(d[:2], perspective[:2] * projective[:2])
    assert np.isinf(d[2]) and np.isinf(projective[2]) and not valid[2] and valid[:2].all() and GRAZING_COS > 0


def test_measured_d_of_an_affine_texel_map_is_its_inverse_determinant():
    # texel = A @ pixel on one plane: the footprint of a texel is 1/|det A| pixels^2.
    h, w = 8, 10
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    texel = np.stack([2.0 * x + 0.5 * y, 0.25 * y], axis=-1)  # det = 0.5
    positions = np.stack([x, np.zeros_like(x), y], axis=-1)
    normals = np.broadcast_to([0.0, 1.0, 0.0], (h, w, 3))
    receivers = np.ones((h, w), dtype=bool)
    d, valid = measured_d(texel, positions, normals, receivers, np.full((h, w), 4.0))
    assert valid[1:-1, 1:-1].all() and not valid[0].any() and not valid[:, -1].any()  # borders lack a neighbour
    np.testing.assert_allclose(d[valid], 1.0 / (0.5 * 4.0))


def test_measured_d_is_exact_for_a_projective_texel_map():
    # texel u = (2x + 1) / (0.3x + 1): a Moebius map along x, as a plane seen in perspective gives
    h, w = 5, 12
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    denominator = 0.3 * x + 1.0
    texel = np.stack([(2.0 * x + 1.0) / denominator, y], axis=-1)
    positions = np.stack([x, np.zeros_like(x), y], axis=-1)
    normals = np.broadcast_to([0.0, 1.0, 0.0], (h, w, 3))
    d, valid = measured_d(texel, positions, normals, np.ones((h, w), dtype=bool), np.ones((h, w)))
    du_dx = (2.0 - 0.3) / denominator**2  # exact derivative: (a d - b c) / (c x + d)^2
    np.testing.assert_allclose(d[valid], 1.0 / du_dx[valid], rtol=1e-9)


def test_measured_d_is_masked_without_a_same_plane_neighbour():
    texel = np.zeros((3, 3, 2))
    positions = np.zeros((3, 3, 3))
    normals = np.broadcast_to([0.0, 1.0, 0.0], (3, 3, 3)).copy()
    receivers = np.zeros((3, 3), dtype=bool)
    receivers[1, 1] = True  # an isolated pixel has no neighbour to difference with
    d, valid = measured_d(texel, positions, normals, receivers, np.ones((3, 3)))
    assert not valid.any() and np.isinf(d).all()
