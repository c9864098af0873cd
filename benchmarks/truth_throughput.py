"""Throughput of the hard-shadow truth against raw Embree, on the same ~1M shadow rays.

The rays are those of the truth pass ``truth:sun`` of the built-in scene
``pillars``: one per G-buffer receiver pixel, from its offset point toward
the sun, unbounded. Four ways of tracing them are timed side by side,
interleaved (so machine noise hits all of them), after one warm-up each:

- ``truth``: ``reference.directional_visibility(scene, points, normals,
  to_light)``, the full truth path: input validation, then, chunk by chunk
  on the scene's thread pool, the Waechter & Binder origin offset and the
  Embree query;
- ``raw run``: one ``EmbreeScene.run(o, d, tfar, query='OCCLUDED')`` call on
  the same offset origins, directions and ``tfar`` prepared up front as
  float32 arrays: Embree alone, on one thread. This is the baseline;
- ``occluded``: ``TraceScene.occluded`` on the prepared rays: threaded, with
  its ray validation but without the offset;
- ``raw run, threaded``: the prepared rays split into chunks, each one
  ``EmbreeScene.run`` call, on a pool of the same thread count: what Embree
  alone does with every core busy (the ceiling of the threaded paths).

Reading the ratio column (throughput / that of ``raw run``): ``truth`` should
reach >= 0.9 with all cores busy. Above 1 means threading won more than the
Python-side work costs; the gap between ``truth`` and ``raw run, threaded``
is what validation, conversion and the offset cost. The visibilities of
``truth`` and ``raw run`` must be identical, or the script exits non-zero.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from hybrid.scene.builtin import DEFAULT_SCENE, builtin_scene
from hybrid.pipeline.frame import Frame
from hybrid.raster.gbuffer import COVERAGE, NORMAL, POSITION, GBufferPass
from hybrid.pipeline.graph import run_pass
from hybrid.scene.source import parse_resolution
from hybrid.truth.receivers import receivers
from reference import TraceScene, directional_visibility, offset_ray_origin

from throughput_table import print_throughput_table  # benchmarks/, beside this script




def timed(fn, times_ms):
    start = time.perf_counter()
    result = fn()
    times_ms.append((time.perf_counter() - start) * 1e3)
    return result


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
    gbuf = run_pass(GBufferPass(), frame, {})
    mask = receivers(light, gbuf[POSITION], gbuf[COVERAGE], gbuf[NORMAL])
    points, normals = gbuf[POSITION][mask], gbuf[NORMAL][mask]
    to_light = -light.direction
    n = len(points)

    # The rays exactly as directional_visibility builds them, prepared once.
    l32 = (to_light / np.linalg.norm(to_light)).astype(np.float32)
    origins = offset_ray_origin(points, normals, l32)
    dirs = np.ascontiguousarray(np.broadcast_to(l32, origins.shape))
    tfar = np.full(n, np.inf, np.float32)
    embree = trace._scene

    def raw_threaded():
        bounds = np.linspace(0, n, 4 * trace.threads + 1).astype(int)
        slices = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
        with ThreadPoolExecutor(trace.threads) as pool:
            parts = pool.map(lambda s: embree.run(origins[s], dirs[s], dists=tfar[s], query="OCCLUDED"), slices)
            return np.concatenate(list(parts))

    methods = {
        "truth (directional_visibility)": lambda: directional_visibility(trace, points, normals, to_light),
        "raw run (1 call, 1 thread)": lambda: embree.run(origins, dirs, dists=tfar, query="OCCLUDED"),
        "occluded (prepared rays)": lambda: trace.occluded(origins, dirs, np.inf),
        "raw run, threaded": raw_threaded,
    }
    times = {name: [] for name in methods}
    results = {name: fn() for name, fn in methods.items()}  # warm-up
    for _ in range(args.repeats):
        for name, fn in methods.items():
            timed(fn, times[name])

    truth_lit = results["truth (directional_visibility)"] == 1.0
    raw_lit = results["raw run (1 call, 1 thread)"] != 0
    same = np.array_equal(truth_lit, raw_lit)
    same = same and np.array_equal(~results["occluded (prepared rays)"], raw_lit)
    same = same and np.array_equal(results["raw run, threaded"] != 0, raw_lit)
    same = same and bool(np.all(np.isinf(tfar)))  # embreex left the shared tfar alone

    print(f"scene {scene.name} {args.resolution[0]}x{args.resolution[1]}, {n} receiver rays to '{light.name}'")
    print(f"os.cpu_count() = {os.cpu_count()}, threads used = {trace.threads}, repeats = {args.repeats} (median)")
    print_throughput_table({name: times[name] for name in methods}, n, "raw run (1 call, 1 thread)")
    truth_ms = statistics.median(times["truth (directional_visibility)"])
    print(f"truth / raw run threaded = {statistics.median(times['raw run, threaded']) / truth_ms:.2f}")
    print(f"visibility identical in all four (truth == raw run): {'yes' if same else 'NO'} "
          f"({int(raw_lit.sum())} lit, {int((~raw_lit).sum())} shadowed)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
