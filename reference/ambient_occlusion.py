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

Estimator: one trace for every definition
------------------------------------------
Each sample is a direction whose cos(theta) = z has the density 1/2 + z
(the even mix of the uniform density 1 and the cosine density 2z, sampled
by inverting its CDF, so a point set stays stratified) and uniform
azimuth. One Embree distance query finds its first hit t up to the largest
radius in use, and a sample occludes, under each definition, by

    o = q(z) / (1/2 + z) * w(t),    q = 1 (uniform) or 2z (cosine),

with the falloff evaluated at the hit, ``w(t) = [t < r]``, ``1 - t/r`` or
``1 - (t/r)^2`` (0 beyond r and for a miss). AO = 1 - mean(o) is unbiased
for every definition at once (the weights are the two densities' ratios,
both within [0, 2]), so the AO of every definition an analysis compares with
comes from one set of rays (:func:`ambient_occlusion_set`).

Error bars: randomised QMC with independent replicates
------------------------------------------------------
The samples of a point are ``R`` *replicates* (``REPLICATES`` = 16) of one
low-discrepancy or stratified point set of ``m`` points in ``[0, 1)^2``
(direction u1, azimuth u2), each replicate moved by its own independent
random toroidal shift (Cranley & Patterson 1976):

- ``sobol``: the first ``m`` points (a power of two: a net) of an
  Owen-scrambled Sobol' sequence (``scipy.stats.qmc``);
- ``stratified``: a jittered grid of ``m`` cells in (u1, u2).

A shifted point set is uniformly distributed point by point, so every
replicate's unoccluded fraction ``x_j`` is an unbiased estimate of AO, and
the replicates are independent. The estimate is their mean and its standard
error is their spread, ``sqrt(sum_j (x_j - mean)^2 / (R (R - 1)))``: an
unbiased variance estimate whatever the point set's own variance, where the
binomial formula applied to QMC samples overstated the error about
threefold. Where *every ray* agreed (all escaped or all hit) the spread is
0, yet an occluder smaller than the rays' spacing may be there: the error is
then the Laplace-smoothed ``sqrt(p~ (1 - p~) / n)``, ``p~ = (k + 1)/(n + 2)``,
about 1/n, which ``benchmarks/ao_truth_calibration.py`` shows calibrated.

Adaptive sampling without bias
------------------------------
The adaptive mode first traces a *pilot* of ``R`` replicates with their own
independent shifts, only to decide each point's count: the per-ray variance
it shows, ``m_pilot * Var(x_j)``, over the squared tolerance (or, where every
pilot ray agreed, ``1 / tolerance`` rays: the count at which the
Laplace-smoothed error of all-agreeing rays, about 1/n, meets the
tolerance), rounded up to ``R`` times a power of two within
``[min_samples, max_samples]``. The estimate then comes from fresh samples
only: its count is independent of its values, so stopping cannot bias it (a
rule that stops when the estimate's own error looks small stops on lucky
runs: +29 standard errors of bias on sphere-over-plane before this).

Everything is seeded: the same inputs and seed give bit-identical results,
whatever the thread count.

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
import threading
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from .embree_scene import TraceScene
from .ray_offset import offset_ray_origin
from .replicates import (
    PILOT_SAMPLES,
    REPLICATES,
    check_choice,
    check_count,
    per_replicate_counts,
    point_set,
    rays_needed,
    summarise,
    surface,
)

__all__ = [
    "AOEstimate",
    "FALLOFFS",
    "PILOT_SAMPLES",
    "REPLICATES",
    "SEQUENCES",
    "WEIGHTINGS",
    "adaptive_ambient_occlusion",
    "ambient_occlusion",
    "ambient_occlusion_rays",
    "ambient_occlusion_set",
]

WEIGHTINGS = ("uniform", "cosine")
FALLOFFS = ("none", "linear", "quadratic")
SEQUENCES = ("sobol", "stratified")

#: Rays traced per work item: large enough that numpy's per-call overhead
#: is small, small enough that a chunk's arrays stay in cache.
RAYS_PER_CHUNK = 65536
#: Dimensions of a sample's shift: direction (u1), azimuth (u2).
SAMPLE_DIMENSIONS = 2


