"""Errors against a sampled truth: the truth's own noise taken out, each with a 95% interval.

A stochastic truth y = t + eps per pixel (eps of standard error s, unbiased
variance estimate v, from the truth's replicates) turns a technique's error
e = x - t into the observed d = x - y = e + eps. Over the n pixels of a region:

- mean error: mean(d), exactly unbiased; interval +- z sqrt(sum s^2) / n;
- RMSE: E[d^2] = e^2 + s^2, so MSE = mean(d^2) - mean(v) is unbiased; its
  variance is sum(4 e^2 s^2 + 2 s^4 (1 + 1/(R - 1))) / n^2 (the last term
  for v's own noise, R replicates), with e^2 estimated by max(d^2 - v, 0);
  RMSE = sqrt(max(MSE, 0)) and the interval's ends are square roots too;
- MAE: the estimate is mean(sqrt(max(d^2 - v, 0))), clipped into its
  interval. The interval is a sum of bounds taken per *stratum* and each
  clipped at zero there, since |e| >= 0 holds in every stratum. The strata
  are the cells of the regions the caller names (every region is a union of
  them, so a region's bounds are the sums of its cells' and the whole
  image's interval is its regions' intervals weighted by their shares),
  each split in two:

  - *mixed* pixels, where the truth's rays disagreed: |e| <= E|d| <= |e| +
    sqrt(2/pi) s (Jensen; the folded normal), so the stratum's sum of |e|
    lies in [sum|d| - sqrt(2/pi) sum(s), sum|d|], +- z sqrt(sum s^2) for
    sum|d|'s own noise;
  - *agreed* pixels, where every ray escaped or every ray hit: the truth is
    exactly 0 or 1 but for a part h >= 0 hidden between the rays, on one
    side only (t = 1 - h, or t = h). A hidden part of measure q (weight at
    most w) stays hidden with probability at most (1 - q)^n, so whatever q
    is, E[h; all agreed] <= w max_q q (1 - q)^n = w / (n + 1) (n / (n + 1))^n,
    about w / (e n), and E[h^2; all agreed] <= w^2 (2 / (n + 2))^2 (n / (n + 2))^n:
    the stratum's sum of h is at most the sum of the first plus z times the
    root of the sum of the second (:func:`hidden_bounds`). |e| <= |d| + h
    everywhere; |e| >= |d| - h only where x lies on the hidden side of y
    (x < y = 1, x > y = 0), and |e| >= |d| elsewhere. Since |e| >= 0 too,
    |e| >= |d| - min(h, |d|), and E min(h, |d|) <= min(E h, |d|) (Jensen),
    so the hidden part taken off a pixel never exceeds its own |d|: a value
    a rounding below 1 (1 - 6e-8 over open ground) costs the lower end no
    more than that rounding. A technique that
    agrees with the truth where nothing happens therefore costs the lower
    end nothing, and there is no standard error to subtract.

A metric is ``"unresolved"`` only where its interval reaches zero (for the
mean error: contains it); then ``<metric>_more_samples`` says by how many
times the truth's rays would have to grow for the interval to clear zero at
the present estimate: for the RMSE and mean error, whose widths shrink as
1/sqrt(rays); for the MAE, the fewest over its strata, a mixed stratum's
deficit shrinking as 1/sqrt(rays) and an agreed one's as 1/rays. Every
metric also reports ``<metric>_interval``.
"""

import math
from dataclasses import dataclass

import numpy as np

UNRESOLVED = "unresolved"
Z = 1.959964  # two-sided 95%
FOLDED = math.sqrt(2.0 / math.pi)  # E|eps| / s of a normal eps


