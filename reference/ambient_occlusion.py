"""Ray-traced ambient occlusion: hemisphere sampling with a per-point standard error.

From a surface point ``p`` with normal ``n``, ambient occlusion is the
weighted fraction of the hemisphere around ``n`` from which the environment
is visible within a distance ``r`` (see ``docs/design.md``, "Truth conventions", *AO truth*)::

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
Each sample is a direction with uniform azimuth whose cos(theta) = z is
drawn, by inverting its CDF so that a point set stays stratified, from the
density of the weighting the definitions ask for: 1 where all are
``uniform``, 2z where all are ``cosine``, and where both are asked for the
even mix of the two, 1/2 + z. Where no definition needs the hit's distance
(no falloff, one radius) one Embree occlusion query per ray says whether
anything lies within the radius; otherwise one distance query finds its
first hit t up to the largest radius in use. A sample occludes, under each
definition, by

    o = q(z) / p(z) * w(t),    q = 1 (uniform) or 2z (cosine),  p the density drawn from,

with the falloff evaluated at the hit, ``w(t) = [t < r]``, ``1 - t/r`` or
``1 - (t/r)^2`` (0 beyond r and for a miss). AO = 1 - mean(o) is unbiased
for every definition at once (under the mix the weights are the two
densities' ratios, both within [0, 2]; under a weighting's own density
every weight is 1), so the AO of every definition an analysis compares with
comes from one set of rays (:func:`ambient_occlusion_set`). The weighting's
own density is the better one where it alone is asked for: the mix spends
rays near the horizon that cosine AO weighs little (against the closed form
under a sphere, 256 rays a point, the cosine density alone erred 12-19% less
than the mix: ``tests/test_ambient_occlusion_truth.py``).

Error bars: randomised QMC with independent replicates
------------------------------------------------------
The samples of a point are ``R`` *replicates* (``REPLICATES`` = 16 unless
``replicates`` says otherwise) of one low-discrepancy or stratified point
set of ``m`` points in ``[0, 1)^2``
(direction u1, azimuth u2), each replicate moved by its own independent
random toroidal shift (Cranley & Patterson 1976):

- ``lattice`` (the default): the rank-1 lattice ``(i / m, i g / m mod 1)``
  of any ``m``, its generator ``g`` the one whose ``g / m`` has the smallest
  partial quotients (:func:`reference.replicates.lattice_generator`; the
  Fibonacci lattice where ``m`` is a Fibonacci number): a randomly shifted
  lattice rule (Cranley & Patterson 1976; Sloan & Joe 1994);
- ``sobol``: the first ``m`` points (a power of two: a net) of an
  Owen-scrambled Sobol' sequence (``scipy.stats.qmc``);
- ``stratified``: a jittered grid of ``m`` cells in (u1, u2).

At equal rays the lattice errs least: 4 replicates of 64 rays, against a
16384-ray reference, RMS errors 22-25% below Sobol's on corner-room (r = 1
and unbounded, both weightings) and pillars, and on sphere-over-plane's
closed form (``benchmarks/ao_time_to_accuracy.py``).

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

Fewer, larger replicates converge faster: a shifted lattice's or a
scrambled net's variance falls about as ``m^(-3/2)`` for an occluder's sharp
edge, so the mean of ``R`` sets of ``n / R`` points has a variance about
``sqrt(R)`` times that of one set of ``n``. Against the closed form under a
sphere, 256 rays a point, 4 replicates of 64 err 24-27% less than 16 of 16
(``tests/test_ambient_occlusion_truth.py``). Their spread is still an
unbiased variance, but with ``R - 1`` degrees of freedom a point's own error
bar is a noisy one: the AO truth pass traces 8 replicates (``hybrid.truth``'s
``TRUTH_REPLICATES``) and pools the error bars over neighbouring pixels of
the same surface. For scattered points, with nothing to pool over, the
default stays 16.

Adaptive sampling without bias
------------------------------
The adaptive mode first traces a *pilot* of ``REPLICATES`` replicates (of 2
rays each, whatever the estimate's replicates) with their own
independent shifts, only to decide each point's count: the per-ray variance
it shows, ``m_pilot * Var(x_j)``, over the squared tolerance (or, where every
pilot ray agreed, ``1 / tolerance`` rays: the count at which the
Laplace-smoothed error of all-agreeing rays, about 1/n, meets the
tolerance), rounded up to the estimate's ``R`` times a power of two within
``[min_samples, max_samples]``. The estimate then comes from fresh samples
only: its count is independent of its values, so stopping cannot bias it (a
rule that stops when the estimate's own error looks small stops on lucky
runs: +29 standard errors of bias on sphere-over-plane before this).

The pilot's AO is also the ``selection`` by which comparisons pick regions
(the occluded pixels). Its stream is one and the same for every seed
(:func:`reference.replicates.pilot_stream`), so a new seed redraws the
estimate over the same regions and counts: a region drawn anew with each
seed moves a region's error by more than its interval allows. The
estimate's stream (:func:`reference.replicates.estimate_stream`) is never
the pilot's, so it stays independent of the counts and regions. A fixed
count traces no pilot unless its ``selection`` is asked for.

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
"Building an orthonormal basis, revisited", JCGT 6(1), 2017. I. H. Sloan,
S. Joe, *Lattice methods for multiple integration*, Oxford 1994.
H. Niederreiter, *Random number generation and quasi-Monte Carlo methods*,
SIAM 1992.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, replace

import numpy as np
from ._jit import njit  # numba imported when a kernel first runs

from .embree_scene import TraceScene
from .ray_offset import offset_along_normals, offset_error
from .replicates import (
    PILOT_SAMPLES,
    REPLICATES,
    check_choice,
    check_count,
    estimate_stream,
    per_replicate_counts,
    pilot_stream,
    point_set,
    rays_needed,
    row_shifts,
    stream_key,
    summarise_rows,
    surface_rows,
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
SEQUENCES = ("sobol", "stratified", "lattice")

#: Rays and points per work item, at most: enough that the per-item costs
#: (about 8 us: two compiled calls and an Embree call) are small, few
#: enough that the points' scratch (frames, shifts, sums) and rays keep to
#: a core's L2. Measured on corner-room (``benchmarks/ao_truth_throughput.py``,
#: two threads of an AMD EPYC, 1 MB L2 each): at 64 rays a point, chunks of
#: 512 points ran about 3% faster than of 2048 (131072 rays) or of 256; at
#: 256 rays a point they were as fast as 131072 rays.
RAYS_PER_CHUNK = 131072
POINTS_PER_CHUNK = 512
#: Work items per thread, at least, where the points allow: several, so
#: that the threads finish together.
CHUNKS_PER_THREAD = 4


def points_per_chunk(points: int, count: int, threads: int, replicates: int = REPLICATES) -> int:
    """The points of each work item when ``points`` points are traced at ``count`` samples a replicate (``replicates`` of them) on ``threads`` threads: at most ``RAYS_PER_CHUNK`` rays and ``POINTS_PER_CHUNK`` points, and at least ``CHUNKS_PER_THREAD`` items a thread where there are enough points."""
    balanced = math.ceil(points / (CHUNKS_PER_THREAD * threads))
    return max(1, min(RAYS_PER_CHUNK // (count * replicates), POINTS_PER_CHUNK, balanced))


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
    sequence: str = "lattice",
    seed: int = 0,
    threads: int | None = None,
    selection: bool = False,
    replicates: int | None = None,
) -> AOEstimate:
    """Ambient occlusion at surface points, ``samples`` rays each (``replicates`` replicates of ``samples / replicates``).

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
        Rays per point, a multiple of ``replicates``; ``replicates`` times a
        power of two keeps each replicate a Sobol' net.
    weighting : {"uniform", "cosine"}
    falloff : {"none", "linear", "quadratic"}
    sequence : {"lattice", "sobol", "stratified"}
    seed : int
        Seed of the estimate's point set and per-replicate shifts (the
        pilot's are the same for every seed: module docstring).
    threads : int, optional
        Worker threads; the scene's by default.
    selection : bool
        Also trace the adaptive mode's pilot, for ``AOEstimate.selection``.
    replicates : int, optional
        Independent replicates of the estimate, at least 2 (their spread is
        the standard error); ``REPLICATES`` by default. Fewer, larger
        replicates keep more of the point set's convergence (module
        docstring) but give each point a noisier error bar of its own: for
        error bars pooled over neighbouring pixels, as the AO truth pass
        reports them.
    """
    check_count("samples", samples)
    definition = (weighting, falloff, radius)
    return ambient_occlusion_set(
        scene, points, normals, [definition], samples=samples, sequence=sequence, seed=seed, threads=threads, selection=selection, replicates=replicates
    )[0]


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
    sequence: str = "lattice",
    seed: int = 0,
    threads: int | None = None,
    replicates: int | None = None,
) -> AOEstimate:
    """Ambient occlusion with each point's ray count chosen for a standard error of about ``tolerance``.

    A pilot of ``PILOT_SAMPLES`` rays per point, traced with its own shifts
    and then discarded, decides each count (module docstring); the estimate
    is traced afresh, so it is unbiased. Counts are ``replicates`` times a
    power of two within ``[min_samples, max_samples]``. Other parameters as
    :func:`ambient_occlusion`; where a point is given ``max_samples`` the
    estimate is the fixed-count one of the same seed.
    """
    definition = (weighting, falloff, radius)
    return ambient_occlusion_set(
        scene, points, normals, [definition], tolerance=tolerance, max_samples=max_samples, min_samples=min_samples, sequence=sequence, seed=seed, threads=threads,
        replicates=replicates,
    )[0]  # fmt: skip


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
    sequence: str = "lattice",
    seed: int = 0,
    threads: int | None = None,
    selection: bool = False,
    replicates: int | None = None,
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
    replicates = REPLICATES if replicates is None else replicates
    if int(replicates) != replicates or replicates < 2:
        raise ValueError(f"replicates must be an integer of at least 2 (their spread is the error bar), got {replicates!r}")
    adaptive = not samples
    if adaptive:
        for name, value in (("min_samples", min_samples), ("max_samples", max_samples)):
            check_count(name, value)
        if min_samples > max_samples:
            raise ValueError(f"min_samples ({min_samples}) must not exceed max_samples ({max_samples})")
        if max_samples < replicates:
            raise ValueError(f"max_samples must be at least {replicates} (one ray per replicate), got {max_samples}")
        if tolerance is None or not tolerance > 0.0:
            raise ValueError(f"tolerance must be positive, got {tolerance!r}")
    else:
        check_count("samples", samples)
        if samples % replicates:
            raise ValueError(f"samples must be a multiple of {replicates} (the replicates), got {samples}")
    check_choice("sequence", sequence, SEQUENCES)
    sampler = _Sampler(scene, points, normals, definitions, sequence, estimate_stream(seed), replicates)
    if adaptive or selection:
        # The pilot keeps REPLICATES replicates of 2 rays whatever the estimate's: its variances decide counts and need the degrees of freedom.
        pilot = _Sampler(scene, points, normals, definitions, sequence, pilot_stream(), REPLICATES)
        pilot_per_replicate = PILOT_SAMPLES // REPLICATES
        pilot_summaries = pilot.replicates(np.full(pilot.n_points, pilot_per_replicate, dtype=np.int64), threads)
    if adaptive:
        wanted = np.max([rays_needed(mean, spread, PILOT_SAMPLES, tolerance) for mean, _, spread in pilot_summaries], axis=0)
        per_replicate = per_replicate_counts(wanted, min_samples, max_samples, replicates)
    else:
        per_replicate = np.full(sampler.n_points, samples // replicates, dtype=np.int64)
    rays = per_replicate * replicates
    estimates = [AOEstimate(ao=ao, stderr=stderr, spread=spread, samples=rays) for ao, stderr, spread in sampler.replicates(per_replicate, threads)]
    if not (adaptive or selection):
        return estimates
    return [replace(e, pilot=PILOT_SAMPLES * sampler.n_points, selection=s[0]) for e, s in zip(estimates, pilot_summaries)]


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
    sequence: str = "lattice",
    seed: int = 0,
    weighting: str = "uniform",
    replicates: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rays :func:`ambient_occlusion` traces, in its order, as Embree takes them: float32 origins, directions, tfar (the radius), and each ray's point (int64).

    For benchmarks that time Embree alone on the very same rays (a DISTANCE
    query each; :func:`ambient_occlusion` of one definition with no falloff
    asks an occlusion query instead). The order is the truth's: its chunks of P points one after
    the other, and within a chunk ray ``(k * R + j) * P + i`` is
    sample k of replicate j of the chunk's point i (R replicates). The
    directions follow the density of ``weighting`` (module docstring).
    """
    replicates = REPLICATES if replicates is None else replicates
    if samples % replicates:
        raise ValueError(f"samples must be a multiple of {replicates} (the replicates), got {samples}")
    check_choice("sequence", sequence, SEQUENCES)
    sampler = _Sampler(scene, points, normals, [_checked(weighting, "none", radius)], sequence, estimate_stream(seed), replicates)
    count = samples // replicates
    base = sampler._base(count)
    # Chunk by chunk as the truth builds them, so the rays come in its order too.
    chunks = sampler.chunks(np.arange(sampler.n_points), count)
    if not chunks:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32), np.zeros(0, np.float32), np.zeros(0, np.int64)
    rays = [[a.copy() for a in sampler.rays(chunk, base, _scratch(len(chunk), count, replicates))[:2]] for chunk in chunks]
    origins, directions = (np.concatenate(parts) for parts in zip(*rays))
    point = np.concatenate([np.tile(chunk, count * replicates) for chunk in chunks])
    return origins, directions, np.full(len(origins), np.float32(radius)), point


