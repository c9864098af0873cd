"""Randomised QMC with independent replicates: what every sampled truth shares (AO, area lights).

Each point's samples are ``REPLICATES`` copies of one rank-1 lattice,
scrambled Sobol' or stratified point set, each moved by its own random toroidal shift
(Cranley & Patterson 1976), so every replicate is an unbiased estimate and
their spread an honest standard error (:func:`summarise`); where every ray
agreed the error is the Laplace bound, about 1/n. An adaptive estimate
takes its counts from a discarded pilot (:func:`rays_needed`,
:func:`per_replicate_counts`), so stopping brings no bias. The pilot draws
from one fixed stream whatever the truth's seed (:func:`pilot_stream`), so
what it chooses, the counts and the regions the comparisons pick with its
estimate (``selection``), belongs to the geometry, not to a seed; the
estimate draws from the seed's own stream (:func:`estimate_stream`), never
the pilot's. The reasoning and the measured calibration: the docstring of
:mod:`reference.ambient_occlusion`.

The shifts come from a counter-based generator, SplitMix64 (G. Steele,
D. Lea, C. Flood, "Fast splittable pseudorandom number generators",
OOPSLA 2014) evaluated once per row, its output split into the row's two
24-bit shifts (the second a turn, taken as its cosine and sine): a row's
shifts depend on its index and the seed alone, so any chunk of rows can
draw its own on a worker thread, in any order, and get the same bits.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from ._jit import njit  # numba imported when a kernel first runs

from .ray_offset import vector_lengths

#: Independent replicates per point: their spread is the standard error.
#: With 16, a pixel's error over its own error bar is t-distributed with 15
#: degrees of freedom, were the errors normal (a skewed pixel's are not:
#: hybrid pools error bars over neighbouring pixels, hybrid.truth.pooled_error).
REPLICATES = 16
#: Rays per point of an adaptive estimate's pilot (2 per replicate).
PILOT_SAMPLES = 32
#: The pilot's seed, the same for every truth seed: seeded with the truth's,
#: the regions it picks (``selection``) moved with the seed, which a
#: region's error interval leaves out (``rmse_occluded`` alarmed in 14 of
#: 100 seeds at a 1% level: benchmarks/regress_false_alarms.py). 0 keeps
#: every truth at seed 0, the default, as it was.
PILOT_SEED = 0


def estimate_stream(seed: int) -> np.random.SeedSequence:
    """The seed of an estimate's point set and shifts for the truth ``seed``: its child 0 (a pilot's is child 1, of ``PILOT_SEED``, so never an estimate's)."""
    return np.random.SeedSequence(seed, spawn_key=(0,))


def pilot_stream() -> np.random.SeedSequence:
    """The seed of every pilot's point set and shifts: child 1 of ``PILOT_SEED``, whatever the truth's seed."""
    return np.random.SeedSequence(PILOT_SEED, spawn_key=(1,))


def rays_needed(mean: np.ndarray, spread: np.ndarray, rays: np.ndarray, tolerance: float) -> np.ndarray:
    """Rays per point for a standard error of ``tolerance``, from a pilot's :func:`summarise`: its mean, spread and rays per point."""
    per_ray_variance = spread**2 * rays  # spread^2 = Var(x_j) / R, and Var(x_j) * rays_per_replicate is a ray's
    agreeing = (spread == 0.0) & ((mean == 0.0) | (mean == 1.0))
    # All pilot rays agreed: the Laplace-smoothed error of n agreeing rays is about 1/n.
    return np.where(agreeing, 1.0 / tolerance, per_ray_variance / tolerance**2)


