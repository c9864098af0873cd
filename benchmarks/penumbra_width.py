"""Penumbra width against blocker height: truth, PCSS and fixed-kernel PCF, beside the similar-triangles estimate.

On ``spheres-under-area-light`` (three spheres at heights 0.6, 1.2, 1.8
under a disk light of radius 1 at height 8) the 10%-90% width of each
sphere's soft shadow is measured (:func:`hybrid.compare.penumbra.penumbra_width`)
for the ray-traced truth, ``pcss`` and ``pcf_soft`` by the analysis's
penumbra passes, and printed with the similar-triangles prediction of the
10-90% width (``disk_ramp_share`` = 0.687 of the full width 2 R h / (H - h))
and their ratio: 1 where the width follows the prediction.
"""

import argparse
import sys
from dataclasses import replace

from hybrid.core import names
from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene.builtin import BLOCKER_HEIGHTS, builtin_scene
from hybrid.scene.source import parse_resolution
from hybrid.truth.ambient_occlusion import TruthSampling

PRODUCERS = ("truth", "pcss", "pcf_soft")


def widths(resolution, tolerance=0.01):
    """{producer: [width per sphere]} and the predicted 10-90% widths, as the analysis's penumbra passes measure them."""
    scene = replace(builtin_scene("spheres-under-area-light").with_resolution(*resolution), techniques=("pcss", "pcf_soft"))
    settings = Settings(ao_truth=TruthSampling(tolerance=tolerance, max_samples=2048))
    analysis = analyze(scene, select_techniques(scene, {"pcss": {"size": 2048}, "pcf_soft": {"size": 2048}}), settings=settings, repeats=0)
    results = analysis.document["results"]
    light = scene.lights[0].name
    metrics = {producer: results[names.result_key(producer, light)]["metrics"] for producer in PRODUCERS}
    return {producer: m["penumbra_width"] for producer, m in metrics.items()}, metrics["truth"]["penumbra_predicted"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(640, 480))
    args = parser.parse_args()
    measured, predicted = widths(args.resolution)
    print(f"spheres-under-area-light {args.resolution[0]}x{args.resolution[1]}: 10-90% penumbra width (world units), predicted = 0.687 x 2 R h / (H - h)")
    print(f"{'height':>7} {'predicted':>10}" + "".join(f"{p:>11} {'ratio':>6}" for p in PRODUCERS))
    for i, height in enumerate(BLOCKER_HEIGHTS):
        row = f"{height:>7.2f} {predicted[i]:>10.3f}"
        for producer in PRODUCERS:
            w = measured[producer][i]
            row += f"{w:>11.3f} {w / predicted[i]:>6.2f}" if w is not None else f"{'-':>11} {'-':>6}"
        print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
