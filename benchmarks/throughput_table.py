"""What both truth-throughput benchmarks share: side-by-side timing and the table they print.

The baseline of every ratio is ``RAW_THREADED``: Embree alone on the same
prepared rays, in chunks on a persistent, warm thread pool of the same
thread count as the truth: the best use of the same cores.
"""

import statistics
import time

RAW_THREADED = "raw run, threaded (baseline)"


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


def print_throughput_table(wall, cpu, rays, threads, baseline=RAW_THREADED):
    """One row per method: median wall and CPU ms, Mrays/s in all and per thread, ratio to ``baseline``."""
    base = statistics.median(wall[baseline])
    width = max(len(name) for name in wall) + 2
    print(f"{'method':<{width}}{'rays':>10}{'wall ms':>9}{'CPU ms':>9}{'Mrays/s':>9}{'/thread':>9}{'ratio':>7}")
    for name in wall:
        ms, cpu_ms = statistics.median(wall[name]), statistics.median(cpu[name])
        rate = rays / ms / 1e3
        print(f"{name:<{width}}{rays:>10}{ms:>9.1f}{cpu_ms:>9.1f}{rate:>9.2f}{rate / threads:>9.2f}{base / ms:>7.2f}")
    return base
