"""What both truth-throughput benchmarks share: side-by-side timing and the table they print.

The baseline of every ratio is Embree alone on the same prepared rays, in
chunks on a persistent, warm thread pool of the same thread count as the
truth (:func:`raw_threaded`): timed in two chunkings, a few large chunks per
thread and chunks of ``RAYS_PER_CHUNK`` rays (the truth's), and the faster
is the baseline: the best use of the same cores.
"""

import math
import statistics
import time

import numpy as np

RAW_THREADED = "raw run, threaded"
#: The truth's chunk: rays per work item.
RAYS_PER_CHUNK = 65536


def raw_threaded(pool, threads, n, run):
    """The baseline's methods by name: ``run(s)`` (Embree on the rays of slice ``s``) over ``range(n)`` on ``pool``, in two chunkings."""

    def chunked(size):
        slices = [slice(i, min(i + size, n)) for i in range(0, n, size)]
        return lambda: np.concatenate(list(pool.map(run, slices)))

    few = math.ceil(n / (4 * threads))
    return {f"{RAW_THREADED}, {4 * threads} chunks": chunked(few), f"{RAW_THREADED}, {RAYS_PER_CHUNK}-ray chunks": chunked(RAYS_PER_CHUNK)}


def time_side_by_side(methods, repeats):
    """Warm each method up, then run them interleaved ``repeats`` times: (first results, wall ms, CPU ms)."""
    results = {name: fn() for name, fn in methods.items()}
    wall = {name: [] for name in methods}
    cpu = {name: [] for name in methods}
    for _ in range(repeats):
        for name, fn in methods.items():
            wall0, cpu0 = time.perf_counter(), time.process_time()
            fn()
            wall[name].append((time.perf_counter() - wall0) * 1e3)
            cpu[name].append((time.process_time() - cpu0) * 1e3)
    return results, wall, cpu


def print_throughput_table(wall, cpu, rays, threads):
    """One row per method: median wall and CPU ms, Mrays/s in all and per thread, ratio to the faster raw threaded run (returned)."""
    base = min(statistics.median(times) for name, times in wall.items() if name.startswith(RAW_THREADED))
    width = max(len(name) for name in wall) + 2
    print(f"{'method':<{width}}{'rays':>10}{'wall ms':>9}{'CPU ms':>9}{'Mrays/s':>9}{'/thread':>9}{'ratio':>7}")
    for name in wall:
        ms, cpu_ms = statistics.median(wall[name]), statistics.median(cpu[name])
        rate = rays / ms / 1e3
        print(f"{name:<{width}}{rays:>10}{ms:>9.1f}{cpu_ms:>9.1f}{rate:>9.2f}{rate / threads:>9.2f}{base / ms:>7.2f}")
    return base