def per_replicate_counts(rays: np.ndarray, min_samples: int, max_samples: int, replicates: int = REPLICATES) -> np.ndarray:
    """Rays per replicate: a power of two, ``replicates`` times it within [min_samples, max_samples]."""
    low = max(1, _power_of_two_at_least(math.ceil(min_samples / replicates)))
    high = max(low, _power_of_two_at_most(max_samples // replicates))
    wanted = np.maximum(np.ceil(rays / replicates), 1.0)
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
    about 1/n (module docstring). With one replicate there is no spread to
    measure: ``spread`` and the error of disagreeing rays are NaN.
    """
    x = np.ascontiguousarray(fractions, dtype=np.float64)
    n = np.asarray(per_replicate, dtype=np.int64) * x.shape[1]
    mean, stderr, spread = (np.empty(len(x)) for _ in range(3))
    summarise_rows(x, n, mean, stderr, spread)
    return mean, stderr, spread, n


@njit(nogil=True, cache=True, fastmath={"reassoc"})
def summarise_rows(x, n, mean, stderr, spread):  # pragma: no cover - compiled
    """:func:`summarise` of fractions ``x`` (N, R) of ``n`` rays in all per point, into ``mean``, ``stderr`` and ``spread`` (N,), one pass per point.

    The sums over a point's replicates may be reassociated (their order is
    fixed at compile time, so results stay reproducible): summed one after
    the other they are a chain of dependent adds, several times slower.
    """
    replicates = x.shape[1]
    for i in range(x.shape[0]):
        total, agreeing_0, agreeing_1 = 0.0, True, True
        for j in range(replicates):
            total += x[i, j]
            agreeing_0 &= x[i, j] == 0.0
            agreeing_1 &= x[i, j] == 1.0
        mean[i] = m = total / replicates
        squares = 0.0
        for j in range(replicates):
            squares += (x[i, j] - m) * (x[i, j] - m)
        spread[i] = math.sqrt(squares / (replicates - 1) / replicates) if replicates > 1 else math.nan
        if agreeing_0 or agreeing_1:
            p = (m * n[i] + 1.0) / (n[i] + 2.0)
            stderr[i] = math.sqrt(p * (1.0 - p) / n[i])
        else:
            stderr[i] = spread[i]


#: SplitMix64's increment, 2^64 over the golden ratio, and its output mix (Steele, Lea & Flood 2014).
_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX_1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX_2 = np.uint64(0x94D049BB133111EB)


def stream_key(seed: np.random.SeedSequence) -> np.uint64:
    """The 64-bit key of the shift stream of ``seed``: :func:`row_shifts` draws from it."""
    return seed.generate_state(1, np.uint64)[0]


@njit(nogil=True, cache=True, error_model="numpy")
def row_shifts(points, key, out):  # pragma: no cover - compiled
    """Shifts of the rows ``points[i] * R + j`` into ``out[:, j, i]`` (``out`` (3, R, P)): per row a uniform shift u in [0, 1), and the cosine and sine of an independent uniform turn 2 pi v.

    u and v are float32 with 24 random bits each, the top and the next 24
    bits of SplitMix64's output at counter ``row + 1`` of the stream
    ``key``; the turn's cosine and sine are :func:`turn`'s.
    """
    replicates = out.shape[1]
    for j in range(replicates):
        for i in range(points.shape[0]):
            z = key + np.uint64(points[i] * replicates + j + 1) * _GAMMA
            z = (z ^ (z >> np.uint64(30))) * _MIX_1
            z = (z ^ (z >> np.uint64(27))) * _MIX_2
            z = z ^ (z >> np.uint64(31))
            out[0, j, i] = np.float32(z >> np.uint64(40)) * np.float32(2.0**-24)
            out[1, j, i], out[2, j, i] = turn(np.int64((z >> np.uint64(16)) & np.uint64(0xFFFFFF)))


#: 2 pi / 2^24 in float32 (2 pi rounded, times a power of two).
_TURN_STEP = np.float32(2.0 * np.pi) * np.float32(2.0**-24)


@njit(nogil=True, cache=True, error_model="numpy")
def turn(m):  # pragma: no cover - compiled
    """cos and sin of the angle 2 pi m / 2^24 for an integer 0 <= m < 2^24, in float32, to about an ulp.

    The nearest quarter turn n = round(4 m / 2^24) is taken off exactly, in
    integers; the rest, within an eighth of a turn, goes through the
    minimax polynomials of Cephes' ``sinf`` and ``cosf`` (S. L. Moshier,
    *Methods and Programs for Mathematical Functions*, 1989) and the
    quarter turn swaps and negates them. Nothing branches, so a loop over
    rows runs on SIMD registers, where numpy's cos and sin over the rows
    took about a quarter of the AO truth's own time.
    """
    n = (m + (1 << 21)) >> 22
    x = np.float32(m - (n << 22)) * _TURN_STEP  # exact rest in [-2^21, 2^21], rounded once here
    z = x * x
    s = ((np.float32(-1.9515295891e-4) * z + np.float32(8.3321608736e-3)) * z - np.float32(1.6666654611e-1)) * z * x + x
    c = ((np.float32(2.443315711809948e-5) * z - np.float32(1.388731625493765e-3)) * z + np.float32(4.166664568298827e-2)) * z * z - np.float32(0.5) * z + np.float32(1.0)
    quarter = n & 3  # cos, sin of n quarter turns plus x: (c, s), (-s, c), (-c, -s), (s, -c)
    cos = s if quarter & 1 else c
    sin = c if quarter & 1 else s
    cos = -cos if (quarter + 1) & 2 else cos
    sin = -sin if quarter & 2 else sin
    return cos, sin


def wrap(u: np.ndarray) -> np.ndarray:
    """u mod 1, in place, for u in [0, 2): the toroidal shift."""
    u -= u >= 1.0
    return u


def point_set(sequence: str, count: int, seed: np.random.SeedSequence, dimensions: int = 3) -> np.ndarray:
    """(count, dimensions) float64 points in [0, 1)^d: a scrambled Sobol' prefix (a net where ``count`` is a power of two), a stratified set, or (2D only) the rank-1 lattice of :func:`lattice_generator` (the same for every seed: the rows' shifts randomise it)."""
    if sequence == "lattice":
        if dimensions != 2:
            raise ValueError(f"the lattice point set is two-dimensional, not {dimensions}")
        i = np.arange(count, dtype=np.int64)
        return np.stack([i / count, (i * lattice_generator(count)) % count / count], axis=1)
    rng = np.random.default_rng(seed)
    if sequence == "sobol":
        from scipy.stats import qmc  # on use: scipy.stats costs most of a second to import, and a hard-shadow run never samples

        m = max(0, math.ceil(math.log2(count)))
        sobol = qmc.Sobol(dimensions, scramble=True, **_rng_keyword(qmc, rng))
        return sobol.random_base2(m)[:count]
    # A stratified set of another size is another set: seeded by its size too.
    rng = np.random.default_rng(np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, count)))
    return _stratified_batch(count, rng)[:, :dimensions]


@functools.lru_cache(maxsize=256)
def lattice_generator(count: int) -> int:
    """The generator g of the rank-1 lattice ``{(i / n, i g / n mod 1)}``, ``n = count``: among the g coprime to n, the one whose ratio g / n has the smallest largest partial quotient in its continued fraction (ties: the smallest sum of them).

    Small partial quotients make a lattice good in both directions at once
    (its Zaremba index, the figure of merit of two-dimensional lattice
    rules, is within a factor of about the largest partial quotient of n:
    Niederreiter 1992, ch. 5); the Fibonacci lattice, all ones, is the
    best there is. Every g up to n/2 is tried where n is at most 8192
    (g and n - g make mirrored lattices), otherwise a window around n/phi,
    whose continued fraction is all ones. Integers throughout, so the
    choice is the same on every machine.
    """
    if count <= 2:
        return 1
    if count <= 8192:
        candidates = range(1, count // 2 + 1)
    else:
        middle = round(count / ((1 + math.sqrt(5)) / 2))
        candidates = range(max(1, middle - 4096), min(count - 1, middle + 4096) + 1)
    best, best_key = 1, None
    for g in candidates:
        if math.gcd(g, count) != 1:
            continue
        key = _partial_quotients(g, count)
        if best_key is None or key < best_key:
            best, best_key = g, key
    return best


def _partial_quotients(g: int, n: int) -> tuple[int, int]:
    """(largest, sum) of the partial quotients of the continued fraction of g / n."""
    largest = total = 0
    while g:
        q, (g, n) = n // g, (n % g, g)
        largest, total = max(largest, q), total + q
    return largest, total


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


def _rng_keyword(qmc, rng: np.random.Generator) -> dict:
    """scipy >= 1.15 takes ``rng``; older versions ``seed``."""
    import inspect

    return {"rng": rng} if "rng" in inspect.signature(qmc.Sobol).parameters else {"seed": rng}


def surface_rows(points, normals) -> tuple[np.ndarray, np.ndarray]:
    """Points and normals as float (N, 3) arrays (float32 and float64 kept, others made float64), their shapes checked but not their values.

    For callers whose compiled loops check the values as they read them
    (the AO truth's chunks).
    """
    p, n = np.asarray(points), np.asarray(normals)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    if n.shape != p.shape:
        raise ValueError(f"normals must have the shape of points {p.shape}, got {n.shape}")
    return tuple(a if a.dtype in (np.float32, np.float64) else a.astype(np.float64) for a in (p, n))


def surface(points, normals) -> tuple[np.ndarray, np.ndarray]:
    """Points as given (float32 or float64) and unit float64 normals, validated."""
    p, n = surface_rows(points, normals)
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or infinite values")
    n = n.astype(np.float64, copy=False)
    length = vector_lengths(*n.T)
    if not np.all(np.isfinite(length)) or np.any(length == 0.0):
        raise ValueError("normals must be finite and non-zero")
    return p, n / length[:, None]


def check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}; got {value!r}")


def check_count(name: str, value: int) -> None:
    if int(value) != value or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
