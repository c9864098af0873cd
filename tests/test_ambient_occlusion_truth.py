"""Ray-traced AO truth (reference.ambient_occlusion) against closed forms, and its error bars.

Every expected value is a closed form for an idealised scene built from
closed boxes and a fine icosphere:

- an open plane is fully open (AO = 1) under both weightings;
- a point at the foot of a tall, wide wall sees half the hemisphere (both
  weightings: the wall's plane contains the normal);
- under a sphere of radius R whose centre c is at distance D from p, fully
  above the horizon, r = inf: the sphere covers the solid angle
  2 pi (1 - sqrt(1 - (R/D)^2)), so uniform AO = sqrt(1 - (R/D)^2); its
  projected solid angle is pi R^2 (c - p)_y / D^3, so cosine AO =
  1 - R^2 (c - p)_y / D^3;
- under an infinite ceiling at height h with radius r >= h, the ray at
  cos(theta) = z hits at t = h / z, so (z uniform for the uniform weighting,
  z^2 uniform for the cosine one) AO = h/r (uniform, no falloff),
  (h/r)^2 (cosine), 1 - (1 - h/r)^2 (uniform, quadratic falloff) and
  h/r + (h/r) ln(r/h) (uniform, linear falloff).

"Within 3 standard errors" uses the estimate's own standard error (the
spread of 16 independent replicates), as the comparisons of the AO
techniques do; failures print both values.
"""

import math
import threading

import numpy as np
import pytest
import trimesh

from hybrid.truth.ambient_occlusion import TRUTH_REPLICATES
from hybrid.truth.pooled_error import pooled_stderr
from reference import TraceScene, adaptive_ambient_occlusion, ambient_occlusion, ambient_occlusion_rays, ambient_occlusion_set
from reference.replicates import PILOT_SAMPLES, PILOT_SEED

UP = np.array([0.0, 1.0, 0.0])
HUGE = 1000.0
SEQUENCES = ("lattice", "sobol", "stratified")
WEIGHTINGS = ("uniform", "cosine")


def _box(low, high):
    mesh = trimesh.creation.box(bounds=[low, high])
    return mesh.vertices, mesh.faces


def _sphere(centre, radius, subdivisions=5):
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return mesh.vertices + centre, mesh.faces


def _scene(*meshes):
    vertices, faces, offset = [], [], 0
    for v, f in meshes:
        vertices.append(v)
        faces.append(f + offset)
        offset += len(v)
    return TraceScene(np.concatenate(vertices), np.concatenate(faces))


def _floor():
    """A slab whose top face is the plane y = 0, far wider than any ray here reaches sideways."""
    return _box([-HUGE, -1.0, -HUGE], [HUGE, 0.0, HUGE])


def _up(n):
    return np.tile(UP, (n, 1))


def _assert_within_3_stderr(estimate, expected, what):
    assert np.all(np.abs(estimate.ao - expected) <= 3.0 * estimate.stderr), f"{what}: estimate {estimate.ao}, expected {expected}, stderr {estimate.stderr}"


# -- closed forms ---------------------------------------------------------------


@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_open_plane_is_fully_open(weighting):
    points = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, -7.0], [-20.0, 0.0, 15.0]])
    estimate = ambient_occlusion(_scene(_floor()), points, _up(3), samples=1024, weighting=weighting)
    np.testing.assert_array_equal(estimate.ao, 1.0)
    # every ray escapes, yet 1024 rays cannot rule out a ~1/1024 occlusion: the Laplace error remains
    p = 1025.0 / 1026.0
    np.testing.assert_allclose(estimate.stderr, np.sqrt(p * (1 - p) / 1024))


@pytest.mark.parametrize("radius", [1e-4, 0.7, 1.0, 1e4])
@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_an_open_plane_is_fully_open_at_any_radius_even_one_float32_rounds_down(weighting, radius):
    """A miss comes back at tfar, float32(r): where float32 rounds r down (1e-4, 0.7), a cut-off at the float64 r took every miss for a hit (AO within 0.013 of 0, at 1e-4 and 0.7 alike, before)."""
    points = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, -7.0], [-20.0, 0.0, 15.0]])
    estimate = ambient_occlusion(_scene(_floor()), points, _up(3), samples=256, radius=radius, weighting=weighting)
    np.testing.assert_array_equal(estimate.ao, 1.0)


