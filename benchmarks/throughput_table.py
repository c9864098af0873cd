"""What both truth-throughput benchmarks share: side-by-side timing and the table they print.

The baseline of every ratio is Embree alone on the same prepared rays, in
chunks on a persistent, warm thread pool of the same thread count as the
truth (:func:`raw_threaded`): timed in three ways, a few large chunks per
thread and chunks of the truth's size, each handed to the pool one by one,
and the truth's chunks drawn from one queue by a task per thread
(``TraceScene.map``, the truth's own dispatch); the fastest is the
baseline: the best use of the same cores.
"""

import math
import statistics
import time

import numpy as np

RAW_THREADED = "raw run, threaded"
#: The hard-shadow truth's chunk, at most: rays per work item.
RAYS_PER_CHUNK = 65536


def raw_threaded(pool, scene, n, run, dtype, chunk=RAYS_PER_CHUNK):
    """The baseline's methods by name: ``run(s, out)`` (Embree on the rays of slice ``s``, its results written into ``out``) over ``range(n)``, on ``pool`` in a few large chunks and in the truth's ``chunk``, and by ``scene.map`` in the truth's ``chunk``.

    Each method writes into an output of its own, allocated once and
    returned: the chunks' results land in place, on the workers, with
    nothing gathered or allocated afterwards (as the truth writes its own).
    """

    def chunked(size, dispatch):
        slices = [slice(i, min(i + size, n)) for i in range(0, n, size)]
        out = np.empty(n, dtype)

        def method():
            list(dispatch(lambda s: run(s, out[s]), slices))
            return out

        return method

    threads = scene.threads
    few = math.ceil(n / (4 * threads))
    return {
        f"{RAW_THREADED}, {4 * threads} chunks": chunked(few, pool.map),
        f"{RAW_THREADED}, {chunk}-ray chunks": chunked(chunk, pool.map),
        f"{RAW_THREADED}, {chunk}-ray chunks, a task a thread": chunked(chunk, scene.map),
    }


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


def _baseline(wall) -> str:
    """The name of the fastest raw threaded method: the baseline."""
    return min((name for name in wall if name.startswith(RAW_THREADED)), key=lambda name: statistics.median(wall[name]))


def print_throughput_table(wall, cpu, rays, threads):
    """One row per method: median wall and CPU ms, Mrays/s in all and per thread, ratio to the faster raw threaded run (returned)."""
    base = statistics.median(wall[_baseline(wall)])
    width = max(len(name) for name in wall) + 2
    print(f"{'method':<{width}}{'rays':>10}{'wall ms':>9}{'CPU ms':>9}{'Mrays/s':>9}{'/thread':>9}{'ratio':>7}")
    for name in wall:
        ms, cpu_ms = statistics.median(wall[name]), statistics.median(cpu[name])
        rate = rays / ms / 1e3
        print(f"{name:<{width}}{rays:>10}{ms:>9.1f}{cpu_ms:>9.1f}{rate:>9.2f}{rate / threads:>9.2f}{base / ms:>7.2f}")
    return base


def print_cpu_bound(wall, cpu, truth):
    """The truth's own work in CPU time (its CPU ms less the baseline's, Embree alone through embreex: less than none where the truth traces faster than that), and the ratio that CPU time allows: the baseline's CPU ms over the truth's, what the wall ratio would be if no thread of either ever idled (returned).

    Work the truth must do and the baseline is handed (offset origins, ray
    directions, the AO sums) bounds the wall ratio this way, whatever the
    dispatch.
    """
    embree, total = statistics.median(cpu[_baseline(wall)]), statistics.median(cpu[truth])
    bound = embree / total
    more = "more" if total >= embree else "less"
    print(f"CPU time: truth {total:.1f} ms, Embree alone (the baseline) {embree:.1f} ms: the truth takes {abs(total - embree):.1f} ms {more} "
          f"({abs(total - embree) / embree:.0%} of the baseline's), which allows a ratio of {bound:.2f} with no thread idle")
    return bound
