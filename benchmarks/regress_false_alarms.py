"""False alarms of ``hybrid regress`` from the truth's noise alone: an unchanged technique, many truth seeds.

SSAO on corner-room (default 64x48) is measured once with a fine truth
(tolerance 0.005, up to 4096 rays, its own seed): those values stand in for
the exact ones and become the bounds (``max`` = the value, the hardest
case: a one-sided test at level alpha then fails a share alpha of runs).
Then the unchanged technique is checked against them with ``--seeds``
different truth seeds at the everyday truth (tolerance 0.03). Printed per
metric: the share of runs that raised an alarm, against the nominal 5%.
``rmse`` tests the whole image; the ``_occluded`` metrics also pick their
pixels with the (noisy) truth, which the intervals do not account for.
"""

import argparse
import sys
import tempfile
from pathlib import Path

from hybrid.pipeline.regress import evaluate, load_baseline, run_checks

CHECK = """[[check]]
scene = "corner-room"
resolution = [{w}, {h}]
technique = "ssao"
truth = {{tolerance = {tolerance}, max_samples = {max_samples}, seed = {seed}}}
[check.metrics]
{metrics}
"""
METRICS = ("rmse", "rmse_occluded", "mae_occluded")


def checks(folder, seed, tolerance, max_samples, bounds, size):
    metrics = "\n".join(f"{m} = {{max = {bounds.get(m, 1.0)!r}}}" for m in METRICS)
    path = Path(folder) / f"baseline-{seed}.toml"
    path.write_text(CHECK.format(w=size[0], h=size[1], tolerance=tolerance, max_samples=max_samples, seed=seed, metrics=metrics))
    runs = run_checks(load_baseline(path), folder)
    return runs, evaluate(runs)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--resolution", default="64x48")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.resolution.split("x"))
    with tempfile.TemporaryDirectory() as folder:
        runs, _ = checks(folder, 10_000, 0.005, 4096, {}, size)
        bounds = {m: float(runs[0].metrics[m]) for m in METRICS}
        alarms = {m: 0 for m in METRICS}
        for seed in range(args.seeds):
            _, outcomes = checks(folder, seed, 0.03, 512, bounds, size)
            for outcome in outcomes:
                alarms[outcome.metric] += not outcome.held
    print(f"SSAO on corner-room {args.resolution}, bounds = values with a fine truth; {args.seeds} truth seeds at tolerance 0.03")
    print("(three metrics in one file: each tested at one-sided 5%/3, Bonferroni)")
    for metric in METRICS:
        print(f"  {metric:<15} bound {bounds[metric]:.5f}: alarms in {alarms[metric]}/{args.seeds} runs = {alarms[metric] / args.seeds:.1%}")
    any_alarm = alarms  # per metric above; the family-wise rate is at most their sum
    print(f"  family-wise: at most {sum(any_alarm.values()) / args.seeds:.1%} of runs (nominal <= 5%)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
