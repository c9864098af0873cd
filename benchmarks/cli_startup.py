"""Wall time of whole ``hybrid`` commands in fresh processes, beside the interpreter alone and the heavy imports.

Each command runs as a fresh process (the way a user meets it), ``--repeats``
times after one untimed run (the page cache and numba's cache warm); the
median wall time is printed beside two baselines measured in the same run:
``python -c pass`` (the floor no CLI beats) and a process importing what
``--help`` used to import before the command modules became lazy (moderngl,
embreex, SciPy, trimesh). The commands:

- ``hybrid --help`` and ``hybrid scenes`` (goal: ``--help`` under 0.3 s);
- ``hybrid analyze pillars --resolution 160x120`` with numba's cache warm
  (goal: under 1.5 s), and its fixed part: the same analysis of the truths
  alone (``-t truth``) and ``--repeats 0``;
- the first analyze after a fresh install, in an empty numba cache
  (``NUMBA_CACHE_DIR``, a new folder each time): as it runs after ``make``,
  whose set-up runs ``python -m reference.warm_up`` (its own time printed
  too; goal: the analyze under 5 s), and with no warm-up at all, what a
  wheel installed without it meets first (``--cold-repeats``, default 1:
  it takes tens of seconds);
- a one-configuration sweep, ``hybrid sweep pillars --param
  shadow_map.size=1024 --resolution 160x120``, into a new folder each time
  (a folder holding the record would skip it), beside the same
  configuration's ``hybrid analyze -t shadow_map``: the difference is the
  sweep's fixed cost (goal: under 1.5 s).

``--before DIR`` runs every command of another checkout as well (e.g. ``git
worktree add /tmp/before 3b502e3``, the commit before issue 31's part 3),
interleaved with this one's, repeat by repeat, so both see the same load.
"""

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HEAVY = "import moderngl, embreex, trimesh, scipy.ndimage, scipy.sparse, scipy.stats"
CLI = "import sys; sys.path[:0] = {path!r}; sys.argv = ['hybrid', *{argv!r}]; from hybrid.cli import main; main()"
WARM_UP = "import sys; sys.path[:0] = {path!r}; from reference.warm_up import main; sys.argv = ['warm_up', '-q']; main()"
ANALYZE = ["analyze", "pillars", "--resolution", "160x120", "-q"]
SWEEP = ["sweep", "pillars", "--param", "shadow_map.size=1024", "--resolution", "160x120", "-q"]


def _seconds(code, env=None):
    """(wall, CPU) seconds of one fresh ``python -c code``; CPU: user + system of the process and its children (the threads' sum)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**os.environ, **(env or {})})
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0,):
        raise SystemExit(f"failed ({done.returncode}): {code}\n{done.stderr[-2000:]}")
    return elapsed, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _plus(a, b):
    return a[0] + b[0], a[1] + b[1]


class Command:
    """One row: how to run it once (``run(tree, scratch) -> seconds``), for this checkout and, with --before, another."""

    def __init__(self, label, run, repeats, warm=True):
        self.label, self.run, self.repeats, self.warm = label, run, repeats, warm


def cli(argv, *, out=None, env=None):
    """A ``hybrid`` command line as a Command's run; ``out``: a new --out folder under the scratch folder each time."""

    def run(tree, scratch):
        args = list(argv) + (["--out", str(Path(tempfile.mkdtemp(dir=scratch)) / out)] if out else [])
        return _seconds(CLI.format(path=tree, argv=args), env)

    return run


def fresh_cache(argv, *, warm_up, timings):
    """``argv`` in an empty numba cache, after ``python -m reference.warm_up`` into it if ``warm_up`` (whose time goes to ``timings``)."""

    def run(tree, scratch):
        env = {"NUMBA_CACHE_DIR": tempfile.mkdtemp(dir=scratch, prefix="numba-")}
        if warm_up and (Path(tree[0] if tree else ".") / "reference" / "warm_up.py").is_file():  # a checkout from before it has none
            timings.setdefault(tuple(tree), []).append(_seconds(WARM_UP.format(path=tree), env))
        out = str(Path(tempfile.mkdtemp(dir=scratch)) / "report")
        return _seconds(CLI.format(path=tree, argv=[*argv, "--out", out]), env)

    return run


def _median(pairs):
    """(median wall, median CPU) of (wall, CPU) pairs."""
    return statistics.median(p[0] for p in pairs), statistics.median(p[1] for p in pairs)


