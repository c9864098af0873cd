"""Time to an accuracy: hybrid's cosine AO truth against Mitsuba 3's samplers, on the same points, against the closed form.

On the plane pixels of ``sphere-over-plane`` (``benchmarks/ao_truth_calibration.py``:
cosine AO with unbounded radius is exactly ``1 - R^2 (c - p)_y / |c - p|^3``
there) each estimator is brought to a mean absolute error (MAE) of each
``--targets`` value, with the smallest ray count per point that reaches it
(the MAE is the mean over ``--seeds`` seeds; counts are searched on a ladder,
bisected, so a count is the smallest of the ladder's that reaches the
target where the MAE falls with the count, which it does here):

- hybrid: ``reference.ambient_occlusion(weighting="cosine", samples=n)``,
  ``--replicates`` replicates (the AO truth pass's ``TRUTH_REPLICATES``
  unless given) of ``--sequence`` (the API's default, ``lattice``), ladder
  ``replicates * m``: m in steps of about 5% (for ``sobol``, a power of two
  or 1.5 times one: other prefixes are no nets);
- Mitsuba 3 (``llvm_ad_rgb``, optional: ``pip install mitsuba``, or the
  ``bench`` extra), every sampler: ``independent``, ``stratified``,
  ``multijitter``, ``orthogonal``, ``ldsampler``, each at the counts it
  accepts (it rounds a count to a square, a prime's square or a power of
  two). Mitsuba 3 has no ambient-occlusion integrator (its ``aov``
  integrator has no AO), so the integrand is written with Dr.Jit: from the
  same float32 points and normals, one cosine-distributed direction per
  sample from the sampler's ``next_2d`` (the concentric map and
  ``z = sqrt(1 - x^2 - y^2)``: ``mi.warp.square_to_cosine_hemisphere``'s
  own formula, written out because its ``safe_sqrt`` compiles to an
  ``llvm.maximum`` that the LLVM 14 and 15 of this machine cannot select),
  one ``scene.ray_test`` each, the samples of a point summed with
  ``dr.block_sum``. Sample ``k`` of point ``i`` is lane ``i * spp + k``, with
  ``set_samples_per_wavefront(spp)``, as Mitsuba's own integrators lay
  out a pixel's samples, so every point gets its own permutation.

Both run warm (the kernel compiled, the scene built, one untimed call
first) on ``--threads`` threads (``dr.set_thread_count``); the time is the
median of ``--repeats`` calls, each a new seed, the two interleaved round by
round so that a machine's load falls on both alike; the CPU time (all
threads, ``time.process_time``) beside it, which another process's load
sways less. Printed per target:
each estimator's count, MAE and time, Mitsuba's best sampler, the ratio
hybrid / Mitsuba's best, and beside it hybrid's calibration at that count
over the timed runs: RMS actual error over RMS reported error, the
reported one pooled over same-surface neighbours as the truth pass reports
it (``hybrid.truth.pooled_error``) and the pixel's own, and the bias (mean
error, with its standard error). Goal (issue 31): ratio <= 0.5, calibration
within 0.8-1.25, |bias| <= 5e-5.

Without Mitsuba the hybrid rows are printed and a line says it is missing;
the exit status is 0 either way.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ao_truth_calibration import closed_form, plane_pixels  # noqa: E402

from hybrid.core import names  # noqa: E402
from hybrid.scene.source import parse_resolution  # noqa: E402
from hybrid.truth.pooled_error import pooled_stderr  # noqa: E402
from hybrid.truth.ambient_occlusion import TRUTH_REPLICATES  # noqa: E402
from reference import ambient_occlusion  # noqa: E402

SAMPLERS = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler")


def ladder(low: int, high: int, steps) -> list[int]:
    """The counts ``steps`` gives (an increasing list) within [low, high]."""
    return [n for n in steps if low <= n <= high]


def smallest_reaching(counts, mae_of, target):
    """The smallest of ``counts`` (increasing) whose ``mae_of(count)`` is at most ``target``, by bisection, and that MAE; (None, MAE at the largest) if none does."""
    seen = {}

    def mae(i):
        if i not in seen:
            seen[i] = mae_of(counts[i])
        return seen[i]

    if mae(len(counts) - 1) > target:
        return None, mae(len(counts) - 1)
    low, high = -1, len(counts) - 1  # mae(high) <= target; every index <= low fails (or is none)
    while high - low > 1:
        middle = (low + high) // 2
        if mae(middle) <= target:
            high = middle
        else:
            low = middle
    return counts[high], mae(high)


class Hybrid:
    def __init__(self, scene, points, normals, replicates, sequence, threads):
        self.scene, self.points, self.normals, self.replicates, self.sequence, self.threads = scene, points, normals, replicates, sequence, threads
        if sequence == "sobol":  # a prefix of a power of two is a net, of 1.5 times one nearly
            sizes = {m for k in range(0, 16) for m in (1 << k, 3 << k >> 1)}
        else:  # any size is as good: steps of about 5%
            sizes = {round(8 * 1.05**k) for k in range(0, 160)}
        self.counts = sorted(replicates * m for m in sizes if m >= 8)

    def __call__(self, n, seed):
        return ambient_occlusion(
            self.scene, self.points, self.normals, samples=n, weighting="cosine", seed=seed, threads=self.threads, replicates=self.replicates, sequence=self.sequence
        )


class Mitsuba:
    """The cosine AO of the points by one Mitsuba sampler, traced with Dr.Jit (module docstring)."""

    def __init__(self, mi, dr, trace_scene, points, normals):
        self.mi, self.dr = mi, dr
        vertices, faces = trace_scene.vertices.astype(np.float32), trace_scene.faces.astype(np.uint32)
        mesh = mi.Mesh("mesh", vertex_count=len(vertices), face_count=len(faces), has_vertex_normals=False)
        params = mi.traverse(mesh)
        params["vertex_positions"] = mi.Float(vertices.ravel())
        params["faces"] = mi.UInt32(faces.ravel())
        params.update()
        self.scene = mi.load_dict({"type": "scene", "mesh": mesh})
        self.n = len(points)
        self.points = mi.Point3f(*(mi.Float(np.ascontiguousarray(points[:, c], dtype=np.float32)) for c in range(3)))
        self.normals = mi.Vector3f(*(mi.Float(np.ascontiguousarray(normals[:, c], dtype=np.float32)) for c in range(3)))
        self.offset = 1e-4 * float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
        self._samplers = {}

    def sampler(self, kind, spp):
        if (kind, spp) not in self._samplers:
            self._samplers[kind, spp] = self.mi.load_dict({"type": kind, "sample_count": spp})
        return self._samplers[kind, spp]

    def count(self, kind, spp):
        """The count Mitsuba's ``kind`` takes for a requested ``spp``."""
        return self.sampler(kind, spp).sample_count()

    def __call__(self, kind, spp, seed):
        mi, dr = self.mi, self.dr
        sampler = self.sampler(kind, spp)
        spp = sampler.sample_count()
        sampler.set_samples_per_wavefront(spp)
        sampler.seed(dr.opaque(mi.UInt32, seed), self.n * spp)
        point = dr.arange(mi.UInt32, self.n * spp) // spp
        p, n = dr.gather(mi.Point3f, self.points, point), dr.gather(mi.Vector3f, self.normals, point)
        disk = mi.warp.square_to_uniform_disk_concentric(sampler.next_2d())
        z2 = 1.0 - dr.square(disk.x) - dr.square(disk.y)
        local = mi.Vector3f(disk.x, disk.y, dr.sqrt(dr.select(z2 > 0.0, z2, 0.0)))
        ray = mi.Ray3f(p + n * self.offset, mi.Frame3f(n).to_world(local))
        escaped = dr.select(self.scene.ray_test(ray), 0.0, 1.0)
        return (dr.block_sum(escaped, spp) / spp).numpy().astype(np.float64)


