"""Start-up of ``hybrid --help`` and ``hybrid scenes``, against the interpreter alone and the heavy imports.

Each command runs as a fresh process (the way a user meets it), ``--repeats``
times after one warm-up run (the page cache warm); the median wall time is
printed beside two baselines measured in the same run: ``python -c pass``
(the floor no CLI beats) and a process importing what ``--help`` used to
import before the command modules became lazy (moderngl, embreex, SciPy,
trimesh). ``--before DIR`` also times ``--help`` of another checkout (e.g.
``git worktree add /tmp/before 397a067``, the commit before the change).
Goal: ``hybrid --help`` under 0.3 s.
"""

import argparse
import statistics
import subprocess
import sys
import time

HEAVY = "import moderngl, embreex, trimesh, scipy.ndimage, scipy.sparse, scipy.stats"
HELP = "import sys; sys.path[:0] = {1!r}; sys.argv = ['hybrid', '{0}']; from hybrid.cli import main; main()"


def wall(code, repeats):
    """Median wall seconds of a fresh ``python -c code`` after one warm-up run."""
    times = []
    for i in range(repeats + 1):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
        if i:
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--before", help="a checkout of an earlier commit whose --help to time as well")
    args = parser.parse_args()
    floor = wall("pass", args.repeats)
    heavy = wall(HEAVY, args.repeats)
    rows = [("python -c pass", floor), (f"python -c '{HEAVY}'", heavy)]
    rows += [(f"hybrid {command}", wall(HELP.format(command, []), args.repeats)) for command in ("--help", "scenes")]
    if args.before:
        rows.append((f"hybrid --help of {args.before}", wall(HELP.format("--help", [args.before]), args.repeats)))
    print(f"median wall of {args.repeats} fresh processes (after one warm-up), {sys.executable}")
    for label, seconds in rows:
        print(f"  {seconds * 1e3:7.1f} ms  {seconds / floor:5.1f}x python -c pass  {seconds / heavy:5.2f}x heavy imports  {label}")
    help_time = rows[2][1]
    print(f"hybrid --help: {help_time * 1e3:.0f} ms ({'under' if help_time < 0.3 else 'OVER'} the 300 ms goal)")


if __name__ == "__main__":
    main()
