"""Ray-traced ambient occlusion: hemisphere sampling with a per-point standard error.

From a surface point ``p`` with normal ``n``, ambient occlusion is the
weighted fraction of the hemisphere around ``n`` from which the environment
is visible within a distance ``r`` (see ``DESIGN.md``, *Ambient occlusion*)::

    AO(p) = 1 - integral over the hemisphere of  w(t(omega)) * q(omega) d omega

``t(omega)`` is the distance to the first hit along ``omega`` (``inf`` on a
miss) and ``q`` is the weighting:

- ``uniform``: ``q = 1 / (2 pi)``, every direction counts the same (the
  classic definition, Zhukov et al. 1998; Landis 2002);
- ``cosine``: ``q = cos(theta) / pi``, directions count by their projected
  solid angle, as ambient light on a Lambertian surface does (the
  definition GTAO estimates: Jimenez et al. 2016).

``w`` is the *falloff*: how much a hit at distance ``t`` occludes. ``none``
is the step ``w = [t < r]`` of the classic definition; ``linear``
(``1 - t/r``) and ``quadratic`` (``1 - (t/r)^2``, the attenuation of HBAO:
Bavoil, Sainz & Dimitrov 2008) fade distant occluders out.

Estimator
---------
Each sample is a direction drawn from the weighting's density (so the
weight cancels) and a ray *length* ``s`` drawn so that ``P(s > t) = w(t)``:
``s = r`` for ``none``, ``s = r u`` for ``linear``, ``s = r sqrt(u)`` for
``quadratic``. One Embree occlusion query on ``[0, s]`` then is a Bernoulli
variable with mean ``1 - AO`` for every definition, so the estimate is the
fraction of unoccluded rays and its standard error is the binomial one,
``sqrt(p (1 - p) / (n - 1))``. (It is also what an SSAO kernel of points
at distances ``s`` estimates, up to its screen-space approximations; see
Loos & Sloan 2010 for the volumetric view.)

The ``n`` samples of a point are a shared low-discrepancy or stratified
point set in ``[0, 1)^3`` (direction u1, azimuth u2, length u3) moved by a
per-point random toroidal shift (Cranley & Patterson 1976), so that every
point gets an unbiased, independent estimate and neighbouring pixels show
no correlated pattern:

- ``sobol``: an Owen-scrambled Sobol' sequence (``scipy.stats.qmc``);
  consecutive blocks of a power of two are nets, so batches stay balanced;
- ``stratified``: per batch, a jittered grid in (u1, u2) and jittered
  Latin strata in u3.

Stratified sampling never has a larger variance than independent
sampling, so there the binomial standard error is conservative; the Sobol'
set has no such guarantee but does better in practice (the closed-form
tests see errors of a tenth of it). Everything is seeded: the same inputs
and seed give bit-identical results, whatever the thread count.

The adaptive mode samples each point in batches until its standard error
is at most a tolerance or ``max_samples`` is reached. All samples agreeing
gives a sample standard error of 0, so a point also keeps sampling until
the Laplace-smoothed error ``sqrt(p~(1 - p~)/n)``, ``p~ = (k + 1)/(n + 2)``,
is within the tolerance: it cannot stop on a lucky run.

References
----------
S. Zhukov, A. Iones, G. Kronin, "An ambient light illumination model",
Rendering Techniques 1998. H. Landis, "Production-ready global
illumination", SIGGRAPH 2002 course 16. L. Bavoil, M. Sainz, R. Dimitrov,
"Image-space horizon-based ambient occlusion", SIGGRAPH 2008 talks.
J. Jimenez, X. Wu, A. Pesce, A. Jarabo, "Practical real-time strategies
for accurate indirect occlusion", SIGGRAPH 2016 course. B. Loos,
P.-P. Sloan, "Volumetric obscurance", I3D 2010. R. Cranley, T. Patterson,
"Randomization of number theoretic methods for multiple integration", SIAM
J. Numer. Anal. 13(6), 1976. A. Owen, "Scrambled net variance for
integrals of smooth functions", Ann. Statist. 25(4), 1997. T. Duff et al.,
"Building an orthonormal basis, revisited", JCGT 6(1), 2017.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from .embree_scene import TraceScene
from .ray_offset import offset_ray_origin

__all__ = [
    "AOEstimate",
    "FALLOFFS",
    "SEQUENCES",
    "WEIGHTINGS",
    "adaptive_ambient_occlusion",
    "ambient_occlusion",
]

WEIGHTINGS = ("uniform", "cosine")
FALLOFFS = ("none", "linear", "quadratic")
SEQUENCES = ("sobol", "stratified")

#: Rays traced per work item: large enough that numpy's per-call overhead
#: is small, small enough that a chunk's arrays stay in cache.
RAYS_PER_CHUNK = 65536
#: Batch size of the adaptive mode, and its default first batch.
DEFAULT_BATCH = 32
#: Dimensions of a sample: direction (u1), azimuth (u2), ray length (u3).
SAMPLE_DIMENSIONS = 3


@dataclass(frozen=True)
class AOEstimate:
    """Per-point ambient occlusion with its standard error.

    Attributes
    ----------
    ao : (N,) float64
        Estimated AO in [0, 1] (1 = fully open).
    stderr : (N,) float64
        Standard error of ``ao``: ``sqrt(ao (1 - ao) / (n - 1))``; 0 where
        every sample agreed.
    samples : (N,) int64
        Rays traced for each point.
    """

    ao: np.ndarray
    stderr: np.ndarray
    samples: np.ndarray

    @property
    def rays(self) -> int:
        """Rays traced in all."""
        return int(self.samples.sum())


def ambient_occlusion(
    scene: TraceScene,
    points,
    normals,
    *,
    radius: float = math.inf,
    samples: int = 64,
    weighting: str = "uniform",
    falloff: str = "none",
    sequence: str = "sobol",
    seed: int = 0,
    threads: int | None = None,
) -> AOEstimate:
    """Ambient occlusion at surface points, ``samples`` rays each.

    Parameters
    ----------
    scene : TraceScene
    points : (N, 3) float
        Surface points (as the G-buffer holds them).
    normals : (N, 3) float
        Normals on the side the hemisphere lies (any length but zero).
    radius : float
        Maximum ray length ``r`` (``inf`` allowed only without falloff).
    samples : int
        Rays per point; a power of two keeps a Sobol' set balanced.
    weighting : {"uniform", "cosine"}
    falloff : {"none", "linear", "quadratic"}
    sequence : {"sobol", "stratified"}
    seed : int
        Seed of the point set and the per-point shifts.
    threads : int, optional
        Worker threads; the scene's by default.
    """
    _check_count("samples", samples)
    sampler = _Sampler(scene, points, normals, radius, weighting, falloff, sequence, seed, samples)
    every = np.arange(sampler.n_points)
    unoccluded = sampler.trace(every, 0, samples, threads)
    counts = np.full(sampler.n_points, samples, dtype=np.int64)
    return _estimate(unoccluded, counts)


def adaptive_ambient_occlusion(
    scene: TraceScene,
    points,
    normals,
    *,
    tolerance: float,
    max_samples: int,
    min_samples: int = DEFAULT_BATCH,
    batch: int = DEFAULT_BATCH,
    radius: float = math.inf,
    weighting: str = "uniform",
    falloff: str = "none",
    sequence: str = "sobol",
    seed: int = 0,
    threads: int | None = None,
) -> AOEstimate:
    """Ambient occlusion sampled per point until its standard error is at most ``tolerance``.

    Every point gets ``min_samples`` rays; then, in rounds of ``batch`` rays,
    each point whose standard error (sample and Laplace-smoothed, see the
    module docstring) exceeds ``tolerance`` gets more, up to ``max_samples``.
    The samples of a point are the first ones of the same sequence the
    fixed-count :func:`ambient_occlusion` uses, so both agree where they
    trace the same count. Other parameters as there.
    """
    for name, value in (("min_samples", min_samples), ("batch", batch), ("max_samples", max_samples)):
        _check_count(name, value)
    if min_samples > max_samples:
        raise ValueError(f"min_samples ({min_samples}) must not exceed max_samples ({max_samples})")
    if not tolerance > 0.0:
        raise ValueError(f"tolerance must be positive, got {tolerance!r}")
    sampler = _Sampler(scene, points, normals, radius, weighting, falloff, sequence, seed, max_samples, batch)
    counts = np.zeros(sampler.n_points, dtype=np.int64)
    unoccluded = np.zeros(sampler.n_points, dtype=np.int64)
    active = np.arange(sampler.n_points)
    start, size = 0, min_samples
    while active.size:
        unoccluded[active] += sampler.trace(active, start, size, threads)
        counts[active] += size
        start += size
        size = min(batch, max_samples - start)
        active = active[_needs_more(unoccluded[active], counts[active], tolerance, max_samples)]
    return _estimate(unoccluded, counts)


# -- estimates ----------------------------------------------------------------


def _estimate(unoccluded: np.ndarray, counts: np.ndarray) -> AOEstimate:
    """AO and its standard error: the larger of the binomial and the Laplace-smoothed one.

    Where every sample agrees the binomial estimate is 0, yet the truth is
    no surer than ~1/n; the Laplace term keeps that uncertainty, so an error
    below it is still reported as unresolved.
    """
    ao = unoccluded / counts
    return AOEstimate(ao=ao, stderr=_standard_error(unoccluded, counts), samples=counts)


def _standard_error(k: np.ndarray, n: np.ndarray) -> np.ndarray:
    return np.maximum(_sample_stderr(k / n, n), _laplace_stderr(k, n))


def _sample_stderr(p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Binomial standard error with the unbiased variance: sqrt(p (1 - p) / (n - 1)); 0 for one sample."""
    return np.sqrt(p * (1.0 - p) / np.maximum(n - 1, 1))