@dataclass(frozen=True)
class AOEstimate:
    """Per-point ambient occlusion with its standard error.

    Attributes
    ----------
    ao : (N,) float64
        Estimated AO in [0, 1] (1 = fully open).
    stderr : (N,) float64
        Standard error of ``ao`` from the spread of its independent
        replicates; 0 where every replicate agreed.
    spread : (N,) float64
        The replicates' spread alone, ``std / sqrt(R)``: 0 where all agree;
        its square is an unbiased estimate of the estimate's variance (what
        subtracting the truth's noise from a squared error needs), where
        ``stderr`` adds the all-agree bound (what an error bar needs).
    samples : (N,) int64
        Rays of the estimate at each point.
    pilot : int
        Rays of the pilot (not in the estimate): the adaptive mode's, or the
        one ``selection=True`` asks for.
    selection : (N,) float64 or None
        The pilot's own AO: a coarse estimate independent of ``ao``, for
        choosing pixels by their AO (e.g. the occluded ones) without
        biasing errors measured against ``ao`` (a choice made with ``ao``
        itself favours pixels where its noise went one way).
    """

    ao: np.ndarray
    stderr: np.ndarray
    spread: np.ndarray
    samples: np.ndarray
    pilot: int = 0
    selection: np.ndarray | None = None

    @property
    def rays(self) -> int:
        """Rays traced in all, the pilot's included."""
        return int(self.samples.sum()) + self.pilot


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
    selection: bool = False,
) -> AOEstimate:
    """Ambient occlusion at surface points, ``samples`` rays each (``REPLICATES`` replicates of ``samples / REPLICATES``).

    Parameters
    ----------
    scene : TraceScene
    points : (N, 3) float
        Surface points (as the G-buffer holds them).
    normals : (N, 3) float
        Normals on the side the hemisphere lies (any length but zero).
    radius : float
        AO radius ``r`` (``inf`` allowed only without falloff).
    samples : int
        Rays per point, a multiple of ``REPLICATES``; ``REPLICATES`` times a
        power of two keeps each replicate a Sobol' net.
    weighting : {"uniform", "cosine"}
    falloff : {"none", "linear", "quadratic"}
    sequence : {"sobol", "stratified"}
    seed : int
        Seed of the point set and the per-replicate shifts.
    threads : int, optional
        Worker threads; the scene's by default.
    selection : bool
        Also trace the adaptive mode's pilot, for ``AOEstimate.selection``.
    """
    check_count("samples", samples)
    definition = (weighting, falloff, radius)
    return ambient_occlusion_set(scene, points, normals, [definition], samples=samples, sequence=sequence, seed=seed, threads=threads, selection=selection)[0]


def adaptive_ambient_occlusion(
    scene: TraceScene,
    points,
    normals,
    *,
    tolerance: float,
    max_samples: int,
    min_samples: int = PILOT_SAMPLES,
    radius: float = math.inf,
    weighting: str = "uniform",
    falloff: str = "none",
    sequence: str = "sobol",
    seed: int = 0,
    threads: int | None = None,
) -> AOEstimate:
    """Ambient occlusion with each point's ray count chosen for a standard error of about ``tolerance``.

    A pilot of ``PILOT_SAMPLES`` rays per point, traced with its own shifts
    and then discarded, decides each count (module docstring); the estimate
    is traced afresh, so it is unbiased. Counts are ``REPLICATES`` times a
    power of two within ``[min_samples, max_samples]``. Other parameters as
    :func:`ambient_occlusion`; where a point is given ``max_samples`` the
    estimate is the fixed-count one of the same seed.
    """
    definition = (weighting, falloff, radius)
    return ambient_occlusion_set(
        scene, points, normals, [definition], tolerance=tolerance, max_samples=max_samples, min_samples=min_samples, sequence=sequence, seed=seed, threads=threads
    )[0]