# -- sampling -----------------------------------------------------------------


class _Sampler:
    """The rays of one estimate: offset origins, and per point ``replicates`` independently shifted copies of one point set.

    Each chunk checks its points and builds their ray origins and frames
    itself, in one compiled call (:func:`_chunk_frames`), on the worker that
    traces them: built for all points first, on the calling thread, they
    left the other thread idle for 2% of the truth's time, and as numpy
    calls per chunk they held the GIL the other worker waited for.
    A (point, replicate) pair is a *row*,
    ``row = point * R + replicate``: each row has its own toroidal
    shift of the shared point set (u1 added, the azimuth u2 applied by
    turning the base angle, so cos and sin are taken once per row, not once
    per ray), drawn from the counter-based stream of the seed
    (:func:`reference.replicates.row_shifts`) on the worker thread that
    traces the row. Directions follow the density of the definitions'
    weighting where they share one, the even mix of both otherwise
    (:func:`_density`); where every definition counts a hit within one
    radius the same ("none" falloff) an occlusion query, which stops at any
    hit, answers, and otherwise each ray finds its first hit up to the
    largest radius and every definition's occlusion follows from it.
    """

    def __init__(self, scene, points, normals, definitions, sequence, seed, replicates):
        self.points, self.normals = surface_rows(points, normals)
        self.sequence_seed, shift_seed = seed.spawn(2)
        self.key = stream_key(shift_seed)
        self.scene, self.definitions, self.sequence = scene, definitions, sequence
        self.replicates_per_point = replicates
        self.reach = np.float32(max(radius for _, _, radius in definitions))
        self.n_points = len(self.points)
        self.density = _density(definitions)
        #: One occlusion query per ray where no definition needs the hit's distance.
        self.occlusion = all(falloff == "none" for _, falloff, _ in definitions) and len({radius for _, _, radius in definitions}) == 1
        self._weights = np.array([_weight_code(self.density, w) for w, _, _ in definitions], dtype=np.int64)
        self._falloffs = np.array([_FALLOFF_CODES[f] for _, f, _ in definitions], dtype=np.int64)
        self._radii = np.array([radius for _, _, radius in definitions], dtype=np.float64)
        self._bases = {}

    def replicates(self, per_replicate: np.ndarray, threads: int | None) -> np.ndarray:
        """The :func:`~reference.replicates.summarise` of each point's replicates under each definition: (D, 3, N), mean AO, stderr, spread.

        Everything per point, from its frame and shifts to its summary, is
        done on the worker thread that traces the point's rays, and written
        into ``summaries`` there: on one thread it would cost a tenth of the
        tracing.
        """
        summaries = np.empty((len(self.definitions), 3, self.n_points))
        if len(per_replicate) and per_replicate.min() == per_replicate.max():  # one count: no grouping to do
            self.trace(np.arange(self.n_points), int(per_replicate[0]), summaries, threads)
        else:
            for count in np.unique(per_replicate):
                self.trace(np.flatnonzero(per_replicate == count), int(count), summaries, threads)
        return summaries

    def trace(self, points: np.ndarray, count: int, summaries: np.ndarray, threads: int | None) -> None:
        """:meth:`replicates` of ``points`` at ``count`` samples a replicate, into their places in ``summaries``."""
        base = self._base(count)
        # Each chunk writes its own points' places: nothing to gather afterwards.
        work = lambda chunk: self._trace_chunk(chunk, base, summaries)  # noqa: E731
        self.scene.map(work, self.chunks(points, count, threads), threads=threads)

    def chunks(self, points: np.ndarray, count: int, threads: int | None = None) -> list:
        """``points`` cut into work items of :func:`points_per_chunk` points."""
        per_chunk = points_per_chunk(len(points), count, threads or self.scene.threads, self.replicates_per_point)
        return [points[i : i + per_chunk] for i in range(0, len(points), per_chunk)]

    def _base(self, count):
        """The shared point set of ``count`` samples: u1, cos and sin of 2 pi u2 (float32 each)."""
        if count not in self._bases:
            base = point_set(self.sequence, count, self.sequence_seed, dimensions=2)
            angle = 2.0 * np.pi * base[:, 1]
            self._bases[count] = tuple(a.astype(np.float32) for a in (base[:, 0], np.cos(angle), np.sin(angle)))
        return self._bases[count]

    def _trace_chunk(self, points: np.ndarray, base, summaries: np.ndarray) -> None:
        count = len(base[0])
        buffers = _scratch(len(points), count, self.replicates_per_point)
        origins, directions, weights, tfar = self.rays(points, base, buffers)
        # Valid by construction (finite float32, unit directions), so the
        # rays go to Embree without TraceScene's per-ray checks.
        if self.occlusion:
            t = self.scene.occlusion_codes_prepared(origins, directions, tfar)  # int32: 0 where blocked
        else:
            t = self.scene.distance_prepared(origins, directions, tfar)
        totals, fractions, summary = buffers[-1]
        for d in range(len(self.definitions)):
            _replicate_summary(t, self.occlusion, weights, count, self._weights[d], self._falloffs[d], self._radii[d], totals, fractions, summary, points, summaries[d])

    def rays(self, points, base, buffers):
        """Origins, unit directions (of the sampler's density), uniform weights (mixed density only) and tfar (the largest radius) of the first ``len(base[0])`` samples of each row of ``points``, in ``buffers``.

        ``buffers`` are (3, n), (3, n), (n,) and (n,) float32 arrays for the
        ``n = P * R * S`` rays, a (3, R, P) one for the
        rows' shifts, a (4, 3, P) one for the points' frames and the
        points' scratch for :func:`_chunk_frames`. One contiguous array per
        coordinate is what the compiled loop vectorises, and Embree reads
        the (n, 3) transposed views as fast as packed rays.
        """
        origins, directions, weights, tfar, shifts, frame, surface_scratch, _ = buffers
        error = _chunk_rays(points, self.points, self.normals, self.scene.offset_scale, self.key, base, self.reach, self.density, surface_scratch, frame, shifts, origins, directions, weights, tfar)
        if error:
            raise ValueError(offset_error(error))
        return origins.T, directions.T, weights, tfar


