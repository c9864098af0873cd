"""The table both truth-throughput benchmarks print: each method's median time, rays/s and ratio to a baseline."""

import statistics


def print_throughput_table(times, rays, baseline):
    """``times``: {method: [ms, ...]} in print order; ratios are against ``times[baseline]``'s median."""
    base = statistics.median(times[baseline])
    width = max(len(name) for name in times) + 2
    print(f"{'method':<{width}}{'rays':>10}{'median ms':>11}{'Mrays/s':>9}{'ratio':>7}")
    for name, samples in times.items():
        ms = statistics.median(samples)
        print(f"{name:<{width}}{rays:>10}{ms:>11.1f}{rays / ms / 1e3:>9.2f}{base / ms:>7.2f}")