@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_foot_of_a_tall_wall_is_half_open(weighting):
    wall = _box([0.0, -1.0, -HUGE], [1.0, HUGE, HUGE])  # its face x = 0 stands on the floor
    points = np.array([[-1e-4, 0.0, 0.0], [-1e-3, 0.0, 4.0]])
    estimate = ambient_occlusion(_scene(_floor(), wall), points, _up(2), samples=4096, weighting=weighting)
    _assert_within_3_stderr(estimate, 0.5, f"foot of a wall, {weighting}")


SPHERE_CENTRE = np.array([0.0, 3.0, 0.0])
SPHERE_RADIUS = 1.0
UNDER_SPHERE = np.array([[0.0, 0.0, 0.0], [0.7, 0.0, 0.2], [-1.2, 0.0, 0.9], [2.0, 0.0, -1.5]])


def _fine_sphere_scene():
    """The floor under a sphere fine enough (subdivisions 7) that its tessellation's bias (about 1e-4 at subdivisions 5, under its centre) stays below the lattice's error bar there (about 2e-5 at 16384 rays: its stratified u1 makes the count of a ring about the zenith nearly exact)."""
    return _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=7))


def _under_sphere(weighting, sequence):
    scene = _fine_sphere_scene()
    points = UNDER_SPHERE
    return ambient_occlusion(scene, points, _up(len(points)), samples=16384, weighting=weighting, sequence=sequence)


@pytest.mark.parametrize("sequence", SEQUENCES)
def test_uniform_ao_under_a_sphere_is_one_minus_its_solid_angle_fraction(sequence):
    distance = np.linalg.norm(SPHERE_CENTRE - UNDER_SPHERE, axis=1)
    expected = np.sqrt(1.0 - (SPHERE_RADIUS / distance) ** 2)
    _assert_within_3_stderr(_under_sphere("uniform", sequence), expected, f"uniform under a sphere, {sequence}")


@pytest.mark.parametrize("sequence", SEQUENCES)
def test_cosine_ao_under_a_sphere_is_one_minus_its_projected_solid_angle(sequence):
    offset = SPHERE_CENTRE - UNDER_SPHERE
    distance = np.linalg.norm(offset, axis=1)
    expected = 1.0 - SPHERE_RADIUS**2 * offset[:, 1] / distance**3
    _assert_within_3_stderr(_under_sphere("cosine", sequence), expected, f"cosine under a sphere, {sequence}")


CEILING_HEIGHT, AO_RADIUS = 0.5, 1.0
CEILING_CASES = {  # (weighting, falloff): AO under the ceiling, with q = h / r
    ("uniform", "none"): lambda q: q,
    ("cosine", "none"): lambda q: q**2,
    ("uniform", "quadratic"): lambda q: 1.0 - (1.0 - q) ** 2,
    ("uniform", "linear"): lambda q: q + q * math.log(1.0 / q),
}


@pytest.mark.parametrize("weighting, falloff", CEILING_CASES)
def test_radius_and_falloff_under_a_ceiling_match_the_closed_form(weighting, falloff):
    ceiling = _box([-HUGE, CEILING_HEIGHT, -HUGE], [HUGE, CEILING_HEIGHT + 1.0, HUGE])
    points = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 2.0]])
    estimate = ambient_occlusion(
        _scene(_floor(), ceiling), points, _up(2), samples=4096, radius=AO_RADIUS, weighting=weighting, falloff=falloff
    )
    expected = CEILING_CASES[weighting, falloff](CEILING_HEIGHT / AO_RADIUS)
    _assert_within_3_stderr(estimate, expected, f"ceiling, {weighting}, falloff {falloff}")


# -- standard error and reproducibility ----------------------------------------


def _partly_occluded_points(n=64):
    """Floor points under the sphere, AO between about 0.75 and 0.95: neither open nor closed."""
    rng = np.random.default_rng(1)
    xz = rng.uniform(-1.5, 1.5, size=(n, 2))
    return np.column_stack([xz[:, 0], np.zeros(n), xz[:, 1]])