@dataclass(frozen=True)
class SampledTruth:
    """A sampled truth per pixel (arrays of one shape): its value y, standard error s, variance estimate v, and what hides where every ray agreed.

    ``agreed`` marks the pixels where every ray agreed (y is 0 or 1, no
    spread); ``hidden`` and ``hidden_var`` bound the mean and the second
    moment of the part of the truth the rays may have missed there
    (:func:`hidden_bounds`).
    """

    value: np.ndarray
    stderr: np.ndarray
    variance: np.ndarray
    agreed: np.ndarray
    hidden: np.ndarray
    hidden_var: np.ndarray

    @classmethod
    def from_layers(cls, value, stderr, spread, samples, *, weight=1.0):
        """From a truth's layers: ``spread`` (v = spread²) and ``samples`` (rays per pixel); ``weight`` is the largest a ray's share can weigh (AO: 2)."""
        spread = np.asarray(spread, dtype=np.float64)
        agreed = (spread == 0.0) & ((value == 0.0) | (value == 1.0))
        hidden, hidden_var = hidden_bounds(np.asarray(samples, dtype=np.float64), weight)
        return cls(value, stderr, spread**2, agreed, hidden, hidden_var)

    def joint(self, other):
        """The truth of ``other`` as seen from ``self`` (a difference of two truths): noise and hidden parts of both."""
        return SampledTruth(
            other.value,
            np.hypot(self.stderr, other.stderr),
            self.variance + other.variance,
            self.agreed & other.agreed,
            self.hidden + other.hidden,
            (np.sqrt(self.hidden_var) + np.sqrt(other.hidden_var)) ** 2,
        )


def hidden_bounds(samples, weight=1.0):
    """Bounds on E[h; all agreed] and E[h²; all agreed] of a part h the ``samples`` rays may all have missed (module docstring), whatever its size."""
    n = np.maximum(samples, 1.0)
    mean = weight / (n + 1.0) * (n / (n + 1.0)) ** n
    second = (weight * 2.0 / (n + 2.0)) ** 2 * (n / (n + 2.0)) ** n
    return mean, second


def error_estimates(test, truth, regions, *, replicates, signed=True):
    """``{"mae", "mae_interval", "rmse", ..., "mae_umbra", ...}`` of ``test - truth`` over each region (module docstring).

    ``truth`` is a :class:`SampledTruth`; ``regions`` maps a metric suffix
    to its (H, W) bool mask (``{"": domain, "_umbra": ...}``); ``replicates``
    is R. An empty region's metrics are None.
    """
    keys = ("mae", "rmse") + (("mean_error",) if signed else ())
    union = np.logical_or.reduce(list(regions.values()))
    if not union.any():
        return {key + suffix: None for suffix in regions for key in keys}
    pixels = _Pixels(test, truth, union)
    cells = pixels.cells([mask[union] for mask in regions.values()])
    out = {}
    for suffix, mask in regions.items():
        inside = mask[union]
        if not inside.any():
            out.update({key + suffix: None for key in keys})
            continue
        out.update(_mae(pixels, cells, inside, suffix))
        out.update(_rmse(pixels, inside, replicates, suffix))
        if signed:
            out.update(_mean_error(pixels, inside, suffix))
    return out


class _Pixels:
    """The compared pixels' differences and the truth's error terms, flattened over the regions' union."""

    def __init__(self, test, truth, union):
        x = test[union].astype(np.float64)
        y = truth.value[union].astype(np.float64)
        self.d = x - y
        self.s = truth.stderr[union].astype(np.float64)
        self.v = truth.variance[union].astype(np.float64)
        self.agreed = truth.agreed[union]
        self.hidden_side = self.agreed & (((y == 1.0) & (x < 1.0)) | ((y == 0.0) & (x > 0.0)))
        self.hidden, self.hidden_var = truth.hidden[union], truth.hidden_var[union]
        # What the lower end may take off a pixel on the hidden side: never more than its |d| (module docstring).
        self.hidden_below, self.hidden_below_var = np.minimum(self.hidden, np.abs(self.d)), np.minimum(self.hidden_var, self.d**2)
        self.e2 = np.maximum(self.d**2 - self.v, 0.0)

    def cells(self, masks):
        """Each pixel's stratum: its cell of the regions' masks, agreed or mixed (an index into :class:`_Cells`)."""
        code = np.zeros(self.d.size, dtype=np.int64)
        for bit, mask in enumerate([self.agreed, *masks]):
            code |= mask.astype(np.int64) << bit
        return _Cells(self, np.unique(code, return_inverse=True)[1].ravel())


