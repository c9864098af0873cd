"""Errors against a sampled truth: the truth's own noise taken out, each with a 95% interval.

A stochastic truth y = t + eps per pixel (eps of standard error s, unbiased
variance estimate v, from the truth's replicates) turns a technique's error
e = x - t into the observed d = x - y = e + eps. Over the n pixels of a region:

- mean error: mean(d), exactly unbiased; interval +- z sqrt(sum s^2) / n;
- RMSE: E[d^2] = e^2 + s^2, so MSE = mean(d^2) - mean(v) is unbiased; its
  variance is sum(4 e^2 s^2 + 2 s^4 (1 + 1/(R - 1))) / n^2 (the last term
  for v's own noise, R replicates), with e^2 estimated by max(d^2 - v, 0);
  RMSE = sqrt(max(MSE, 0)) and the interval's ends are square roots too;
- MAE: |e| <= E|d| <= |e| + sqrt(2/pi) s (Jensen; the folded normal), so
  the exact MAE lies in [mean|d| - sqrt(2/pi) mean(s), mean|d|] up to
  mean|d|'s own noise, +- z sqrt(sum s^2) / n; the estimate is
  mean(sqrt(max(d^2 - v, 0))), clipped into the interval.

A metric is ``"unresolved"`` only where its interval reaches zero (for the
mean error: contains it); then ``<metric>_more_samples`` says by how many
times the truth's rays would have to grow for the interval, shrinking as
1/sqrt(rays), to clear zero at the present estimate. Every metric also
reports ``<metric>_interval``. ``s`` may carry a floor where all the
truth's rays agreed (an upper bound, so the intervals stay conservative);
``v`` does not, so the subtraction stays unbiased.
"""

import math

import numpy as np

UNRESOLVED = "unresolved"
Z = 1.959964  # two-sided 95%


def error_estimates(test, truth, stderr, variance, mask, *, replicates, signed=True, suffix=""):
    """``{"mae", "mae_interval", "rmse", ...}`` of ``test - truth`` over ``mask`` (module docstring).

    ``stderr`` is the truth's standard error (s) and ``variance`` its
    unbiased variance estimate (v) per pixel; ``replicates`` is R; every
    metric's name gets ``suffix`` (``mae_halo``, ``mae_halo_interval``).
    """
    keys = ("mae", "rmse") + (("mean_error",) if signed else ())
    if not mask.any():
        return {key + suffix: None for key in keys}
    d = test[mask].astype(np.float64) - truth[mask]
    s = stderr[mask].astype(np.float64)
    v = variance[mask].astype(np.float64)
    noise = math.sqrt(np.sum(s**2)) / d.size
    e2 = np.maximum(d**2 - v, 0.0)
    out = {**_mae(d, s, e2, noise, suffix), **_rmse(d, s, v, e2, replicates, suffix)}
    if signed:
        mean = float(d.mean())
        out.update(_reported("mean_error" + suffix, mean, mean - Z * noise, mean + Z * noise, _more(abs(mean), Z * noise), signed=True))
    return out


def _mae(d, s, e2, noise, suffix):
    raw = float(np.abs(d).mean())
    below = math.sqrt(2.0 / math.pi) * float(s.mean()) + Z * noise  # how far below raw the exact MAE may lie
    low, high = raw - below, raw + Z * noise
    value = float(np.clip(np.sqrt(e2).mean(), max(low, 0.0), high))
    return _reported("mae" + suffix, value, low, high, _more(value, below))


def _rmse(d, s, v, e2, replicates, suffix):
    mse = float(np.mean(d**2) - np.mean(v))
    spread = Z * math.sqrt(np.sum(4.0 * e2 * s**2 + 2.0 * s**4 * (1.0 + 1.0 / (replicates - 1)))) / d.size
    low, high = mse - spread, mse + spread  # of the MSE; the RMSE's ends are their square roots
    root = lambda x: math.sqrt(x) if x > 0 else x  # noqa: E731  (a non-positive end stays as it is: unresolved)
    return _reported("rmse" + suffix, math.sqrt(max(mse, 0.0)), root(low), math.sqrt(max(high, 0.0)), _more(mse, spread))


def _more(value, width):
    """How many times more truth rays shrink ``width`` (as 1/sqrt(rays)) below ``value``; None if no error is seen."""
    return (width / value) ** 2 if value > 0 else None


def _reported(key, value, low, high, more_samples, *, signed=False):
    """The metric, its interval, and where it is unresolved, how many more truth rays would resolve it."""
    resolved = (low > 0 or high < 0) if signed else low > 0
    out = {key: value if resolved else UNRESOLVED, f"{key}_interval": [low if signed else max(low, 0.0), high]}
    if not resolved:
        out[f"{key}_more_samples"] = more_samples
    return out