@pytest.mark.parametrize("sequence", SEQUENCES)
def test_standard_error_falls_at_least_as_fast_as_one_over_root_n(sequence):
    """Quadrupling the rays at least halves the error bar (QMC may do better than Monte Carlo's 1/sqrt(n))."""
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = _partly_occluded_points()
    few, many = (ambient_occlusion(scene, points, _up(len(points)), samples=n, sequence=sequence) for n in (256, 1024))
    ratio = np.sqrt(np.mean(many.stderr**2) / np.mean(few.stderr**2))
    assert 0.2 < ratio <= 0.55, f"RMS stderr {np.sqrt(np.mean(few.stderr**2)):.5f} -> {np.sqrt(np.mean(many.stderr**2)):.5f}"


def _calibration_points(n=1500):
    """Floor points around the sphere's foot, with the closed-form cosine AO of each."""
    rng = np.random.default_rng(11)
    xz = rng.uniform(-3.0, 3.0, size=(n, 2))
    points = np.column_stack([xz[:, 0], np.zeros(n), xz[:, 1]])
    offset = SPHERE_CENTRE - points
    return points, 1.0 - SPHERE_RADIUS**2 * offset[:, 1] / np.linalg.norm(offset, axis=1) ** 3


@pytest.mark.parametrize("tolerance, within", [(0.01, 0.98), (0.03, 0.97)])
def test_adaptive_error_bars_are_calibrated_and_the_counts_bring_no_bias(tolerance, within):
    """Against the closed form: RMS error over RMS error bar near 1, ~98% within 3 error bars, mean error ~0.

    16 replicates would make error / error bar a t variable with 15 degrees
    of freedom (99.1% within 3) were the replicates normal; a pixel's skewed
    ones put fewer inside: over seeds 0-9 these points have 98.6% (tolerance
    0.01) and 97.8% (0.03) within 3 of their own error bars (the reported,
    pooled ones: hybrid.truth.pooled_error). The counts come from a
    discarded pilot, so the mean error is the tessellation's alone (~1e-5).
    """
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=5))
    points, expected = _calibration_points()
    runs = [adaptive_ambient_occlusion(scene, points, _up(len(points)), tolerance=tolerance, max_samples=2048, weighting="cosine", seed=s, replicates=16) for s in range(2)]
    error = np.concatenate([run.ao - expected for run in runs])
    stderr = np.concatenate([run.stderr for run in runs])
    calibration = np.sqrt(np.mean(error**2) / np.mean(stderr**2))
    assert 0.8 <= calibration <= 1.25, f"RMS error / RMS error bar = {calibration:.3f}"
    assert np.mean(np.abs(error) <= 3 * stderr) >= within
    bias_se = error.std(ddof=1) / np.sqrt(error.size)
    assert abs(error.mean()) <= 4 * bias_se, f"mean error {error.mean():.2e} is {error.mean() / bias_se:.1f} of its standard errors"


@pytest.mark.parametrize("weighting, replicates", [("uniform", 16), ("cosine", 16), ("cosine", TRUTH_REPLICATES)])
def test_the_same_seed_gives_bit_identical_estimates_whatever_the_threads(weighting, replicates):
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = _partly_occluded_points(200)
    common = dict(samples=64, weighting=weighting, replicates=replicates)
    runs = [ambient_occlusion(scene, points, _up(200), seed=7, threads=t, **common) for t in (1, 2, 2)]
    for run in runs[1:]:
        np.testing.assert_array_equal(run.ao, runs[0].ao)
        np.testing.assert_array_equal(run.stderr, runs[0].stderr)
    other = ambient_occlusion(scene, points, _up(200), seed=8, **common)
    assert not np.array_equal(other.ao, runs[0].ao)


# -- densities, replicates, queries (issue 31) -------------------------------------

COSINE_INF = ("cosine", "none", math.inf)
UNIFORM_INF = ("uniform", "none", math.inf)


def _rms(values):
    return float(np.sqrt(np.mean(np.square(values))))


