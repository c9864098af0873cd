"""False alarms of ``hybrid regress`` from the truth's noise alone: unchanged techniques, many truth seeds.

Two checks in one baseline file: SSAO on corner-room (AO) and PCSS on
spheres-under-area-light (soft shadows), both at 64x48 by default. They
carry every metric the built-ins' baseline (tests/regression/builtins.toml)
holds against a sampled truth, ``rmse``, ``rmse_occluded`` and
``rmse_penumbra``, and ``mae_occluded`` beside them; its other metric is
``rmse`` against the exact hard-shadow truth, which has no noise to alarm
on. Each check is measured once with a fine truth (tolerance 0.005, up to
4096 rays, its own seed): those values stand in for the exact ones and
become the bounds (``max`` = the value, the hardest case: a one-sided test
at level alpha then fails a share alpha of runs). Then the unchanged
techniques are checked against them with ``--seeds`` different truth seeds
at the everyday truth (tolerance 0.03). Printed per metric: the share of
runs that raised an alarm against its nominal level, 5% over the m tested
metrics (Bonferroni, as ``regress`` corrects), and the share of runs with
any alarm against 5%. The regions (``_occluded``, ``_penumbra``) are the
truth pilot's, whose stream is the same for every seed
(``reference.replicates.pilot_stream``): they are the same pixels in
every run, as the intervals assume. Goal: every rate at most 0.08 over 100
seeds; the exit status checks that every metric of the built-ins' baseline
is measured.
"""

import argparse
import sys
import tempfile
import tomllib
from pathlib import Path

from hybrid.pipeline.regress import ALPHA, evaluate, load_baseline, run_checks

BUILTINS = Path(__file__).resolve().parents[1] / "tests" / "regression" / "builtins.toml"
CHECK = """[[check]]
scene = "{scene}"
resolution = [{w}, {h}]
technique = "{technique}"
truth = {{tolerance = {tolerance}, max_samples = {max_samples}, seed = {seed}}}
[check.metrics]
{metrics}
"""
#: (scene, technique, metrics against its sampled truth)
CHECKS = (
    ("corner-room", "ssao", ("rmse", "rmse_occluded", "mae_occluded")),
    ("spheres-under-area-light", "pcss", ("rmse", "rmse_penumbra")),
)
#: The most alarms a metric may raise in a share of runs: its nominal level and room for the count's noise over 100 seeds.
MOST = 0.08


def baseline(folder, seed, tolerance, max_samples, bounds, size):
    """A baseline file of every check at this truth; ``bounds`` per (check, metric), 1 where not given."""
    text = ""
    for index, (scene, technique, metrics) in enumerate(CHECKS):
        lines = "\n".join(f"{m} = {{max = {bounds.get((index, m), 1.0)!r}}}" for m in metrics)
        text += CHECK.format(scene=scene, technique=technique, w=size[0], h=size[1], tolerance=tolerance, max_samples=max_samples, seed=seed, metrics=lines)
    path = Path(folder) / f"baseline-{seed}.toml"
    path.write_text(text)
    return path


def default_metrics():
    """Every metric the built-ins' baseline holds."""
    checks = tomllib.loads(BUILTINS.read_text())["check"]
    return {metric for check in checks for metric in check["metrics"]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--resolution", default="64x48")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.resolution.split("x"))
    with tempfile.TemporaryDirectory() as folder:
        fine = run_checks(load_baseline(baseline(folder, 10_000, 0.005, 4096, {}, size)), folder)
        bounds = {(index, m): float(run.metrics[m]) for index, (run, (_, _, metrics)) in enumerate(zip(fine, CHECKS)) for m in metrics}
        alarms, any_alarm = dict.fromkeys(bounds, 0), 0
        for seed in range(args.seeds):
            runs = run_checks(load_baseline(baseline(folder, seed, 0.03, 512, bounds, size)), folder)
            failed = {(int(o.check.split(":")[0]), o.metric) for o in evaluate(runs) if not o.held}
            for key in failed:
                alarms[key] += 1
            any_alarm += bool(failed)
    nominal = ALPHA / len(bounds)
    print(f"{args.resolution}, bounds = values with a fine truth; {args.seeds} truth seeds at tolerance 0.03")
    print(f"({len(bounds)} metrics in one file: each tested at one-sided {ALPHA:.0%}/{len(bounds)} = {nominal:.1%}, Bonferroni)")
    worst = 0.0
    for (index, metric), count in alarms.items():
        scene, technique = CHECKS[index][:2]
        rate = count / args.seeds
        worst = max(worst, rate)
        print(f"  {technique + ' on ' + scene:<33} {metric:<14} bound {bounds[index, metric]:.5f}: alarms in {count}/{args.seeds} runs = {rate:.1%} (nominal {nominal:.1%})")
    family = any_alarm / args.seeds
    print(f"  family-wise: an alarm in {any_alarm}/{args.seeds} runs = {family:.1%} (nominal <= {ALPHA:.0%})")
    missing = default_metrics() - {metric for _, metric in bounds}
    print(f"largest rate {max(worst, family):.1%} (goal <= {MOST:.0%}); built-ins' metrics not measured: {', '.join(sorted(missing)) or 'none'}")
    return 1 if missing else 0  # a rate over a few seeds is too noisy to judge: the goal is read off 100


if __name__ == "__main__":
    sys.exit(main())
