"""Errors against a sampled truth (hybrid.compare.noisy_truth): noise taken out, intervals that cover and resolve.

Two kinds of simulated truth with a known exact value: a normal one (noise of
standard error s, variance estimated from 16 replicates) around an AO in
(0.3, 1), and one sampled as the built-in truth samples (Bernoulli rays in
16 replicates, each pixel's count chosen by a discarded pilot at the default
tolerance, :mod:`reference.replicates`) over an image that is mostly lit,
where every ray agrees. A technique is the exact value plus known errors, so
the exact MAE, RMSE and mean error are known.
"""

import numpy as np
import pytest

from hybrid.compare.noisy_truth import UNRESOLVED, SampledTruth, error_estimates, hidden_bounds
from hybrid.truth.ambient_occlusion import TruthSampling
from reference.replicates import PILOT_SAMPLES, per_replicate_counts, rays_needed, summarise

R = 16
EVERYWHERE = {"": None}


def _normal_case(rng, error_scale, n=5000, s=0.01):
    exact = rng.uniform(0.3, 1.0, n)
    error = rng.normal(0.0, error_scale, n) if error_scale else np.zeros(n)
    truth = exact + rng.normal(0.0, s, n)
    spread = s * np.sqrt(rng.chisquare(R - 1, n) / (R - 1))
    sampled = SampledTruth.from_layers(truth, np.full(n, s), spread, np.full(n, 256.0))
    return exact + error, sampled, error


def _estimates(test, truth, regions=None, **kwargs):
    regions = regions or {"": np.ones(test.shape, bool)}
    return error_estimates(test, truth, regions, replicates=R, **kwargs)