@pytest.mark.parametrize("weighting, mean_cos, mean_cos2", [("uniform", 1 / 2, 1 / 3), ("cosine", 2 / 3, 1 / 2)])
def test_one_weighting_alone_draws_its_own_density(weighting, mean_cos, mean_cos2):
    """cos(theta) = z has density 1 (uniform) or 2z (cosine) where one weighting is asked for: E[z] = 1/2 or 2/3, E[z^2] = 1/3 or 1/2 (the even mix would give 7/12 and 5/12)."""
    points = _partly_occluded_points(32)
    _, directions, _, point = ambient_occlusion_rays(_scene(_floor()), points, _up(32), samples=256, weighting=weighting)
    z = directions[:, 1].astype(np.float64)  # the normal is +y
    assert np.all(z >= 0.0)
    assert abs(z.mean() - mean_cos) < 2e-3 and abs(np.mean(z**2) - mean_cos2) < 2e-3, (z.mean(), np.mean(z**2))
    np.testing.assert_array_equal(np.bincount(point), 256)


def test_both_weightings_from_one_trace_match_both_closed_forms():
    """Two weightings asked together share rays of the even mix of both densities, each weighted by its ratio: both unbiased."""
    scene = _fine_sphere_scene()
    uniform, cosine = ambient_occlusion_set(scene, UNDER_SPHERE, _up(len(UNDER_SPHERE)), [UNIFORM_INF, COSINE_INF], samples=16384)
    offset = SPHERE_CENTRE - UNDER_SPHERE
    distance = np.linalg.norm(offset, axis=1)
    _assert_within_3_stderr(uniform, np.sqrt(1.0 - (SPHERE_RADIUS / distance) ** 2), "uniform from the mixed density")
    _assert_within_3_stderr(cosine, 1.0 - SPHERE_RADIUS**2 * offset[:, 1] / distance**3, "cosine from the mixed density")


def test_the_cosine_density_alone_errs_less_than_the_mixed_one_at_equal_rays():
    """Against the closed form, 256 rays a point (the default lattice, 16 replicates): over seeds 0-5 the cosine density's RMS error was 23-27% below the mix's (0.0078-0.0080 against 0.0104-0.0108)."""
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=5))
    points, expected = _calibration_points()
    for seed in range(2):
        alone = ambient_occlusion_set(scene, points, _up(len(points)), [COSINE_INF], samples=256, seed=seed)[0]
        mixed = ambient_occlusion_set(scene, points, _up(len(points)), [COSINE_INF, UNIFORM_INF], samples=256, seed=seed)[0]
        assert _rms(alone.ao - expected) < 0.95 * _rms(mixed.ao - expected), (seed, _rms(alone.ao - expected), _rms(mixed.ao - expected))


def test_fewer_larger_replicates_err_less_at_equal_rays_and_stay_unbiased_and_calibrated():
    """4 replicates of 64 rays keep more of the point set's convergence than 16 of 16: over seeds 0-5 an RMS error of 0.0058-0.0060 against 0.0078-0.0080 (the default lattice), error bars still right on average."""
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=5))
    points, expected = _calibration_points()
    errors, stderrs = [], []
    for seed in range(2):
        few, many = (ambient_occlusion(scene, points, _up(len(points)), samples=256, weighting="cosine", seed=seed, replicates=r) for r in (4, 16))
        assert _rms(few.ao - expected) < 0.85 * _rms(many.ao - expected), (seed, _rms(few.ao - expected), _rms(many.ao - expected))
        errors.append(few.ao - expected)
        stderrs.append(few.stderr)
    error, stderr = np.concatenate(errors), np.concatenate(stderrs)
    assert 0.8 <= _rms(error) / _rms(stderr) <= 1.25, f"RMS error / RMS error bar = {_rms(error) / _rms(stderr):.3f}"
    bias_se = error.std(ddof=1) / np.sqrt(error.size)
    assert abs(error.mean()) <= 4 * bias_se, f"mean error {error.mean():.2e} is {error.mean() / bias_se:.1f} of its standard errors"


def _floor_image(size=48, half_width=3.0):
    """A size x size grid of floor points around the sphere's foot as a G-buffer would hold them (positions, normals), with the closed-form cosine AO of each."""
    xs = np.linspace(-half_width, half_width, size)
    x, z = np.meshgrid(xs, xs)
    positions = np.stack([x, np.zeros_like(x), z], axis=-1)
    normals = np.broadcast_to(UP, positions.shape).copy()
    points = positions.reshape(-1, 3)
    offset = SPHERE_CENTRE - points
    return positions, normals, points, 1.0 - SPHERE_RADIUS**2 * offset[:, 1] / np.linalg.norm(offset, axis=1) ** 3


