"""Randomised QMC with independent replicates: what every sampled truth shares (AO, area lights).

Each point's samples are ``REPLICATES`` copies of one scrambled Sobol' (or
stratified) point set, each moved by its own random toroidal shift
(Cranley & Patterson 1976), so every replicate is an unbiased estimate and
their spread an honest standard error (:func:`summarise`); where every ray
agreed the error is the Laplace bound, about 1/n. An adaptive estimate
takes its counts from a discarded pilot (:func:`rays_needed`,
:func:`per_replicate_counts`), so stopping brings no bias. The reasoning
and the measured calibration: the docstring of :mod:`reference.ambient_occlusion`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import qmc

#: Independent replicates per point: their spread is the standard error.
#: With 16, a pixel's error over its own error bar is t-distributed with 15
#: degrees of freedom, were the errors normal (a skewed pixel's are not:
#: hybrid pools error bars over neighbouring pixels, hybrid.truth.pooled_error).
REPLICATES = 16
#: Rays per point of an adaptive estimate's pilot (2 per replicate).
PILOT_SAMPLES = 32


def rays_needed(fractions: np.ndarray, per_replicate: int, tolerance: float) -> np.ndarray:
    """Rays per point for a standard error of ``tolerance``, from pilot replicate fractions (N, R)."""
    per_ray_variance = fractions.var(axis=1, ddof=1) * per_replicate
    agreeing = (fractions == 0.0).all(axis=1) | (fractions == 1.0).all(axis=1)
    # All pilot rays agreed: the Laplace-smoothed error of n agreeing rays is about 1/n.
    return np.where(agreeing, 1.0 / tolerance, per_ray_variance / tolerance**2)


def per_replicate_counts(rays: np.ndarray, min_samples: int, max_samples: int) -> np.ndarray:
    """Rays per replicate: a power of two, REPLICATES times it within [min_samples, max_samples]."""
    low = max(1, _power_of_two_at_least(math.ceil(min_samples / REPLICATES)))
    high = max(low, _power_of_two_at_most(max_samples // REPLICATES))
    wanted = np.maximum(np.ceil(rays / REPLICATES), 1.0)
    powers = np.exp2(np.ceil(np.log2(wanted))).astype(np.int64)
    return np.clip(powers, low, high)


def _power_of_two_at_least(n: int) -> int:
    return 1 << max(0, (n - 1).bit_length())


def _power_of_two_at_most(n: int) -> int:
    return 1 << max(0, n.bit_length() - 1)


def summarise(fractions: np.ndarray, per_replicate: np.ndarray):
    """(mean, stderr, spread, rays) per point from the replicates' fractions (N, R) of ``per_replicate`` rays each.

    Where every ray agreed (all escaped, or all hit) the spread is 0 though a
    small occluder can hide between n rays: there the error is the
    Laplace-smoothed one, sqrt(p~ (1 - p~) / n) with p~ = (k + 1) / (n + 2),
    about 1/n (module docstring).
    """
    replicates = fractions.shape[1]
    n = per_replicate * replicates
    mean = fractions.mean(axis=1)
    spread = fractions.std(axis=1, ddof=1) / math.sqrt(replicates)
    agreeing = (fractions == 0.0).all(axis=1) | (fractions == 1.0).all(axis=1)
    p = (mean * n + 1.0) / (n + 2.0)
    # p is outside (0, 1) only where rays disagree (weighted fractions may leave [0, 1]), and there it is unused.
    stderr = np.where(agreeing, np.sqrt(np.clip(p * (1.0 - p), 0.0, None) / n), spread)
    return mean, stderr, spread, n


def wrap(u: np.ndarray) -> np.ndarray:
    """u mod 1, in place, for u in [0, 2): the toroidal shift."""
    u -= u >= 1.0
    return u


def point_set(sequence: str, count: int, seed: np.random.SeedSequence, dimensions: int = 3) -> np.ndarray:
    """(count, dimensions) float64 points in [0, 1)^d: a scrambled Sobol' prefix (a net where ``count`` is a power of two), or a stratified set."""
    rng = np.random.default_rng(seed)
    if sequence == "sobol":
        m = max(0, math.ceil(math.log2(count)))
        sobol = qmc.Sobol(dimensions, scramble=True, **_rng_keyword(rng))
        return sobol.random_base2(m)[:count]
    # A stratified set of another size is another set: seeded by its size too.
    rng = np.random.default_rng(np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, count)))
    return _stratified_batch(count, rng)[:, :dimensions]


def _stratified_batch(size: int, rng: np.random.Generator) -> np.ndarray:
    """A jittered grid of ``size`` cells in (u1, u2), as square as ``size`` allows, and jittered Latin strata in u3."""
    rows = _nearest_divisor(size)
    cols = size // rows
    i, j = np.divmod(np.arange(size), cols)
    u1 = (i + rng.random(size)) / rows
    u2 = (j + rng.random(size)) / cols
    u3 = (rng.permutation(size) + rng.random(size)) / size
    return np.stack([u1, u2, u3], axis=1)


def _nearest_divisor(size: int) -> int:
    """The divisor of ``size`` closest to (and not above) its square root."""
    return next(d for d in range(math.isqrt(size), 0, -1) if size % d == 0)


def _rng_keyword(rng: np.random.Generator) -> dict:
    """scipy >= 1.15 takes ``rng``; older versions ``seed``."""
    import inspect

    return {"rng": rng} if "rng" in inspect.signature(qmc.Sobol).parameters else {"seed": rng}


def surface(points, normals) -> tuple[np.ndarray, np.ndarray]:
    """Points as given (float32 or float64) and unit float64 normals, validated."""
    p = np.asarray(points)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or infinite values")
    n = np.asarray(normals, dtype=np.float64)
    if n.shape != p.shape:
        raise ValueError(f"normals must have the shape of points {p.shape}, got {n.shape}")
    length = np.linalg.norm(n, axis=1, keepdims=True)
    if not np.all(np.isfinite(n)) or np.any(length == 0.0):
        raise ValueError("normals must be finite and non-zero")
    return p, n / length


def check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}; got {value!r}")


def check_count(name: str, value: int) -> None:
    if int(value) != value or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