#: Densities of cos(theta) = z the directions are drawn from: the even mix 1/2 + z, uniform 1, cosine 2z.
MIXED, UNIFORM, COSINE = 0, 1, 2


def _density(definitions) -> int:
    """The density the rays of ``definitions`` are drawn from: the one their weighting asks for where all share it (a weight of 1 per ray), the even mix otherwise."""
    weightings = {weighting for weighting, _, _ in definitions}
    if weightings == {"uniform"}:
        return UNIFORM
    if weightings == {"cosine"}:
        return COSINE
    return MIXED


def _weight_code(density: int, weighting: str) -> int:
    """How :func:`_replicate_summary` weighs a ray of ``density`` under ``weighting``: 0 by its uniform weight w = 1 / (1/2 + z), 1 by the cosine one 2 - w (both for the mixed density), 2 by 1 (the weighting's own density)."""
    if density != MIXED:
        return 2
    return 0 if weighting == "uniform" else 1


_thread_scratch = threading.local()


def _scratch(points: int, samples: int, replicates: int):
    """This thread's buffers for the rays of ``points`` points at ``samples`` a replicate, ``replicates`` of them (:meth:`_Sampler.rays`), and their sums (:func:`_replicate_summary`), reused chunk after chunk.

    Fresh pages for every chunk cost as much as building its rays; a
    thread traces one chunk at a time, so its buffers are free again when
    it takes the next, and chunks of one size (all but the last) take the
    very same views. Every view is C-contiguous: the compiled loops
    vectorise those, and not strided ones.
    """
    cached = getattr(_thread_scratch, "views", None)
    if cached is not None and cached[0] == (points, samples, replicates):
        return cached[1]
    rays, rows = points * replicates * samples, points * replicates
    origins, directions, weights, tfar = _carve(_grown("rays", 8 * rays, np.float32), (3, rays), (3, rays), (rays,), (rays,))
    shifts, frame, p32, offset = _carve(_grown("per_point", 3 * rows + 18 * points, np.float32), (3, replicates, points), (4, 3, points), (points, 3), (points, 3))
    totals, fractions, summary, units = _carve(_grown("sums", 2 * rows + 6 * points, np.float64), (replicates, points), (points, replicates), (3, points), (points, 3))
    views = origins, directions, weights, tfar, shifts, frame, (p32, units, offset.view(np.int32)), (totals, fractions, summary)
    _thread_scratch.views = ((points, samples, replicates), views)
    return views