def mitsuba_counts(kind, high):
    """Requested counts for ``kind``, increasing: squares for the stratified samplers (orthogonal rounds to a prime's), powers of four for ldsampler, both squares and powers of two for independent."""
    if kind == "ldsampler":
        return ladder(16, high, [1 << k for k in range(4, 16, 2)])  # it takes a square power of two
    if kind == "orthogonal":
        return ladder(16, high, [p * p for p in range(2, 64) if all(p % d for d in range(2, p))])
    squares = [k * k for k in range(4, 64)]
    if kind == "independent":
        return ladder(16, high, sorted(set(squares) | {1 << k for k in range(4, 16)}))
    return ladder(16, high, squares)


def median_time(call, repeats):
    times = []
    for seed in range(repeats):
        start = time.perf_counter()
        call(seed)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def load_mitsuba(threads):
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as error:
        return None, f"Mitsuba 3 is not installed ({error}); `pip install mitsuba` (the bench extra) adds it"
    try:
        mi.set_variant("llvm_ad_rgb")
    except Exception as error:  # no LLVM: the variant cannot run here
        return None, f"Mitsuba's llvm_ad_rgb variant is unavailable ({error})"
    dr.set_thread_count(threads)
    mi.set_log_level(mi.LogLevel.Error)
    return (mi, dr), f"Mitsuba {mi.__version__} (Dr.Jit {dr.__version__}), llvm_ad_rgb, {threads} threads"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(256, 256))
    parser.add_argument("--targets", type=float, nargs="+", default=[0.005, 0.0025])
    parser.add_argument("--seeds", type=int, default=2, help="seeds each MAE of the search is averaged over")
    parser.add_argument("--repeats", type=int, default=5, help="timed calls (seeds 0..repeats-1), median")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--replicates", type=int, default=TRUTH_REPLICATES, help=f"hybrid's replicates (default {TRUTH_REPLICATES}, the AO truth pass's)")
    parser.add_argument("--sequence", default="lattice", choices=("lattice", "sobol", "stratified"), help="hybrid's point set (default lattice, the API's)")
    parser.add_argument("--max-rays", type=int, default=2048, help="the largest count searched, per point")
    parser.add_argument("--samplers", nargs="+", default=list(SAMPLERS), choices=SAMPLERS)
    parser.add_argument("--no-mitsuba", action="store_true", help="hybrid alone")
    args = parser.parse_args()
    replicates = args.replicates

    plane, points, normals, gbuffer, frame = plane_pixels(args.resolution)
    scene = frame.trace_scene
    expected = closed_form(points)
    hybrid = Hybrid(scene, points, normals, replicates, args.sequence, args.threads)

    def mae(values):
        return float(np.mean(np.abs(values - expected)))

    def hybrid_mae(n):
        return float(np.mean([mae(hybrid(n, 1000 + s).ao) for s in range(args.seeds)]))

    mitsuba, line = (None, "Mitsuba: left out (--no-mitsuba)") if args.no_mitsuba else load_mitsuba(args.threads)
    print(f"sphere-over-plane {args.resolution[0]}x{args.resolution[1]}: {len(points)} plane pixels, cosine AO, r = inf, against the closed form; "
          f"MAE over {args.seeds} seeds, time the median of {args.repeats} warm calls, {args.threads} threads")
    print(line)
    if mitsuba is not None:
        mitsuba = Mitsuba(*mitsuba, scene, points, normals)

    hybrid(hybrid.counts[0], 999)  # warm: compiled loops, scipy's Sobol'
    for target in args.targets:
        print(f"\nMAE {target:g}")
        n, n_mae = smallest_reaching(ladder(1, args.max_rays, hybrid.counts), hybrid_mae, target)
        if n is None:
            print(f"  hybrid: no count up to {args.max_rays} reaches it (MAE {n_mae:.5f} there)")
            continue
        chosen = {}
        for kind in args.samplers if mitsuba is not None else ():
            counts = sorted({mitsuba.count(kind, spp) for spp in mitsuba_counts(kind, args.max_rays)})
            spp, spp_mae = smallest_reaching(counts, lambda spp, kind=kind: float(np.mean([mae(mitsuba(kind, spp, 1000 + s)) for s in range(args.seeds)])), target)
            if spp is None:
                print(f"  mitsuba {kind:<12} no count up to {args.max_rays} reaches it (MAE {spp_mae:.5f} there)")
                continue
            mitsuba(kind, spp, 999)  # warm: this count's kernel compiled
            chosen[kind] = (spp, spp_mae)
        # Interleaved rounds: every estimator's call of one seed, then the next seed.
        calls = {"hybrid": lambda seed: runs.append(hybrid(n, seed))} | {kind: (lambda seed, kind=kind: mitsuba(kind, chosen[kind][0], seed)) for kind in chosen}
        wall, cpu, runs = {name: [] for name in calls}, {name: [] for name in calls}, []
        for seed in range(args.repeats):
            for name, call in calls.items():
                start, start_cpu = time.perf_counter(), time.process_time()
                call(seed)
                wall[name].append(time.perf_counter() - start)
                cpu[name].append(time.process_time() - start_cpu)
        wall, cpu = ({name: statistics.median(values) for name, values in times.items()} for times in (wall, cpu))
        print(f"  {'':<20} {'count':>9}  {'MAE':>7}  {'wall s':>7}  {'CPU s':>7}")
        print(f"  {'hybrid':<20} {n:5d} rays  {n_mae:.5f}  {wall['hybrid']:7.3f}  {cpu['hybrid']:7.3f}  ({replicates} replicates of {n // replicates}, {args.sequence})")
        for kind, (spp, spp_mae) in chosen.items():
            print(f"  {'mitsuba ' + kind:<20} {spp:5d} spp   {spp_mae:.5f}  {wall[kind]:7.3f}  {cpu[kind]:7.3f}")
        calibration = calibration_row(runs, expected, plane, gbuffer, frame)
        if chosen:
            best = min(chosen, key=wall.get)
            print(f"  ratio hybrid / mitsuba {best}: {wall['hybrid'] / wall[best]:.2f} wall, {cpu['hybrid'] / cpu[best]:.2f} CPU (goal <= 0.5)   {calibration}")
        else:
            print(f"  {calibration}")


def calibration_row(runs, expected, plane, gbuffer, frame):
    """Hybrid's calibration over ``runs``: RMS actual / RMS reported error, pooled (as reported) and own, and the bias."""
    errors = np.concatenate([run.ao - expected for run in runs])
    own = np.concatenate([run.stderr for run in runs])
    eye = frame.scene.camera.eye
    pooled = np.concatenate([pooled_stderr(run.stderr, run.samples, plane, gbuffer[names.POSITION], gbuffer[names.NORMAL], eye) for run in runs])
    rms = math.sqrt(np.mean(errors**2))
    bias, bias_se = errors.mean(), errors.std(ddof=1) / math.sqrt(errors.size)
    return (f"calibration actual/reported {rms / math.sqrt(np.mean(pooled**2)):.3f} pooled, {rms / math.sqrt(np.mean(own**2)):.3f} own; "
            f"bias {bias:+.1e} +- {bias_se:.1e}")


if __name__ == "__main__":
    main()
