"""Wall time and peak memory of the test suite, run as ``make test`` runs it, with one process or several workers side by side.

For each ``--jobs`` value (0: one process, no pytest-xdist; N: ``-n N
--dist loadfile``, as the Makefile's ``JOBS``) the suite runs in
``--checkout`` (a clean clone, so nothing cached there beforehand but
numba's kernels, which the set-up compiles) and this script samples, every
``--every`` seconds, the resident memory of pytest and all its descendants
(workers, the fork server, subprocesses of the CLI tests), summed: an upper
bound of the peak, since pages the workers share count once per process.
It prints each run's wall time, peak, and pytest's last line, and the ratio
of the first run's wall time to each other's; it exits 1 if a run failed.

    .venv/bin/python benchmarks/suite_cost.py --checkout /tmp/clone --jobs 0 2
    .venv/bin/python benchmarks/suite_cost.py --jobs 2 -- tests/test_graph.py   # a part of it
"""

import argparse
import subprocess
import sys
import time
from pathlib import Path

import psutil


def run(checkout, jobs, every, selection):
    """(wall seconds, peak summed RSS in bytes, pytest's last line, its exit status) of one run of the suite."""
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *(["-n", str(jobs), "--dist", "loadfile"] if jobs else []), *selection]
    started = time.perf_counter()
    process = subprocess.Popen(command, cwd=checkout, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    root, peak = psutil.Process(process.pid), 0
    while process.poll() is None:
        peak = max(peak, _tree_rss(root))
        time.sleep(every)
    wall = time.perf_counter() - started
    output = process.stdout.read().strip().splitlines()
    return wall, peak, output[-1] if output else "no output", process.returncode


def _tree_rss(root):
    """Resident bytes of ``root`` and every descendant alive now (one that ends while being read counts 0)."""
    total = 0
    for process in [root, *root.children(recursive=True)]:
        try:
            total += process.memory_info().rss
        except psutil.Error:
            pass
    return total


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkout", type=Path, default=Path(__file__).resolve().parents[1], help="the checkout whose suite runs (default: this one)")
    parser.add_argument("--jobs", type=int, nargs="+", default=[0, 2], help="worker counts, one run each in order (0: one process)")
    parser.add_argument("--every", type=float, default=0.5, help="seconds between memory samples")
    parser.add_argument("selection", nargs="*", help="pytest's own selection (files, -k ...; after --): default the whole suite")
    args = parser.parse_args()
    first, failed = None, False
    for jobs in args.jobs:
        wall, peak, last, status = run(args.checkout, jobs, args.every, args.selection)
        failed |= status != 0
        first = first or wall
        label = f"{jobs} workers" if jobs else "one process"
        print(f"{label:>12}: wall {wall:8.1f} s  peak RSS (summed over processes) {peak / 2**30:6.2f} GiB  ratio {first / wall:5.2f}  | {last}")
    sys.exit(1 if failed else 0)  # a suite that failed measured nothing


if __name__ == "__main__":
    main()