def measure(commands, trees, scratch):
    """{(label, tree): (median wall, median CPU) seconds}: each command's repeats, the trees interleaved, after one untimed run of each."""
    medians = {}
    for command in commands:
        times = {tree: [] for tree in trees}
        for i in range(command.repeats + (1 if command.warm else 0)):
            for tree in trees:
                seconds = command.run(list(tree), scratch)
                if i or not command.warm:
                    times[tree].append(seconds)
        for tree in trees:
            medians[command.label, tree] = _median(times[tree])
    return medians


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of each command (after one untimed run)")
    parser.add_argument("--cold-repeats", type=int, default=1, help="timed runs of the first analyze in an empty cache without a warm-up (0: skip)")
    parser.add_argument("--before", help="a checkout of an earlier commit whose commands to time as well")
    parser.add_argument("--only", nargs="*", help="time only the rows whose label contains one of these words")
    args = parser.parse_args()
    trees = [()] + ([(str(Path(args.before).resolve()),)] if args.before else [])
    scratch = tempfile.mkdtemp(prefix="hybrid-startup-")
    warm_ups = {}
    commands = [
        Command("hybrid --help", lambda tree, _: _seconds(CLI.format(path=tree, argv=["--help"])), args.repeats),
        Command("hybrid scenes", lambda tree, _: _seconds(CLI.format(path=tree, argv=["scenes"])), args.repeats),
        Command("hybrid analyze pillars --resolution 160x120 (numba's cache warm)", cli(ANALYZE, out="report"), args.repeats),
        Command("  the same, --repeats 0 -t truth (the truths alone)", cli([*ANALYZE, "-t", "truth", "--repeats", "0"], out="report"), args.repeats),
        Command("hybrid analyze ... after a fresh install (empty numba cache, after the set-up's warm-up)",
                fresh_cache(ANALYZE, warm_up=True, timings=warm_ups), max(1, args.repeats // 2), warm=False),  # fmt: skip
        Command("hybrid sweep pillars --param shadow_map.size=1024 --resolution 160x120 (a new folder)", cli(SWEEP, out="sweep"), args.repeats),
        Command("  its configuration alone: analyze -t shadow_map --set shadow_map.size=1024",
                cli([*ANALYZE, "-t", "shadow_map", "--set", "shadow_map.size=1024"], out="report"), args.repeats),  # fmt: skip
    ]
    if args.cold_repeats:
        commands.append(Command("hybrid analyze ... first run in an empty numba cache, no warm-up", fresh_cache(ANALYZE, warm_up=False, timings={}),
                                args.cold_repeats, warm=False))  # fmt: skip
    if args.only:
        commands = [c for c in commands if any(word in c.label for word in args.only)]
    try:
        floor = _median([_seconds("pass") for _ in range(args.repeats + 1)])
        heavy = _median([_seconds(HEAVY) for _ in range(args.repeats + 1)])
        medians = measure(commands, trees, scratch)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(f"median wall and CPU (user + system, every thread) of fresh processes ({args.repeats} repeats after one untimed run; "
          f"fresh installs {max(1, args.repeats // 2)}, cold {args.cold_repeats}), {sys.executable}, load average {os.getloadavg()[0]:.1f}")  # fmt: skip
    print(f"  {'wall':>9}     {'CPU':>9}")
    print(f"  {floor[0] * 1e3:9.1f} ms  {floor[1] * 1e3:9.1f} ms  python -c pass")
    print(f"  {heavy[0] * 1e3:9.1f} ms  {heavy[1] * 1e3:9.1f} ms  python -c '{HEAVY}'")
    for command in commands:
        for tree in trees:
            wall, cpu = medians[command.label, tree]
            where = f"  [{tree[0]}]" if tree else ""
            print(f"  {wall * 1e3:9.1f} ms  {cpu * 1e3:9.1f} ms  {wall / floor[0]:6.1f}x pass  {wall / heavy[0]:6.2f}x heavy  {command.label}{where}")
    for tree, times in warm_ups.items():
        wall, cpu = _median(times)
        where = f"  [{tree[0]}]" if tree else ""
        print(f"  {wall * 1e3:9.1f} ms  {cpu * 1e3:9.1f} ms  python -m reference.warm_up into an empty cache (the set-up's step){where}")
    goals = {"hybrid --help": 0.3, "hybrid analyze pillars --resolution 160x120 (numba's cache warm)": 1.5}
    for label, goal in goals.items():
        if (label, ()) in medians:
            seconds = medians[label, ()][0]
            print(f"{label}: {seconds * 1e3:.0f} ms ({'under' if seconds < goal else 'OVER'} the {goal * 1e3:.0f} ms goal)")
    fresh = next((medians[c.label, ()][0] for c in commands if "fresh install" in c.label), None)
    if fresh is not None:
        print(f"first analyze after a fresh install: {fresh * 1e3:.0f} ms ({'under' if fresh < 5 else 'OVER'} the 5000 ms goal)")
    sweep = next((c.label for c in commands if c.label.startswith("hybrid sweep")), None)
    alone = next((c.label for c in commands if "its configuration alone" in c.label), None)
    if sweep and alone:
        for tree in trees:
            fixed = medians[sweep, tree][0] - medians[alone, tree][0]
            where = f" [{tree[0]}]" if tree else ""
            print(f"the sweep's fixed cost (sweep - its configuration's analyze){where}: {fixed * 1e3:.0f} ms ({'under' if fixed < 1.5 else 'OVER'} the 1500 ms goal)")


if __name__ == "__main__":
    main()
