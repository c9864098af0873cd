"""Penumbra width against blocker height: truth, PCSS and fixed-kernel PCF, beside the similar-triangles estimate.

On ``spheres-under-area-light`` (three spheres at heights 0.6, 1.2, 1.8
under a disk light of radius 1 at height 8) the 10%-90% width of each
sphere's soft shadow is measured (:func:`hybrid.compare.penumbra.penumbra_width`)
for the ray-traced truth, ``pcss`` and ``pcf_soft``, and printed with the
similar-triangles width 2 R h / (H - h) and their ratio: a width that follows
the estimate keeps one ratio at every height.
"""

import argparse
import sys
from dataclasses import replace

from hybrid import names
from hybrid.compare.penumbra import penumbra_width, shadow_centre, similar_triangles_width
from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene.builtin import AREA_LIGHT_HEIGHT, AREA_LIGHT_RADIUS, BLOCKER_HEIGHTS, builtin_scene
from hybrid.scene.source import parse_resolution
from hybrid.truth.ambient_occlusion import TruthSampling

PRODUCERS = ("truth", "pcss", "pcf_soft")


def widths(resolution, tolerance=0.01):
    """{producer: [width per sphere]}, the predictions, and the sphere heights."""
    scene = replace(builtin_scene("spheres-under-area-light").with_resolution(*resolution), techniques=("pcss", "pcf_soft"))
    settings = Settings(ao_truth=TruthSampling(tolerance=tolerance, max_samples=2048))
    analysis = analyze(scene, select_techniques(scene, {"pcss": {"size": 2048}, "pcf_soft": {"size": 2048}}), settings=settings, repeats=0)
    layers = analysis.layers
    mask = (layers[names.COVERAGE] > 0.5) & (abs(layers[names.POSITION][..., 1]) < 1e-3)
    light = scene.lights[0]
    out = {producer: [] for producer in PRODUCERS}
    for mesh, height in zip(scene.meshes[1:], BLOCKER_HEIGHTS):
        centre = shadow_centre(light.position, mesh.vertices.mean(axis=0))
        for producer in PRODUCERS:
            out[producer].append(penumbra_width(layers[names.resource(producer, "visibility", light.name)], layers[names.POSITION], mask, centre))
    predicted = [similar_triangles_width(AREA_LIGHT_RADIUS, AREA_LIGHT_HEIGHT, h) for h in BLOCKER_HEIGHTS]
    return out, predicted


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(640, 480))
    args = parser.parse_args()
    measured, predicted = widths(args.resolution)
    print(f"spheres-under-area-light {args.resolution[0]}x{args.resolution[1]}: 10-90% penumbra width (world units)")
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
