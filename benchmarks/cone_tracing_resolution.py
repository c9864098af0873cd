"""What a scene approximation's resolution buys: cone-traced error against the grid, beside its setup and memory.

For grids of ``--grids`` cells along the scene's longest side:
``df_shadow`` (sun angle 0: a hard shadow) on sphere-over-plane against the
hard-shadow truth (misclassified share of receivers), and ``df_ao`` and
``voxel_ao`` on corner-room against the cosine AO truth (RMSE with the
truth's noise taken out, over all and over occluded pixels); with the
volume's build time (setup, libigl) and memory. The error falls toward a
floor that is the estimator's own: the field is exact at the cell centres
but trilinear between them, and the cone and sample approximations stay
whatever the grid (see the modules' docstrings).
"""

import argparse
import sys
from dataclasses import replace

from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.source import parse_resolution
from hybrid.truth.ambient_occlusion import TruthSampling


def run(scene_name, resolution, techniques, truth=None):
    scene = replace(builtin_scene(scene_name).with_resolution(*resolution), techniques=tuple(techniques))
    settings = Settings(ao_truth=truth or TruthSampling(tolerance=0.02, max_samples=1024))
    return analyze(scene, select_techniques(scene, techniques), settings=settings, repeats=1).document["results"]


def rows(grids, resolution):
    out = []
    for grid in grids:
        shadow = run("sphere-over-plane", resolution, {"df_shadow": {"grid": grid, "sun_angle": 0.0}})
        ao = run("corner-room", resolution, {"df_ao": {"grid": grid}, "voxel_ao": {"grid": grid}})
        volume = ao[f"volume.r{grid}"]
        out.append(
            {
                "grid": grid,
                "df_shadow misclassified": shadow["df_shadow:sun"]["metrics"]["misclassified"],
                "df_ao rmse": ao["df_ao"]["metrics"]["rmse"],
                "df_ao rmse occl.": ao["df_ao"]["metrics"]["rmse_occluded"],
                "voxel_ao rmse": ao["voxel_ao"]["metrics"]["rmse"],
                "voxel_ao rmse occl.": ao["voxel_ao"]["metrics"]["rmse_occluded"],
                "setup s": volume["time_ms"]["setup"] / 1e3,
                "memory MB": volume["metrics"]["memory_bytes"] / 2**20,
                "df_ao ms": ao["df_ao"]["time_ms"]["wall"],
                "voxel_ao ms": ao["voxel_ao"]["time_ms"]["wall"],
            }
        )
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", type=int, nargs="+", default=[24, 48, 96, 192])
    parser.add_argument("--resolution", type=parse_resolution, default=(320, 240))
    args = parser.parse_args()
    table = rows(args.grids, args.resolution)
    keys = list(table[0])
    print(f"images {args.resolution[0]}x{args.resolution[1]} (corner-room: AO; sphere-over-plane: df_shadow), llvmpipe timings")
    print("  ".join(f"{k:>18}" for k in keys))
    for row in table:
        print("  ".join(f"{row[k]:>18.4f}" if isinstance(row[k], float) else f"{row[k]:>18}" for k in keys))
    return 0


if __name__ == "__main__":
    sys.exit(main())