def ambient_occlusion_set(
    scene: TraceScene,
    points,
    normals,
    definitions,
    *,
    samples: int = 0,
    tolerance: float | None = None,
    max_samples: int = 2048,
    min_samples: int = PILOT_SAMPLES,
    sequence: str = "sobol",
    seed: int = 0,
    threads: int | None = None,
    selection: bool = False,
) -> list[AOEstimate]:
    """AO under every ``(weighting, falloff, radius)`` of ``definitions`` from one set of rays: an estimate each.

    The rays leave uniformly over the hemisphere and find their first hit up
    to the largest radius (one Embree distance query each); every
    definition's occlusion follows from the hit distance and the direction
    (module docstring). ``samples`` > 0 traces that many rays per point;
    otherwise the counts are adaptive: the pilot's estimate of the rays each
    definition needs for a standard error of ``tolerance``, the most of them.
    The pilot's own AO is each estimate's ``selection`` (always in the
    adaptive mode, on request with ``selection=True`` otherwise).
    """
    definitions = [_checked(*definition) for definition in definitions]
    adaptive = not samples
    if adaptive:
        for name, value in (("min_samples", min_samples), ("max_samples", max_samples)):
            check_count(name, value)
        if min_samples > max_samples:
            raise ValueError(f"min_samples ({min_samples}) must not exceed max_samples ({max_samples})")
        if max_samples < REPLICATES:
            raise ValueError(f"max_samples must be at least {REPLICATES} (one ray per replicate), got {max_samples}")
        if tolerance is None or not tolerance > 0.0:
            raise ValueError(f"tolerance must be positive, got {tolerance!r}")
    else:
        check_count("samples", samples)
        if samples % REPLICATES:
            raise ValueError(f"samples must be a multiple of {REPLICATES} (the replicates), got {samples}")
    estimate_seed, pilot_seed = np.random.SeedSequence(seed).spawn(2)
    sampler = _Sampler(scene, points, normals, definitions, sequence, estimate_seed)
    pilot_fractions = None
    if adaptive or selection:
        pilot = _Sampler(scene, points, normals, definitions, sequence, pilot_seed)
        pilot_per_replicate = PILOT_SAMPLES // REPLICATES
        pilot_fractions = pilot.replicates(np.full(pilot.n_points, pilot_per_replicate, dtype=np.int64), threads)
    if adaptive:
        wanted = np.max([rays_needed(f, pilot_per_replicate, tolerance) for f in pilot_fractions], axis=0)
        per_replicate = per_replicate_counts(wanted, min_samples, max_samples)
    else:
        per_replicate = np.full(sampler.n_points, samples // REPLICATES, dtype=np.int64)
    estimates = [_estimate(fractions, per_replicate) for fractions in sampler.replicates(per_replicate, threads)]
    if pilot_fractions is None:
        return estimates
    return [replace(e, pilot=PILOT_SAMPLES * sampler.n_points, selection=f.mean(axis=1)) for e, f in zip(estimates, pilot_fractions)]


def _checked(weighting, falloff, radius):
    check_choice("weighting", weighting, WEIGHTINGS)
    check_choice("falloff", falloff, FALLOFFS)
    radius = float(radius)
    if not radius > 0.0:
        raise ValueError(f"radius must be positive, got {radius!r}")
    if falloff != "none" and not math.isfinite(radius):
        raise ValueError(f"falloff {falloff!r} needs a finite radius")
    return weighting, falloff, radius


def ambient_occlusion_rays(
    scene: TraceScene,
    points,
    normals,
    *,
    radius: float = math.inf,
    samples: int = 64,
    sequence: str = "sobol",
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rays :func:`ambient_occlusion` traces, as Embree takes them: float32 origins, directions, tfar (the radius).

    Point-major, replicate next, sample last: ray ``(i * REPLICATES + j) * m + k``
    is sample k of replicate j of point i (``m = samples / REPLICATES``). For
    benchmarks that time Embree alone on the very same rays (a DISTANCE query each).
    """
    if samples % REPLICATES:
        raise ValueError(f"samples must be a multiple of {REPLICATES} (the replicates), got {samples}")
    sampler = _Sampler(scene, points, normals, [_checked("uniform", "none", radius)], sequence, np.random.SeedSequence(seed).spawn(2)[0])
    rows, base = np.arange(sampler.n_points * REPLICATES), sampler._base(samples // REPLICATES)
    rays = len(rows) * (samples // REPLICATES)
    origins, directions, _, tfar = sampler._rays(rows, base, (np.empty((3, rays), np.float32), np.empty((3, rays), np.float32), np.empty(rays, np.float32), np.full(rays, np.float32(radius))))
    return origins, directions, tfar


# -- counts and estimates --------------------------------------------------------


def _estimate(fractions: np.ndarray, per_replicate: np.ndarray) -> AOEstimate:
    """AO as the mean of the replicates (N, R), its error bars as :func:`reference.replicates.summarise` gives them."""
    ao, stderr, spread, n = summarise(fractions, per_replicate)
    return AOEstimate(ao=ao, stderr=stderr, spread=spread, samples=n)


# -- sampling -----------------------------------------------------------------


class _Sampler:
    """The rays of one estimate: offset origins, and per point ``REPLICATES`` independently shifted copies of one point set.

    A (point, replicate) pair is a *row*, ``row = point * REPLICATES + replicate``:
    each row has its own toroidal shift of the shared point set (u1 added,
    the azimuth u2 applied by turning the base angle, so cos and sin are
    taken once per sample and row, not once per ray). Directions mix the
    uniform and cosine densities evenly; each ray finds its first hit up to the
    largest radius of the ``definitions``, and every definition's occlusion
    follows from it.
    """

    def __init__(self, scene, points, normals, definitions, sequence, seed):
        check_choice("sequence", sequence, SEQUENCES)
        p, n = surface(points, normals)
        self.sequence_seed, shift_seed = seed.spawn(2)
        shifts = np.random.default_rng(shift_seed).random((SAMPLE_DIMENSIONS, len(p) * REPLICATES), dtype=np.float32)
        self.scene, self.definitions, self.sequence = scene, definitions, sequence
        self.reach = np.float32(max(radius for _, _, radius in definitions))
        self.n_points = len(p)
        self.origins = offset_ray_origin(p, n, n, scale=scene.offset_scale) if len(p) else np.zeros((0, 3), np.float32)
        self.tangent, self.bitangent, self.normal32 = (v.astype(np.float32) for v in (*_tangent_frame(n), n))
        self.shift_u, self.shift_turn = shifts
        self._codes = np.array([[_WEIGHTING_CODES[w], _FALLOFF_CODES[f]] for w, f, _ in definitions], dtype=np.int64).reshape(-1, 2)
        self._radii = np.array([radius for _, _, radius in definitions], dtype=np.float64)
        self._bases = {}

    def replicates(self, per_replicate: np.ndarray, threads: int | None) -> list:
        """Per definition, (N, REPLICATES) float64: each replicate's estimate of AO (1 - its mean occlusion)."""
        occlusion = np.zeros((len(self.definitions), self.n_points * REPLICATES))
        for count in np.unique(per_replicate):
            points = np.flatnonzero(per_replicate == count)
            rows = (points[:, None] * REPLICATES + np.arange(REPLICATES)).reshape(-1)
            occlusion[:, rows] = self.trace(rows, int(count), threads)
        return [1.0 - o.reshape(self.n_points, REPLICATES) / per_replicate[:, None] for o in occlusion]

    def trace(self, rows: np.ndarray, count: int, threads: int | None) -> np.ndarray:
        """Summed occlusion of the first ``count`` samples of each row, per definition: (D, len(rows))."""
        per_chunk = max(1, RAYS_PER_CHUNK // count)
        chunks = [rows[i : i + per_chunk] for i in range(0, len(rows), per_chunk)]
        base = self._base(count)
        parts = self.scene.map(lambda chunk: self._trace_chunk(chunk, base), chunks, threads=threads)
        return np.concatenate(parts, axis=1) if parts else np.zeros((len(self.definitions), 0))

    def _base(self, count):
        """The shared point set of ``count`` samples: u1, cos and sin of 2 pi u2 (float32 each)."""
        if count not in self._bases:
            base = point_set(self.sequence, count, self.sequence_seed, dimensions=2)
            angle = 2.0 * np.pi * base[:, 1]
            self._bases[count] = tuple(a.astype(np.float32) for a in (base[:, 0], np.cos(angle), np.sin(angle)))
        return self._bases[count]

    def _trace_chunk(self, rows: np.ndarray, base) -> np.ndarray:
        origins, directions, cos_theta, tfar = self._rays(rows, base, _scratch(len(rows) * len(base[0])))
        tfar[:] = self.reach
        # Valid by construction (finite float32, unit directions), so the
        # rays go to Embree without TraceScene's per-ray checks.
        t = self.scene.distance_prepared(origins, directions, tfar)
        sums = np.zeros((len(self.definitions), len(rows)))
        _occlusion_sums(t, cos_theta, len(base[0]), self._codes, self._radii, sums)
        return sums

    def _rays(self, rows, base, buffers):
        """Origins, unit directions (cos(theta) of density 1/2 + z) and cos(theta) of the first ``len(base[0])`` samples of each row, in ``buffers``.

        ``buffers`` are (3, P * S), (3, P * S), (P * S,) and (P * S,)
        float32 (the last, tfar, untouched): one contiguous array per
        coordinate is what the compiled loop vectorises, and Embree reads
        the (P * S, 3) transposed views as fast as packed rays.
        """
        origins, directions, cos_theta, tfar = buffers
        frame = (self.origins, self.tangent, self.bitangent, self.normal32)
        shifts = (self.shift_u, self.shift_turn)
        _hemisphere_rays(rows.astype(np.int64), REPLICATES, *base, *shifts, *frame, origins, directions, cos_theta)
        return origins.T, directions.T, cos_theta, tfar


_thread_scratch = threading.local()


def _scratch(rays: int):
    """This thread's float32 buffers for ``rays`` rays (origins (3, n), directions (3, n), cos(theta), tfar), reused chunk after chunk.

    Fresh pages for every chunk cost as much as building its rays; a
    thread traces one chunk at a time, so its buffers are free again when
    it takes the next.
    """
    buffer = getattr(_thread_scratch, "rays", None)
    if buffer is None or buffer.shape[1] < rays:
        buffer = _thread_scratch.rays = np.empty((8, max(rays, RAYS_PER_CHUNK)), np.float32)
    return buffer[0:3, :rays], buffer[3:6, :rays], buffer[6, :rays], buffer[7, :rays]


#: Falloffs and weightings as the compiled loops number them.
_FALLOFF_CODES = {name: code for code, name in enumerate(FALLOFFS)}
_WEIGHTING_CODES = {name: code for code, name in enumerate(WEIGHTINGS)}


@njit(nogil=True, cache=True)
def _hemisphere_rays(rows, replicates, base_u, base_cos, base_sin, shift_u, shift_turn, origin, tangent, bitangent, normal, out_o, out_d, out_z):  # pragma: no cover - compiled
    """Sample k of row r (point r // replicates), the row's toroidal shift applied, into column ``row_index * S + k`` of ``out_o``, ``out_d`` (3, P * S) and ``out_z``.

    float32 throughout, operation for operation the same whatever the chunk,
    so the rays are bit-reproducible.
    """
    count = base_u.shape[0]
    for i in range(rows.shape[0]):
        row = rows[i]
        point = row // replicates
        turn = np.float32(2.0 * np.pi) * shift_turn[row]
        c, s, shift = np.cos(turn), np.sin(turn), shift_u[row]
        tx, ty, tz = tangent[point, 0], tangent[point, 1], tangent[point, 2]
        bx, by, bz = bitangent[point, 0], bitangent[point, 1], bitangent[point, 2]
        nx, ny, nz = normal[point, 0], normal[point, 1], normal[point, 2]
        ox, oy, oz = origin[point, 0], origin[point, 1], origin[point, 2]
        for k in range(count):
            u = base_u[k] + shift
            u = u - np.float32(1.0) if u >= np.float32(1.0) else u
            # cos(theta) with density 1/2 + z, the even mix of the uniform (1) and cosine (2z)
            # densities: the inverse of its CDF (z + z^2) / 2, so the point set stays stratified.
            z = np.sqrt(np.float32(0.25) + np.float32(2.0) * u) - np.float32(0.5)
            rho = np.sqrt(max(np.float32(1.0) - z * z, np.float32(0.0)))
            # The row's azimuth shift turns the base angle: cos(a + b), sin(a + b).
            x = rho * (base_cos[k] * c - base_sin[k] * s)
            y = rho * (base_sin[k] * c + base_cos[k] * s)
            ray = i * count + k
            out_o[0, ray], out_o[1, ray], out_o[2, ray] = ox, oy, oz
            out_d[0, ray] = x * tx + y * bx + z * nx
            out_d[1, ray] = x * ty + y * by + z * ny
            out_d[2, ray] = x * tz + y * bz + z * nz
            out_z[ray] = z


@njit(nogil=True, cache=True)
def _occlusion_sums(t, cos_theta, count, codes, radii, out):  # pragma: no cover - compiled
    """Per definition d and row i, the summed occlusion of the row's ``count`` samples into ``out[d, i]`` (float64).

    A sample of the mixed density (1/2 + z) occludes by its weight, 1 /
    (1/2 + z) uniform or 2z / (1/2 + z) cosine (both within [0, 2], so
    neither weighting pays for the other's directions with unbounded
    weights), times the falloff at its first hit t: [t < r], 1 - t/r or
    1 - (t/r)^2 (0 beyond r, and for a miss).
    """
    for d in range(codes.shape[0]):
        weighting, falloff, radius = codes[d, 0], codes[d, 1], radii[d]
        for i in range(out.shape[1]):
            total = 0.0
            for ray in range(i * count, (i + 1) * count):
                hit = np.float64(t[ray])
                if hit < radius:
                    z = np.float64(cos_theta[ray])
                    weight = (1.0 if weighting == 0 else 2.0 * z) / (0.5 + z)
                    q = hit / radius
                    total += weight * (1.0 if falloff == 0 else 1.0 - q if falloff == 1 else 1.0 - q * q)
            out[d, i] = total


def _tangent_frame(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent and bitangent (N, 3) float64 of each unit normal: the branchless orthonormal basis of Duff et al. (2017)."""
    x, y, z = normals.T
    sign = np.where(z >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    tangent = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=1)
    bitangent = np.stack([b, sign + y * y * a, -y], axis=1)
    return tangent, bitangent