@pytest.mark.parametrize("tolerance, within", [(0.0, 0.99), (0.02, 0.985)])
def test_the_truth_passs_replicates_give_calibrated_pooled_error_bars(tolerance, within):
    """The AO truth pass's TRUTH_REPLICATES replicates, its error bars pooled over same-surface neighbours as it reports them (hybrid.truth.pooled_error), against the closed form.

    Right on average (RMS error over RMS error bar near 1) and unbiased; a
    pixel's own error bar from 8 replicates has 7 degrees of freedom (95-97%
    within 3 of them), pooled ones put 99.4-99.7% within 3 at 256 rays and
    98.9-99.2% at tolerance 0.02 (fewer neighbours share a pixel's count),
    over seeds 0-9.
    """
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=5))
    positions, normals, points, expected = _floor_image()
    traced = np.ones(positions.shape[:2], bool)
    errors, pooled = [], []
    for seed in range(2):
        common = dict(weighting="cosine", seed=seed, replicates=TRUTH_REPLICATES)
        if tolerance:
            run = adaptive_ambient_occlusion(scene, points, _up(len(points)), tolerance=tolerance, max_samples=2048, **common)
        else:
            run = ambient_occlusion(scene, points, _up(len(points)), samples=256, **common)
        errors.append(run.ao - expected)
        pooled.append(pooled_stderr(run.stderr, run.samples, traced, positions, normals, np.array([0.0, 10.0, 0.0])))
    error, stderr = np.concatenate(errors), np.concatenate(pooled)
    assert 0.8 <= _rms(error) / _rms(stderr) <= 1.25, f"RMS error / RMS pooled error bar = {_rms(error) / _rms(stderr):.3f}"
    assert np.mean(np.abs(error) <= 3 * stderr) >= within
    bias_se = error.std(ddof=1) / np.sqrt(error.size)
    assert abs(error.mean()) <= 4 * bias_se, f"mean error {error.mean():.2e} is {error.mean() / bias_se:.1f} of its standard errors"


def test_an_occlusion_query_gives_the_estimate_a_distance_query_gives():
    """Where no definition needs a hit's distance (no falloff, one radius) an occlusion query answers; a second radius makes it a distance query over the very same rays, and the estimate is the same to the bit."""
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = _partly_occluded_points(200)
    occluded = ambient_occlusion_set(scene, points, _up(200), [COSINE_INF], samples=128, seed=5)[0]
    distance = ambient_occlusion_set(scene, points, _up(200), [COSINE_INF, ("cosine", "none", 1e6)], samples=128, seed=5)
    np.testing.assert_array_equal(distance[0].ao, occluded.ao)
    np.testing.assert_array_equal(distance[1].ao, occluded.ao)  # nothing lies beyond 1e6
    assert np.mean(occluded.ao < 1.0) > 0.9


def _counting_rays(scene):
    """``scene`` with its two prepared queries wrapped to count the rays they are asked: the count, a one-element list."""
    traced, lock = [0], threading.Lock()
    for name in ("occlusion_codes_prepared", "distance_prepared"):
        query = getattr(scene, name)

        def counted(o, d, t, query=query):
            with lock:
                traced[0] += len(o)
            return query(o, d, t)

        setattr(scene, name, counted)
    return traced


@pytest.mark.parametrize("replicates", [16, TRUTH_REPLICATES])
def test_a_fixed_count_traces_no_pilot_unless_its_selection_is_asked_for(replicates):
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = _partly_occluded_points(100)
    traced = _counting_rays(scene)
    fixed = ambient_occlusion(scene, points, _up(100), samples=64, seed=2, replicates=replicates)
    assert traced[0] == 64 * 100 and fixed.rays == 64 * 100
    assert fixed.pilot == 0 and fixed.selection is None
    traced[0] = 0
    chosen = ambient_occlusion(scene, points, _up(100), samples=64, seed=2, replicates=replicates, selection=True)
    assert traced[0] == (64 + PILOT_SAMPLES) * 100 == chosen.rays
    np.testing.assert_array_equal(chosen.ao, fixed.ao)  # the pilot's own stream: the estimate is untouched


# -- adaptive sampling -----------------------------------------------------------