def _carve(flat: np.ndarray, *shapes) -> list:
    """Consecutive views of the flat buffer ``flat``, one of each shape."""
    views, start = [], 0
    for shape in shapes:
        size = math.prod(shape)
        views.append(flat[start : start + size].reshape(shape))
        start += size
    return views


def _grown(name: str, size: int, dtype) -> np.ndarray:
    """This thread's flat buffer ``name``, at least ``size`` long (grown, never shrunk), as its first ``size`` elements."""
    buffer = getattr(_thread_scratch, name, None)
    if buffer is None or buffer.size < size:
        buffer = np.empty(max(size, RAYS_PER_CHUNK), dtype)
        setattr(_thread_scratch, name, buffer)
    return buffer[:size]


#: Falloffs as the compiled loops number them.
_FALLOFF_CODES = {name: code for code, name in enumerate(FALLOFFS)}


@njit(nogil=True, cache=True, error_model="numpy")
def _chunk_rays(chunk, points, normals, scale, key, base, reach, density, surface_scratch, frame, shifts, out_o, out_d, out_w, out_t):  # pragma: no cover - compiled
    """:meth:`_Sampler.rays` of the points ``chunk`` in one compiled call (one dispatch a chunk): frames, shifts, rays of ``density``, and ``tfar`` = ``reach``; 0, or the code of what was wrong with a point."""
    error = _chunk_frames(chunk, points, normals, np.float32(scale), *surface_scratch, frame)
    if error:
        return error
    row_shifts(chunk, key, shifts)
    _hemisphere_rays(*base, shifts[0], shifts[1], shifts[2], frame, density, out_o, out_d, out_w)
    out_t[:] = reach  # not in the loop above: a ninth stream there kept LLVM from vectorising it
    return 0