class _Cells:
    """Per stratum: its pixel count, sum|d|, sum of the MAE estimate, and how far below and above sum|d| the exact sum|e| may lie."""

    def __init__(self, pixels, label):
        self.label = label
        total = lambda values: np.bincount(label, weights=values)  # noqa: E731
        agreed = total(pixels.agreed.astype(np.float64)) > 0  # a stratum is all agreed or all mixed
        mixed_noise = Z * np.sqrt(total(np.where(pixels.agreed, 0.0, pixels.s**2)))
        jensen = FOLDED * total(np.where(pixels.agreed, 0.0, pixels.s))
        hidden_below = total(np.where(pixels.hidden_side, pixels.hidden_below, 0.0)) + Z * np.sqrt(total(np.where(pixels.hidden_side, pixels.hidden_below_var, 0.0)))
        hidden_above = total(np.where(pixels.agreed, pixels.hidden, 0.0)) + Z * np.sqrt(total(np.where(pixels.agreed, pixels.hidden_var, 0.0)))
        self.agreed = agreed
        self.abs_d = total(np.abs(pixels.d))
        self.estimate = total(np.sqrt(pixels.e2))
        self.below = np.where(agreed, hidden_below, jensen + mixed_noise)
        self.above = np.where(agreed, hidden_above, mixed_noise)

    def within(self, inside):
        """The strata of the pixels ``inside`` (a region is a union of strata)."""
        return np.unique(self.label[inside])


def _mae(pixels, cells, inside, suffix):
    n = int(inside.sum())
    own = cells.within(inside)
    low = float(np.maximum(cells.abs_d[own] - cells.below[own], 0.0).sum()) / n
    high = float((cells.abs_d[own] + cells.above[own]).sum()) / n
    value = float(np.clip(cells.estimate[own].sum() / n, low, high))
    return _reported("mae" + suffix, value, low, high, _mae_more(cells, own))


def _mae_more(cells, own):
    """The fewest times more truth rays for one stratum's lower end to clear zero (module docstring); None if no error is seen."""
    estimate, below, agreed = cells.estimate[own], cells.below[own], cells.agreed[own]
    seen = estimate > 0
    if not seen.any():
        return None
    ratio = below[seen] / estimate[seen]
    return float(np.min(np.where(agreed[seen], ratio, ratio**2)))


def _rmse(pixels, inside, replicates, suffix):
    d, s, v, e2 = pixels.d[inside], pixels.s[inside], pixels.v[inside], pixels.e2[inside]
    mse = float(np.mean(d**2) - np.mean(v))
    spread = Z * math.sqrt(np.sum(4.0 * e2 * s**2 + 2.0 * s**4 * (1.0 + 1.0 / (replicates - 1)))) / d.size
    low, high = mse - spread, mse + spread  # of the MSE; the RMSE's ends are their square roots
    root = lambda x: math.sqrt(x) if x > 0 else x  # noqa: E731  (a non-positive end stays as it is: unresolved)
    return _reported("rmse" + suffix, math.sqrt(max(mse, 0.0)), root(low), math.sqrt(max(high, 0.0)), _more(mse, spread))


def _mean_error(pixels, inside, suffix):
    d, s = pixels.d[inside], pixels.s[inside]
    mean, noise = float(d.mean()), Z * math.sqrt(np.sum(s**2)) / d.size
    return _reported("mean_error" + suffix, mean, mean - noise, mean + noise, _more(abs(mean), noise), signed=True)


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