def _sampled(rng, exact):
    """A truth of ``exact`` as the built-in adaptive truth samples it: a pilot's counts, then 16 replicates of Bernoulli rays."""
    defaults = TruthSampling()
    pilot = summarise(_replicates(rng, exact, np.full(exact.size, PILOT_SAMPLES // R)), np.full(exact.size, PILOT_SAMPLES // R))
    per_replicate = per_replicate_counts(rays_needed(pilot[0], pilot[2], pilot[3], defaults.tolerance), defaults.min_samples, defaults.max_samples)
    mean, stderr, spread, rays = summarise(_replicates(rng, exact, per_replicate), per_replicate)
    return SampledTruth.from_layers(mean, stderr, spread, rays)


def _replicates(rng, exact, per_replicate):
    """(N, R) fractions of ``per_replicate`` Bernoulli rays each; drawn only where the exact value is not 0 or 1."""
    fractions = np.repeat(exact[:, None], R, axis=1)
    partial = (exact > 0.0) & (exact < 1.0)
    m = per_replicate[partial, None]
    fractions[partial] = rng.binomial(m, exact[partial, None], (partial.sum(), R)) / m
    return fractions


def _mostly_lit_scene(rng, n=20000):
    """Exact visibilities: 90% lit, 3% umbra, 6% penumbra, 1% lit but for a sliver (0.997) the rays mostly miss."""
    exact = np.ones(n)
    kind = rng.choice(4, n, p=[0.90, 0.03, 0.06, 0.01])
    exact[kind == 1] = 0.0
    exact[kind == 2] = rng.uniform(0.05, 0.95, (kind == 2).sum())
    exact[kind == 3] = 0.997
    return exact, kind


def test_a_perfect_technique_is_unresolved_with_an_interval_from_zero_and_says_how_many_more_rays():
    test, truth, _ = _normal_case(np.random.default_rng(0), 0.0)
    out = _estimates(test, truth)
    for metric in ("mae", "rmse", "mean_error"):
        assert out[metric] == UNRESOLVED
        low, high = out[f"{metric}_interval"]
        assert low <= 0.0 <= high or low == 0.0
    assert out["mae_more_samples"] is None or out["mae_more_samples"] > 1


def test_an_error_well_above_the_noise_is_resolved_and_estimated():
    test, truth, _ = _normal_case(np.random.default_rng(1), 0.0)
    out = _estimates(test + 0.1, truth)
    assert out["mae"] == pytest.approx(0.1, abs=0.002) and out["rmse"] == pytest.approx(0.1, abs=0.002)
    assert out["mean_error"] == pytest.approx(0.1, abs=0.001)


@pytest.mark.parametrize("error_scale", [0.005, 0.02, 0.05])
def test_the_95_percent_intervals_cover_the_exact_mae_and_rmse_of_a_normal_truth(error_scale):
    """Over 200 simulated truths: the RMSE interval covers the exact RMSE about 95% of the time, the MAE one at least."""
    rng = np.random.default_rng(2)
    covered = {"mae": 0, "rmse": 0}
    trials = 200
    for _ in range(trials):
        test, truth, error = _normal_case(rng, error_scale, n=2000)
        out = _estimates(test, truth)
        exact = {"mae": np.abs(error).mean(), "rmse": np.sqrt(np.mean(error**2))}
        for metric in covered:
            low, high = out[f"{metric}_interval"]
            covered[metric] += low <= exact[metric] <= high
    assert covered["rmse"] / trials >= 0.9, covered
    assert covered["mae"] / trials >= 0.95, covered


def test_the_rmse_takes_the_truths_noise_out():
    """Against a truth with noise s, the raw RMSE of a technique with error 0.02 is sqrt(0.02^2 + s^2); the estimate is 0.02."""
    test, truth, error = _normal_case(np.random.default_rng(3), 0.02, n=20000)
    out = _estimates(test, truth)
    raw = np.sqrt(np.mean((test - truth.value) ** 2))
    exact = np.sqrt(np.mean(error**2))
    assert raw > exact * 1.1  # the noise inflates the raw figure
    assert out["rmse"] == pytest.approx(exact, rel=0.02)


def test_an_error_in_a_few_pixels_of_a_mostly_lit_image_resolves():
    """The case the all-pixel noise floor hid: right on 99% of a lit image, off by 0.1 on 1%; every lit pixel's rays agreed."""
    rng = np.random.default_rng(4)
    exact = np.ones(20000)
    truth = _sampled(rng, exact)
    assert truth.agreed.all()
    test = exact.copy()
    test[:200] = 0.9
    out = _estimates(test, truth)
    low, high = out["mae_interval"]
    assert out["mae"] == pytest.approx(0.001, rel=1e-6)
    assert 0.0 < low <= 0.001 <= high
    assert out["mean_error"] == pytest.approx(-0.001, rel=1e-6) and out["rmse"] != UNRESOLVED


@pytest.mark.parametrize("offset", [0.02, 0.1, 0.3])
def test_the_intervals_cover_the_exact_errors_of_a_truth_sampled_at_the_built_in_settings_and_resolve_when_they_should(offset):
    """Over 200 truth seeds: each 95% interval (MAE, RMSE, mean error) covers the exact value in at least 93% of them, and excludes 0 whenever the exact value is at least 3 half-widths."""
    rng = np.random.default_rng(5)
    exact, kind = _mostly_lit_scene(rng)
    shift = np.zeros(exact.size)
    wrong = rng.choice(exact.size, 300, replace=False)  # known offsets in 1.5% of the pixels, of either sign
    shift[wrong] = offset * rng.choice([-1.0, 1.0], wrong.size)
    test = np.clip(exact + shift, 0.0, 1.0)
    e = test - exact
    exact_errors = {"mae": np.abs(e).mean(), "rmse": np.sqrt(np.mean(e**2)), "mean_error": e.mean()}
    trials, covered, missed_resolution = 200, dict.fromkeys(exact_errors, 0), []
    for _ in range(trials):
        out = _estimates(test, _sampled(rng, exact))
        for metric, value in exact_errors.items():
            low, high = out[f"{metric}_interval"]
            covered[metric] += low <= value <= high
            if abs(value) >= 3 * (high - low) / 2 and out[metric] == UNRESOLVED:
                missed_resolution.append((metric, value, low, high))
    assert all(count / trials >= 0.93 for count in covered.values()), covered
    assert not missed_resolution, missed_resolution[:3]


def test_a_region_s_mae_bounds_are_its_cells_and_the_whole_image_s_are_its_regions_weighted_by_their_shares():
    rng = np.random.default_rng(6)
    exact, kind = _mostly_lit_scene(rng)
    truth = _sampled(rng, exact)
    test = np.clip(exact + rng.normal(0.0, 0.03, exact.size) * (kind == 2), 0.0, 1.0)
    domain = np.ones(exact.size, bool)
    parts = {"_umbra": kind == 1, "_penumbra": kind == 2, "_lit": (kind == 0) | (kind == 3)}
    out = _estimates(test, truth, {"": domain, **parts})
    share = {suffix: mask.mean() for suffix, mask in parts.items()}
    for end in (0, 1):
        weighted = sum(share[suffix] * out[f"mae{suffix}_interval"][end] for suffix in parts)
        assert out["mae_interval"][end] == pytest.approx(weighted, rel=1e-9)
    for metric in ("rmse", "mean_error"):  # unbiased estimators: their noise adds in quadrature, never wider than the regions' sum
        width = lambda suffix: np.diff(out[f"{metric}{suffix}_interval"])[0]  # noqa: E731
        mse = lambda suffix: np.square(out[f"{metric}{suffix}_interval"]) if metric == "rmse" else out[f"{metric}{suffix}_interval"]  # noqa: E731
        assert np.diff(mse(""))[0] <= sum(share[s] * np.diff(mse(s))[0] for s in parts) + 1e-15, (metric, width(""))


def test_an_empty_region_reads_none_and_the_others_are_unaffected():
    test, truth, _ = _normal_case(np.random.default_rng(7), 0.02, n=1000)
    everywhere, nowhere = np.ones(1000, bool), np.zeros(1000, bool)
    out = _estimates(test, truth, {"": everywhere, "_empty": nowhere})
    assert out["mae_empty"] is None and out["rmse_empty"] is None and out["mean_error_empty"] is None
    assert out["mae"] == _estimates(test, truth)["mae"]


def test_the_hidden_part_s_bound_is_the_largest_expected_miss_whatever_its_size():
    """max over q of q (1 - q)^n, found by a scan, matches the closed form; and it is below the Laplace value 1/(n + 2)."""
    q = np.linspace(0.0, 1.0, 200001)
    for n in (16, 128, 2048):
        mean, second = hidden_bounds(np.array([float(n)]))
        assert mean[0] == pytest.approx((q * (1 - q) ** n).max(), rel=1e-4)
        assert second[0] == pytest.approx((q**2 * (1 - q) ** n).max(), rel=1e-4)
        assert mean[0] < 1.0 / (n + 2)
