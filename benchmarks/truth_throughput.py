"""Throughput of the hard-shadow truth against raw Embree, on the same ~1M shadow rays.

The rays are those of the truth pass ``truth:sun`` of the built-in scene
``pillars``: one per G-buffer receiver pixel, from its offset point toward
the sun, unbounded. These ways of tracing them are timed side by side,
interleaved (so machine noise hits all of them), after one warm-up each:

- ``truth``: ``reference.directional_visibility(scene, points, normals,
  to_light)``, the full truth path: input validation, then, chunk by chunk
  on the scene's thread pool, the Waechter & Binder origin offset and the
  Embree query, through the scene's default binding
  (``reference.embree_calls``: one compiled call a chunk that offsets the
  origins block by block and traces them in packets);
- ``truth, embreex binding``: the same truth on a ``TraceScene(...,
  binding="embreex")``: each chunk offset by ``offset_ray_origin``, then
  one ``EmbreeScene.run`` call (the truth before the direct binding);
- ``raw run``: one ``EmbreeScene.run(o, d, tfar, query='OCCLUDED')`` call on
  the same offset origins and ``tfar`` prepared up front as float32 arrays,
  and the direction as one row (which embreex reuses for every ray, as the
  truth's shared direction is): Embree alone, on one thread;
- ``occluded``: ``TraceScene.occluded`` on the prepared rays: threaded, with
  its ray validation but without the offset;
- ``offset only``: the truth's chunks on its threads with the Waechter &
  Binder offset and no Embree query: what the truth adds to Embree, alone
  (where it streams its points and normals from memory, as in the truth);
- ``raw run, threaded``: the prepared rays split into chunks, each one
  ``EmbreeScene.run`` call, on a persistent, warm pool of the same thread
  count, in three ways (``throughput_table``): what Embree alone does with
  every core busy. The fastest is the baseline, and the ratio column is
  against it.

Goal: ``truth`` >= 1.0 of the baseline (past raw ``embreex``, issue 31);
both truths' ratios are printed, measured side by side. ``offset only``,
rays/s per thread and CPU time say where the time goes; the CPU-time lines,
the baseline's CPU time over each truth's, are the ratios each truth's own
work allows with no thread ever idle. The visibilities of both truths and
of ``raw run`` must be identical, or the script exits non-zero.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from hybrid.scene.builtin import DEFAULT_SCENE, builtin_scene
from hybrid.pipeline.frame import Frame
from hybrid.raster.gbuffer import COVERAGE, NORMAL, POSITION, GBufferPass
from hybrid.core.graph import run_pass
from hybrid.scene.source import parse_resolution
from hybrid.truth.receivers import receivers
from reference import TraceScene, directional_visibility, offset_ray_origin

from throughput_table import print_cpu_bound, print_throughput_table, raw_threaded, time_side_by_side  # benchmarks/, beside this script




def _binding(trace) -> str:
    if trace.binding == "embree_calls":
        return f"reference.embree_calls (Embree {trace._calls.version}, packets of {trace._calls.width})"
    return trace.binding


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(1280, 960), help="WxH of the G-buffer (default 1280x960)")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of each method; the median is reported (default 5)")
    parser.add_argument("--threads", type=int, default=None, help="worker threads of the threaded paths (default os.cpu_count())")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    if args.threads is not None and args.threads < 1:
        parser.error("--threads must be at least 1")

    scene = builtin_scene(DEFAULT_SCENE).with_resolution(*args.resolution)
    light = scene.lights[0]
    frame = Frame(scene)
    trace = TraceScene(*scene.triangles(), threads=args.threads)
    legacy = TraceScene(*scene.triangles(), threads=args.threads, binding="embreex")
    gbuf = run_pass(GBufferPass(), frame, {})
    mask = receivers(light, gbuf[POSITION], gbuf[COVERAGE], gbuf[NORMAL])
    points, normals = gbuf[POSITION][mask], gbuf[NORMAL][mask]
    to_light = -light.direction
    n = len(points)

    # The rays exactly as directional_visibility builds them, prepared once.
    l32 = (to_light / np.linalg.norm(to_light)).astype(np.float32)
    origins = offset_ray_origin(points, normals, l32)
    dirs = np.ascontiguousarray(np.broadcast_to(l32, origins.shape))
    shared_dir = l32[None, :]  # embreex reuses a one-row direction for every ray: the raw call's best use
    tfar = np.full(n, np.inf, np.float32)
    embree = legacy.embreex_scene  # raw embreex: the baseline, as before the direct binding

    pool = ThreadPoolExecutor(trace.threads)  # persistent, warm: the best use of the baseline's threads

    def raw_occluded(s, out):
        out[:] = embree.run(origins[s], shared_dir, dists=tfar[s], query="OCCLUDED")

    baselines = raw_threaded(pool, trace, n, raw_occluded, np.int32)

    def offset_only(s) -> None:  # the origins dropped, as the truth drops them once traced
        offset_ray_origin(points[s], normals[s], l32, scale=trace.offset_scale)

    methods = {
        "truth (directional_visibility)": lambda: directional_visibility(trace, points, normals, to_light),
        "truth, embreex binding": lambda: directional_visibility(legacy, points, normals, to_light),
        "raw run (1 call, 1 thread)": lambda: embree.run(origins, shared_dir, dists=tfar, query="OCCLUDED"),
        "occluded (prepared rays)": lambda: trace.occluded(origins, dirs, np.inf),
        "offset only (the truth's chunks, no Embree)": lambda: trace.map_chunks(offset_only, n),
        **baselines,
    }
    results, times, cpu = time_side_by_side(methods, args.repeats)

    truth_lit = results["truth (directional_visibility)"] == 1.0
    raw_lit = results["raw run (1 call, 1 thread)"] != 0
    same = np.array_equal(truth_lit, raw_lit) and np.array_equal(results["truth, embreex binding"] == 1.0, raw_lit)
    same = same and np.array_equal(~results["occluded (prepared rays)"], raw_lit)
    same = same and all(np.array_equal(results[name] != 0, raw_lit) for name in baselines)
    same = same and bool(np.all(np.isinf(tfar)))  # embreex left the shared tfar alone

    print(f"scene {scene.name} {args.resolution[0]}x{args.resolution[1]}, {n} receiver rays to '{light.name}'")
    print(f"os.cpu_count() = {os.cpu_count()}, threads used = {trace.threads}, repeats = {args.repeats} (median)")
    print(f"truth's binding: {_binding(trace)}; baseline: embreex's EmbreeScene.run")
    base = print_throughput_table(times, cpu, n, trace.threads)
    for name in ("truth (directional_visibility)", "truth, embreex binding"):
        print(f"ratio {name} / raw run threaded on {trace.threads} threads = {base / statistics.median(times[name]):.2f} (goal >= 1.0)")
    for name in ("truth (directional_visibility)", "truth, embreex binding"):
        print(f"{name}: ", end="")
        print_cpu_bound(times, cpu, name)
    print(f"visibility identical in every method (truth == raw run): {'yes' if same else 'NO'} "
          f"({int(raw_lit.sum())} lit, {int((~raw_lit).sum())} shadowed)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
