"""Throughput of the AO truth against raw Embree OCCLUDED queries on the same rays.

The rays are those of ``reference.ambient_occlusion`` for every G-buffer
point of the built-in scene ``corner-room``: ``--samples`` per point, over
the hemisphere of the point's normal (uniform AO, no falloff: directions of
the uniform density, each an occlusion query up to r, as the truth asks
where no definition needs a hit's distance).
Three ways of tracing them are timed side by side, interleaved (so machine
noise hits all of them), after one warm-up each:

- ``truth``: ``reference.ambient_occlusion(scene, points, normals, ...)``,
  the full truth: the Waechter & Binder offset, the shifted point set, the
  directions and lengths built per chunk, the threaded Embree queries and
  the per-point counts and standard errors, through the scene's default
  binding (``reference.embree_calls``: packets of 8 from a compiled loop);
- ``truth, embreex binding``: the same truth on a ``TraceScene(...,
  binding="embreex")``, its queries ``EmbreeScene.run`` calls (the truth
  before the direct binding);
- ``raw run``: one ``EmbreeScene.run(o, d, tfar, query='OCCLUDED')`` call on
  the same rays prepared up front (``reference.ambient_occlusion_rays``):
  Embree alone, on one thread;
- ``raw run, threaded``: the prepared rays in chunks on a persistent, warm
  pool of the same thread count, in three ways (``throughput_table``): what
  Embree alone does with every core busy. The ratio column is against the
  fastest.

Goal: truth >= 1.0 of the baseline (past raw ``embreex``, issue 31); both
truths' ratios are printed, measured side by side. The CPU-time lines, the
baseline's CPU time over each truth's, are the ratios each truth's own work
(offset, frames, shifts, directions, sums) allows with no thread ever idle.
The AO of ``truth`` and of ``raw run`` must be identical, and both truths'
bit for bit, or the script exits non-zero.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from hybrid.scene.builtin import builtin_scene
from hybrid.pipeline.frame import Frame
from hybrid.raster.gbuffer import COVERAGE, NORMAL, POSITION, GBufferPass
from hybrid.core.graph import run_pass
from hybrid.scene.source import parse_resolution
from reference import TraceScene, ambient_occlusion, ambient_occlusion_rays
from reference.ambient_occlusion import REPLICATES, points_per_chunk

from throughput_table import print_cpu_bound, print_throughput_table, raw_threaded, time_side_by_side  # benchmarks/, beside this script

SCENE = "corner-room"
RADIUS = 1.0




def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(512, 384), help="WxH of the G-buffer (default 512x384)")
    parser.add_argument("--samples", type=int, default=64, help="rays per point (default 64)")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of each method; the median is reported (default 5)")
    parser.add_argument("--threads", type=int, default=None, help="worker threads (default os.cpu_count())")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.samples < 1:
        parser.error("--repeats and --samples must be at least 1")

    scene = builtin_scene(SCENE).with_resolution(*args.resolution)
    trace = TraceScene(*scene.triangles(), threads=args.threads)
    legacy = TraceScene(*scene.triangles(), threads=args.threads, binding="embreex")
    gbuf = run_pass(GBufferPass(), Frame(scene), {})
    points, normals = gbuf[POSITION][gbuf[COVERAGE]], gbuf[NORMAL][gbuf[COVERAGE]]
    seed = 0
    origins, directions, _, ray_point = ambient_occlusion_rays(trace, points, normals, radius=RADIUS, samples=args.samples, seed=seed)
    n_rays = len(origins)
    embree = legacy.embreex_scene  # raw embreex: the baseline, as before the direct binding

    pool = ThreadPoolExecutor(trace.threads)  # persistent, warm: the best use of the baseline's threads

    # tfar is filled where the rays are traced, as the truth fills its own (an OCCLUDED query only reads it).
    reach = np.float32(RADIUS)

    def raw_occluded(s, out):
        tfar = np.full(s.stop - s.start, reach)
        out[:] = embree.run(origins[s], directions[s], dists=tfar, query="OCCLUDED")  # 0 where blocked

    truth_chunk = points_per_chunk(len(points), args.samples // REPLICATES, trace.threads) * args.samples  # the rays of the truth's work items
    baselines = raw_threaded(pool, trace, n_rays, raw_occluded, np.int32, chunk=truth_chunk)
    methods = {
        "truth (ambient_occlusion)": lambda: ambient_occlusion(
            trace, points, normals, radius=RADIUS, samples=args.samples, seed=seed
        ),
        "truth, embreex binding": lambda: ambient_occlusion(
            legacy, points, normals, radius=RADIUS, samples=args.samples, seed=seed
        ),
        "raw run (1 call, 1 thread)": lambda: embree.run(origins, directions, dists=np.full(n_rays, reach), query="OCCLUDED"),
        **baselines,
    }
    results, times, cpu = time_side_by_side(methods, args.repeats)

    # The truth's estimator on the raw answers: the directions have the uniform density, so a ray blocked within r occludes by 1.
    hit = results["raw run (1 call, 1 thread)"] == 0
    occlusion = np.bincount(ray_point, hit, minlength=len(points)) / args.samples
    raw_ao = 1.0 - occlusion
    same = np.allclose(results["truth (ambient_occlusion)"].ao, raw_ao, atol=1e-5)
    same = same and all(np.array_equal(results[name], results["raw run (1 call, 1 thread)"]) for name in baselines)
    same = same and np.array_equal(results["truth, embreex binding"].ao, results["truth (ambient_occlusion)"].ao)

    print(f"scene {scene.name} {args.resolution[0]}x{args.resolution[1]}, {len(points)} points x {args.samples} "
          f"AO rays (uniform, no falloff, r = {RADIUS:g}) = {n_rays} rays")
    print(f"os.cpu_count() = {os.cpu_count()}, threads used = {trace.threads}, repeats = {args.repeats} (median)")
    print(f"truth's binding: {trace.binding}; baseline: embreex's EmbreeScene.run")
    base = print_throughput_table(times, cpu, n_rays, trace.threads)
    truths = ("truth (ambient_occlusion)", "truth, embreex binding")
    for name in truths:
        print(f"ratio {name} / raw run threaded on {trace.threads} threads = {base / statistics.median(times[name]):.2f} (goal >= 1.0)")
    for name in truths:
        print(f"{name}: ", end="")
        print_cpu_bound(times, cpu, name)
    print(f"AO the same (truth == the estimator on raw hits, to 1e-5; both bindings' truths bit for bit): {'yes' if same else 'NO'} (mean AO {raw_ao.mean():.4f})")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