@njit(nogil=True, cache=True, error_model="numpy")
def _chunk_frames(chunk, points, normals, scale, p32, units, origin_bits, frame):  # pragma: no cover - compiled
    """The ray origins, tangents, bitangents and normals of the points ``chunk`` (indices into ``points``, ``normals`` (N, 3)) into ``frame`` (4, 3, P); 0, or the code of what was wrong (:func:`reference.ray_offset.offset_error`).

    Each normal is divided by its length in float64 (a point is refused if
    it is not finite, a normal if it is not finite or zero), the origin is
    the point's Waechter & Binder offset along it, and the tangents are
    Duff et al.'s (:func:`_tangent_frame`). ``p32``, ``units`` and
    ``origin_bits`` are (P, 3) scratch.
    """
    bad_point = bad_normal = zero_normal = False
    for i in range(chunk.shape[0]):
        k = chunk[i]
        x, y, z = np.float64(normals[k, 0]), np.float64(normals[k, 1]), np.float64(normals[k, 2])
        length = np.sqrt((x * x + y * y) + z * z)
        bad_normal |= not np.isfinite(length)
        zero_normal |= length == 0.0
        units[i, 0], units[i, 1], units[i, 2] = x / length, y / length, z / length
        for c in range(3):
            bad_point |= not np.isfinite(points[k, c])
            p32[i, c] = np.float32(points[k, c])
    if bad_point or bad_normal or zero_normal:
        return 1 if bad_point else 2 if bad_normal else 4
    error = offset_along_normals(p32, units, scale, origin_bits)
    origins = origin_bits.view(np.float32)
    for c in range(3):
        for i in range(chunk.shape[0]):
            frame[0, c, i] = origins[i, c]
            frame[3, c, i] = np.float32(units[i, c])
    _tangent_frame(units, frame[1], frame[2])
    return error


