"""Errors against a sampled truth (hybrid.compare.noisy_truth): noise taken out, intervals that cover.

Each case simulates a truth with known per-pixel noise (normal, standard
error s, variance estimated from 16 replicates) around an exact AO, and a
technique with a known error, so the exact MAE and RMSE are known.
"""

import numpy as np
import pytest

from hybrid.compare.noisy_truth import UNRESOLVED, error_estimates

R = 16


def _case(rng, error_scale, n=5000, s=0.01):
    exact = rng.uniform(0.3, 1.0, n)
    error = rng.normal(0.0, error_scale, n) if error_scale else np.zeros(n)
    truth = exact + rng.normal(0.0, s, n)
    variance = s**2 * rng.chisquare(R - 1, n) / (R - 1)
    stderr = np.full(n, s)
    return exact + error, truth, stderr, variance, error


def test_a_perfect_technique_is_unresolved_with_an_interval_from_zero_and_says_how_many_more_rays():
    test, truth, stderr, variance, _ = _case(np.random.default_rng(0), 0.0)
    out = error_estimates(test, truth, stderr, variance, np.ones(test.shape, bool), replicates=R)
    for metric in ("mae", "rmse", "mean_error"):
        assert out[metric] == UNRESOLVED
        low, high = out[f"{metric}_interval"]
        assert low <= 0.0 <= high or low == 0.0
    assert out["mae_more_samples"] is None or out["mae_more_samples"] > 1


def test_an_error_well_above_the_noise_is_resolved_and_estimated():
    test, truth, stderr, variance, error = _case(np.random.default_rng(1), 0.0)
    test = test + 0.1
    out = error_estimates(test, truth, stderr, variance, np.ones(test.shape, bool), replicates=R)
    assert out["mae"] == pytest.approx(0.1, abs=0.002) and out["rmse"] == pytest.approx(0.1, abs=0.002)
    assert out["mean_error"] == pytest.approx(0.1, abs=0.001)


@pytest.mark.parametrize("error_scale", [0.005, 0.02, 0.05])
def test_the_95_percent_intervals_cover_the_exact_mae_and_rmse(error_scale):
    """Over 200 simulated truths: the RMSE interval covers the exact RMSE about 95% of the time, the MAE one at least."""
    rng = np.random.default_rng(2)
    covered = {"mae": 0, "rmse": 0}
    trials = 200
    for _ in range(trials):
        test, truth, stderr, variance, error = _case(rng, error_scale, n=2000)
        out = error_estimates(test, truth, stderr, variance, np.ones(test.shape, bool), replicates=R)
        exact = {"mae": np.abs(error).mean(), "rmse": np.sqrt(np.mean(error**2))}
        for metric in covered:
            low, high = out[f"{metric}_interval"]
            covered[metric] += low <= exact[metric] <= high
    assert covered["rmse"] / trials >= 0.9, covered
    assert covered["mae"] / trials >= 0.95, covered


def test_the_rmse_takes_the_truths_noise_out():
    """Against a truth with noise s, the raw RMSE of a technique with error 0.02 is sqrt(0.02^2 + s^2); the estimate is 0.02."""
    test, truth, stderr, variance, error = _case(np.random.default_rng(3), 0.02, n=20000)
    out = error_estimates(test, truth, stderr, variance, np.ones(test.shape, bool), replicates=R)
    raw = np.sqrt(np.mean((test - truth) ** 2))
    exact = np.sqrt(np.mean(error**2))
    assert raw > exact * 1.1  # the noise inflates the raw figure
    assert out["rmse"] == pytest.approx(exact, rel=0.02)