def test_adaptive_sampling_gives_open_points_fewer_rays_and_meets_the_tolerance_on_average():
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = np.concatenate([_partly_occluded_points(100), [[40.0, 0.0, 40.0]]])  # the last one is open
    estimate = adaptive_ambient_occlusion(scene, points, _up(len(points)), tolerance=0.02, max_samples=512)
    assert np.sqrt(np.mean(estimate.stderr[:-1] ** 2)) <= 0.02
    assert estimate.samples[-1] < np.median(estimate.samples[:-1]), "an open point needs fewer rays"
    assert estimate.rays == estimate.samples.sum() + 32 * len(points)  # the pilot's rays are counted


def test_adaptive_sampling_run_to_the_maximum_is_the_fixed_count_estimate():
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = _partly_occluded_points(50)
    fixed = ambient_occlusion(scene, points, _up(50), samples=256, seed=3)
    adaptive = adaptive_ambient_occlusion(scene, points, _up(50), tolerance=1e-9, max_samples=256, seed=3)
    np.testing.assert_array_equal(adaptive.samples, 256)
    np.testing.assert_array_equal(adaptive.ao, fixed.ao)


def test_the_pilot_and_so_the_counts_and_the_selection_are_the_same_for_every_seed_and_the_estimate_is_not():
    """A new seed redraws the estimate over the same regions (reference.replicates.pilot_stream)."""
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = _partly_occluded_points(100)
    runs = [adaptive_ambient_occlusion(scene, points, _up(100), tolerance=0.02, max_samples=512, seed=s) for s in (0, 1, 12345)]
    for run in runs[1:]:
        np.testing.assert_array_equal(run.selection, runs[0].selection)
        np.testing.assert_array_equal(run.samples, runs[0].samples)
        assert not np.array_equal(run.ao, runs[0].ao)
    fixed = [ambient_occlusion(scene, points, _up(100), samples=64, seed=s, selection=True) for s in (0, 1)]
    np.testing.assert_array_equal(fixed[0].selection, runs[0].selection)
    assert not np.array_equal(fixed[0].ao, fixed[1].ao)


@pytest.mark.parametrize("seed", [0, 1, PILOT_SEED])
def test_no_seed_draws_its_estimate_from_the_pilots_stream(seed):
    """At the pilot's own count an estimate drawn from the pilot's stream would be the selection itself."""
    scene = _scene(_floor(), _sphere(SPHERE_CENTRE, SPHERE_RADIUS, subdivisions=3))
    points = _partly_occluded_points(100)
    estimate = ambient_occlusion(scene, points, _up(100), samples=PILOT_SAMPLES, seed=seed, selection=True)
    assert np.mean(estimate.ao == estimate.selection) < 0.5


# -- input checks -------------------------------------------------------------------


@pytest.mark.parametrize(
    "options, named",
    [
        ({"weighting": "cos"}, "weighting"),
        ({"falloff": "cubic"}, "falloff"),
        ({"falloff": "linear"}, "finite radius"),
        ({"radius": 0.0}, "radius"),
        ({"samples": 0}, "samples"),
        ({"samples": 40}, "multiple of 16"),
        ({"samples": 42, "replicates": 4}, "multiple of 4"),
        ({"replicates": 1}, "replicates"),
        ({"replicates": 2.5}, "replicates"),
        ({"sequence": "halton"}, "sequence"),
    ],
)
def test_bad_options_are_refused_by_name(options, named):
    with pytest.raises(ValueError, match=named):
        ambient_occlusion(_scene(_floor()), np.zeros((1, 3)), _up(1), **options)


def test_zero_normals_are_refused():
    with pytest.raises(ValueError, match="normals"):
        ambient_occlusion(_scene(_floor()), np.zeros((1, 3)), np.zeros((1, 3)))


@pytest.mark.parametrize(
    "bad, named",
    [("point", "points contain NaN"), ("normal", "normals contain NaN"), ("huge point", "overflow float32")],
)
def test_non_finite_points_and_normals_are_refused_by_name_wherever_they_lie(bad, named):
    points, normals = np.zeros((5000, 3)), _up(5000)  # several chunks: the bad one is the last point's
    if bad == "point":
        points[-1, 0] = np.nan
    elif bad == "normal":
        normals[-1, 1] = np.inf
    else:
        points[-1, 2] = 1e39  # finite in float64, past float32's range
    with pytest.raises(ValueError, match=named):
        ambient_occlusion(_scene(_floor()), points, normals)