@njit(nogil=True, cache=True, error_model="numpy")
def _hemisphere_rays(base_u, base_cos, base_sin, shift_u, shift_cos, shift_sin, frame, density, out_o, out_d, out_w):  # pragma: no cover - compiled
    """Sample k of replicate j of the chunk's point i into column ``(k * R + j) * P + i`` of ``out_o``, ``out_d`` (3, n) and, for the mixed density, ``out_w``.

    cos(theta) = z is drawn from ``density`` (``MIXED``, ``UNIFORM`` or
    ``COSINE``) by inverting its CDF, so the point set stays stratified.
    Under the mixed density ``out_w`` is the sample's uniform weight,
    1 / (1/2 + z) (the densities' ratio, :func:`_replicate_summary`):
    divided here once, in float32 on SIMD registers, not once per
    definition in float64; under a matched density every weight is 1 and
    ``out_w`` is not written.

    Replicate j of point i is shifted by ``shift_u[j, i]`` and turned by
    (``shift_cos[j, i]``, ``shift_sin[j, i]``) (each (R, P)); ``frame``
    (4, 3, P) holds the points' ray origins, tangents, bitangents and
    normals. The points are the innermost loop, hundreds long, which SIMD
    registers fill (a replicate's few samples do not). float32 throughout,
    operation for operation the same whatever the chunk, so the rays are
    bit-reproducible.
    """
    count, replicates, n_points = base_u.shape[0], shift_u.shape[0], shift_u.shape[1]
    o, t, b, n = frame[0], frame[1], frame[2], frame[3]
    for k in range(count):
        bu, bc, bs = base_u[k], base_cos[k], base_sin[k]
        for j in range(replicates):
            first = (k * replicates + j) * n_points
            for i in range(n_points):
                u = bu + shift_u[j, i]
                u = u - np.float32(1.0) if u >= np.float32(1.0) else u
                if density == 0:
                    # cos(theta) with density 1/2 + z, the even mix of the uniform (1) and cosine (2z)
                    # densities: the inverse of its CDF (z + z^2) / 2.
                    z = np.sqrt(np.float32(0.25) + np.float32(2.0) * u) - np.float32(0.5)
                elif density == 1:
                    z = u  # uniform: CDF z
                else:
                    z = np.sqrt(u)  # cosine: CDF z^2
                rho = np.sqrt(max(np.float32(1.0) - z * z, np.float32(0.0)))
                # The row's azimuth shift turns the base angle: cos(a + b), sin(a + b).
                x = rho * (bc * shift_cos[j, i] - bs * shift_sin[j, i])
                y = rho * (bs * shift_cos[j, i] + bc * shift_sin[j, i])
                ray = first + i
                out_o[0, ray], out_o[1, ray], out_o[2, ray] = o[0, i], o[1, i], o[2, i]
                out_d[0, ray] = x * t[0, i] + y * b[0, i] + z * n[0, i]
                out_d[1, ray] = x * t[1, i] + y * b[1, i] + z * n[1, i]
                out_d[2, ray] = x * t[2, i] + y * b[2, i] + z * n[2, i]
                if density == 0:
                    out_w[ray] = np.float32(1.0) / (np.float32(0.5) + z)


