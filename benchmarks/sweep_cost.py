"""What one sweep configuration costs, pass by pass: the technique's timed renders against the analysis around them.

A sweep analyses every configuration on one warm worker (the same frame,
GL context and reuse cache, as ``hybrid sweep`` does), so the truth and the
G-buffer are computed once and each configuration pays for its technique's
passes (one warm-up and ``--repeats`` timed runs each) and for the analysis
attached to its results. This script runs ``--configurations`` of
``shadow_map.size`` on ``pillars`` that way, after one configuration that
fills the cache, and prints per configuration the median wall time of each
pass (grouped: the technique's timed passes, the sampling-error d pass, the
other analysis, the reused passes), and the analysis's share of the total.

``--before DIR`` runs the same measurement in a child process on another
checkout (e.g. ``git worktree add /tmp/before ae0cae8``, before d and the
truth preview were made scene-only), interleaved with this tree's, so the
two are measured side by side; the last line is their ratio.
"""

import argparse
import json
import statistics
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

GROUPS = ("technique (warm-up + timed repeats)", "d (sampling error)", "other analysis", "reused (cached)")


def measure(resolution, sizes, repeats):
    """Per-group wall ms of each configuration, after a first one that fills the reuse cache."""
    from hybrid.pipeline.analysis import Settings, analyze, select_techniques
    from hybrid.core.graph import Accounting
    from hybrid.pipeline.frame import Frame
    from hybrid.scene.builtin import builtin_scene
    from dataclasses import replace

    scene = builtin_scene("pillars")
    scene = replace(scene.with_resolution(*resolution), techniques=("shadow_map",))
    settings = Settings()
    frame, reuse = Frame(scene, seed=settings.seed), {}
    rows = []
    for size in (sizes[0], *sizes):
        marks = []
        techniques = select_techniques(scene, {"shadow_map": {"size": size}})
        start = time.perf_counter()
        analyze(scene, techniques, settings=settings, repeats=repeats, frame=frame, reuse=reuse,
                on_step=lambda i, n, p: marks.append((time.perf_counter(), p)))
        end = time.perf_counter()
        groups = defaultdict(float)
        for (t0, pass_), (t1, _) in zip(marks, marks[1:] + [(end, None)]):
            if pass_.name in reuse and pass_.accounting.reusable:
                group = GROUPS[3]
            elif pass_.accounting in (Accounting.RENDER, Accounting.SETUP):
                group = GROUPS[0]
            elif pass_.name.endswith(".sampling_error"):
                group = GROUPS[1]
            else:
                group = GROUPS[2]
            groups[group] += (t1 - t0) * 1e3
        rows.append({"size": size, "total": (end - start) * 1e3, **groups})
    return rows[1:]


def child(argv):
    """``--child RES SIZES REPEATS``: measure in this process and print the rows as JSON."""
    resolution = tuple(int(v) for v in argv[0].split("x"))
    sizes = [int(v) for v in argv[1].split(",")]
    print(json.dumps(measure(resolution, sizes, int(argv[2]))))


def run_in(tree, resolution, sizes, repeats):
    code = f"import sys; sys.path[:0] = [{str(tree)!r}, {str(Path(__file__).parent)!r}]; import sweep_cost; sweep_cost.child(sys.argv[1:])"
    done = subprocess.run([sys.executable, "-c", code, f"{resolution[0]}x{resolution[1]}", ",".join(map(str, sizes)), str(repeats)],
                          capture_output=True, text=True, check=True, cwd=tree)
    return json.loads(done.stdout.strip().splitlines()[-1])


def summarise(rows):
    return {key: statistics.median(row.get(key, 0.0) for row in rows) for key in ("total", *GROUPS)}


def main(argv=None):
    from hybrid.scene.source import parse_resolution

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(640, 480), help="WxH (default 640x480, pillars' own)")
    parser.add_argument("--sizes", type=int, nargs="+", default=[256, 512, 1024, 2048], help="shadow_map.size of each configuration")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs of each render pass, as hybrid sweep's default (3)")
    parser.add_argument("--rounds", type=int, default=3, help="times the whole sweep is run (in turn with --before's); medians over all")
    parser.add_argument("--before", type=Path, help="another checkout to measure side by side")
    args = parser.parse_args(argv)
    here = Path(__file__).resolve().parent.parent
    trees = {"this tree": here, **({f"before ({args.before})": args.before.resolve()} if args.before else {})}
    rows = {label: [] for label in trees}
    for _ in range(args.rounds):
        for label, tree in trees.items():
            rows[label] += run_in(tree, args.resolution, args.sizes, args.repeats)
    print(f"pillars {args.resolution[0]}x{args.resolution[1]}, shadow_map.size in {args.sizes}, repeats {args.repeats}, "
          f"{args.rounds} rounds: median ms per configuration (the cache already warm)")
    width = max(len(g) for g in GROUPS) + 2
    summaries = {label: summarise(r) for label, r in rows.items()}
    print(f"{'':<{width}}" + "".join(f"{label:>24}" for label in trees))
    for key in ("total", *GROUPS):
        print(f"{key:<{width}}" + "".join(f"{summaries[label][key]:>24.1f}" for label in trees))
    for label, s in summaries.items():
        analysis = s[GROUPS[1]] + s[GROUPS[2]]
        print(f"{label}: analysis {analysis:.0f} ms of {s['total']:.0f} ms per configuration ({analysis / s['total']:.0%}), d {s[GROUPS[1]] / s['total']:.0%}")
    if args.before:
        before = summaries[next(label for label in trees if label != "this tree")]
        print(f"time per configuration, before / this tree = {before['total'] / summaries['this tree']['total']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