def _laplace_stderr(k: np.ndarray, n: np.ndarray) -> np.ndarray:
    """sqrt(p~ (1 - p~) / n) with p~ = (k + 1) / (n + 2): positive even when all samples agree."""
    p = (k + 1.0) / (n + 2.0)
    return np.sqrt(p * (1.0 - p) / n)


def _needs_more(k: np.ndarray, n: np.ndarray, tolerance: float, max_samples: int) -> np.ndarray:
    return (_standard_error(k, n) > tolerance) & (n < max_samples)


# -- sampling -----------------------------------------------------------------


class _Sampler:
    """The rays of one estimate: offset origins, shifted frames, and the shared point set."""

    def __init__(self, scene, points, normals, radius, weighting, falloff, sequence, seed, max_samples, batch=None):
        _check_choice("weighting", weighting, WEIGHTINGS)
        _check_choice("falloff", falloff, FALLOFFS)
        _check_choice("sequence", sequence, SEQUENCES)
        radius = float(radius)
        if not radius > 0.0:
            raise ValueError(f"radius must be positive, got {radius!r}")
        if falloff != "none" and not math.isfinite(radius):
            raise ValueError(f"falloff {falloff!r} needs a finite radius")
        p, n = _surface(points, normals)
        sequence_seed, shift_seed = np.random.SeedSequence(seed).spawn(2)
        shifts = np.random.default_rng(shift_seed).random((len(p), SAMPLE_DIMENSIONS))
        base = _point_set(sequence, max_samples, batch or max_samples, np.random.default_rng(sequence_seed))
        self.scene, self.weighting, self.falloff, self.radius = scene, weighting, falloff, radius
        self.n_points = len(p)
        self.origins = offset_ray_origin(p, n, n) if len(p) else np.zeros((0, 3), np.float32)
        self.normals, self.turns = n, shifts[:, 1]
        self.shift_u = shifts[:, 0].astype(np.float32)
        self.shift_length = shifts[:, 2].astype(np.float32)
        self.base_u = base[:, 0].astype(np.float32)
        # The azimuth's shift is applied by rotating each point's frame, so
        # cos and sin are taken once per sample, not once per ray.
        self.base_cos = np.cos(2.0 * np.pi * base[:, 1]).astype(np.float32)
        self.base_sin = np.sin(2.0 * np.pi * base[:, 1]).astype(np.float32)
        self.base_length = base[:, 2].astype(np.float32)

    def trace(self, indices: np.ndarray, start: int, count: int, threads: int | None) -> np.ndarray:
        """Unoccluded rays among samples ``start .. start + count`` of the points ``indices``, (len(indices),) int64."""
        per_chunk = max(1, RAYS_PER_CHUNK // count)
        chunks = [indices[i : i + per_chunk] for i in range(0, len(indices), per_chunk)]
        samples = slice(start, start + count)

        def work(chunk):
            return self._trace_chunk(chunk, samples)

        workers = min(self.scene.threads if threads is None else threads, len(chunks))
        if workers <= 1:
            parts = [work(chunk) for chunk in chunks]
        else:
            with ThreadPoolExecutor(max_workers=workers) as pool:
                parts = list(pool.map(work, chunks))
        return np.concatenate(parts) if parts else np.zeros(0, np.int64)

    def _trace_chunk(self, points: np.ndarray, samples: slice) -> np.ndarray:
        directions = self._directions(points, samples)
        lengths = self._lengths(points, samples)
        count = lengths.shape[1]
        origins = np.repeat(self.origins[points], count, axis=0)
        # Valid by construction (finite float32, unit directions), so the
        # rays go to Embree without TraceScene.occluded's per-ray checks.
        hit = self.scene.occluded_prepared(origins, directions.reshape(-1, 3), lengths.reshape(-1))
        return count - hit.reshape(len(points), count).sum(axis=1, dtype=np.int64)

    def _directions(self, points, samples) -> np.ndarray:
        """(P, S, 3) float32 unit directions in the weighting's density around each normal."""
        u = _wrap(self.base_u[samples][None, :] + self.shift_u[points][:, None])
        local = np.empty((*u.shape, 3), dtype=np.float32)
        if self.weighting == "uniform":  # cos(theta) uniform in [0, 1]
            local[..., 2] = u
            rho = np.sqrt(np.maximum(np.float32(1.0) - u * u, np.float32(0.0)))
        else:  # Malley: a uniform disc point lifted to the hemisphere
            rho = np.sqrt(u)
            np.sqrt(np.float32(1.0) - u, out=local[..., 2])
        np.multiply(rho, self.base_cos[samples][None, :], out=local[..., 0])
        np.multiply(rho, self.base_sin[samples][None, :], out=local[..., 1])
        # One (S, 3) x (3, 3) product per point: the same arithmetic for a
        # point whatever the chunk, so the result is bit-reproducible.
        return np.matmul(local, self._frames(points))

    def _frames(self, points) -> np.ndarray:
        """(P, 3, 3) float32 rows tangent, bitangent, normal: ``local @ frame`` is the world direction."""
        n = self.normals[points]
        tangent, bitangent = _rotated_frame(n, self.turns[points])
        return np.stack([tangent, bitangent, n], axis=1).astype(np.float32)

    def _lengths(self, points, samples) -> np.ndarray:
        """(P, S) float32 ray lengths s with P(s > t) = falloff weight w(t)."""
        shape = (len(points), samples.stop - samples.start)
        if self.falloff == "none":
            return np.full(shape, self.radius, dtype=np.float32)
        u = _wrap(self.base_length[samples][None, :] + self.shift_length[points][:, None])
        if self.falloff == "quadratic":
            u = np.sqrt(u)
        return np.ascontiguousarray(np.float32(self.radius) * u)


def _wrap(u: np.ndarray) -> np.ndarray:
    """u mod 1, in place, for u in [0, 2): the toroidal shift."""
    u -= u >= 1.0
    return u


def _point_set(sequence: str, count: int, batch: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 3) float64 points in [0, 1)^3 whose consecutive batches are each balanced."""
    if sequence == "sobol":
        m = max(0, math.ceil(math.log2(count)))
        sobol = qmc.Sobol(SAMPLE_DIMENSIONS, scramble=True, **_rng_keyword(rng))
        return sobol.random_base2(m)[:count]
    batches = [_stratified_batch(min(batch, count - start), rng) for start in range(0, count, batch)]
    return np.concatenate(batches)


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


def _rotated_frame(normals: np.ndarray, turns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent and bitangent (N, 3) float64 of each normal, rotated about it by ``turns`` * 2 pi.

    The frame is the branchless orthonormal basis of Duff et al. (2017).
    """
    x, y, z = normals.T
    sign = np.where(z >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    tangent = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=1)
    bitangent = np.stack([b, sign + y * y * a, -y], axis=1)
    c, s = np.cos(2.0 * np.pi * turns)[:, None], np.sin(2.0 * np.pi * turns)[:, None]
    return c * tangent + s * bitangent, c * bitangent - s * tangent


def _surface(points, normals) -> tuple[np.ndarray, np.ndarray]:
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


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}; got {value!r}")


def _check_count(name: str, value: int) -> None:
    if int(value) != value or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