@njit(nogil=True, cache=True, error_model="numpy")
def _replicate_summary(t, occlusion, weights, count, weight_code, falloff, radius, totals, fractions, summary, points, out):  # pragma: no cover - compiled
    """Under one definition, each replicate j of the chunk's point i from its ``count`` samples, ``fractions[i, j]`` = 1 - mean occlusion, and their :func:`summarise` into ``summary`` (3, P), and from there into the points' columns ``points[i]`` of ``out`` (3, N).

    The rays are laid out as :func:`_hemisphere_rays` writes them; ``t`` is
    each ray's first hit (float32, the largest radius on a miss) or, where
    ``occlusion``, an occlusion query's int32 answer (0 where blocked).
    ``weight_code`` is :func:`_weight_code`'s, ``falloff`` the definition's;
    ``totals`` (R, P) is scratch. A sample of the mixed density (1/2 + z)
    occludes by its weight, ``w = 1 / (1/2 + z)`` uniform (``weights``) or
    2z / (1/2 + z) = 2 - w cosine (both within [0, 2], so neither weighting
    pays for the other's directions with unbounded weights), a sample of
    the weighting's own density by 1, times the falloff at its first hit
    t: [t < r], 1 - t/r or 1 - (t/r)^2 (0 beyond r, and for a miss). Nothing
    in the loop over the rays divides: a division per ray kept it several
    times slower than its loads.

    Compiled with numpy's error model: numba's default checks every
    division for a zero divisor, which keeps the loops from vectorising.
    No divisor here can be 0 (r > 0, count >= 1), and IEEE division gives
    the same bits either way.
    """
    replicates, n_points = totals.shape
    per_radius = 1.0 / radius  # 0 for an unbounded radius, which has no falloff
    # The cut-off in the float32 that t is measured in: a miss returns tfar, float32(largest r), itself,
    # and where float32 rounds r down (1e-4, 0.7) a float64 r counted every miss as a hit (AO 0 everywhere).
    cutoff = np.float64(np.float32(radius))
    totals[:, :] = 0.0
    for j in range(replicates):  # a replicate's totals (one row) stay in L1 over its samples; all of them would not
        for k in range(count):
            first = (k * replicates + j) * n_points
            if occlusion:  # an occlusion query's answers: the falloff is "none"
                for i in range(n_points):
                    blocked = t[first + i] == 0
                    if weight_code == 2:
                        totals[j, i] += 1.0 if blocked else 0.0
                    else:
                        w = np.float64(weights[first + i])
                        totals[j, i] += (w if weight_code == 0 else 2.0 - w) if blocked else 0.0
            else:
                for i in range(n_points):
                    hit = np.float64(t[first + i])
                    if weight_code == 2:
                        weight = 1.0
                    else:
                        w = np.float64(weights[first + i])
                        weight = w if weight_code == 0 else 2.0 - w
                    q = hit * per_radius
                    shape = 1.0 if falloff == 0 else 1.0 - q if falloff == 1 else 1.0 - q * q
                    totals[j, i] += weight * shape if hit < cutoff else 0.0
    per_count = 1.0 / count  # a multiplication per replicate, not a division (exact for a power-of-two count)
    for i in range(n_points):
        for j in range(replicates):
            fractions[i, j] = 1.0 - totals[j, i] * per_count
    rays = np.full(n_points, count * replicates)
    summarise_rows(fractions, rays, summary[0], summary[1], summary[2])
    for c in range(3):
        for i in range(n_points):
            out[c, points[i]] = summary[c, i]


@njit(nogil=True, cache=True)
def _tangent_frame(normals, tangent, bitangent):  # pragma: no cover - compiled
    """Tangent and bitangent of each unit normal (N, 3) float64, into (3, N) float32 arrays: the branchless orthonormal basis of Duff et al. (2017)."""
    for i in range(normals.shape[0]):
        x, y, z = normals[i, 0], normals[i, 1], normals[i, 2]
        sign = 1.0 if z >= 0.0 else -1.0
        a = -1.0 / (sign + z)
        b = x * y * a
        tangent[0, i], tangent[1, i], tangent[2, i] = 1.0 + sign * x * x * a, sign * b, -sign * x
        bitangent[0, i], bitangent[1, i], bitangent[2, i] = b, sign + y * y * a, -y
