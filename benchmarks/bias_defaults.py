"""How the shadow-map bias defaults were chosen: a grid of biases per light type, misclassification against truth.

Prints, per built-in scene, the misclassified and bias-error fractions of the
uniform shadow map over a grid of (constant_bias, slope_bias, normal_offset),
best first, so the defaults in ``hybrid.techniques.shadow_maps.family.DEFAULT_BIAS`` can be
checked or re-derived: ``python benchmarks/bias_defaults.py``.
"""

import argparse
import itertools
from dataclasses import replace

from hybrid.pipeline.analysis import analyze, select_techniques
from hybrid.scene.builtin import builtin_scene
from hybrid.techniques.shadow_maps.family import DEFAULT_BIAS

GRID = {"constant_bias": (0.0, 0.5, 1.0), "slope_bias": (0.0, 1.0, 2.0), "normal_offset": (0.0, 0.5, 1.0)}


def sweep(name, size, resolution):
    scene = replace(builtin_scene(name).with_resolution(*resolution), techniques=("shadow_map",))
    light = scene.lights[0]
    rows = []
    for values in itertools.product(*GRID.values()):
        options = {"size": size, **dict(zip(GRID, values))}
        analysis = analyze(scene, select_techniques(scene, {"shadow_map": options}), repeats=0)
        m = analysis.document["results"][f"shadow_map:{light.name}"]["metrics"]
        rows.append((m["misclassified"], m["bias_error"], values))
    return light.kind, sorted(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1024, help="map size")
    parser.add_argument("--scenes", nargs="+", default=["pillars", "spot-room", "long-field"])
    args = parser.parse_args()
    for name in args.scenes:
        kind, rows = sweep(name, args.size, (320, 240))
        default = tuple(DEFAULT_BIAS[kind][key] for key in GRID)
        print(f"{name} ({kind} light; default {default})")
        for misclassified, bias_error, values in rows[:5] + [r for r in rows if r[2] == default]:
            marker = "  <- default" if values == default else ""
            print(f"  misclassified {misclassified:.4f}  bias error {bias_error:.4f}  {values}{marker}")


if __name__ == "__main__":
    main()
