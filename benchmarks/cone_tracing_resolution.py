"""What a scene approximation's resolution buys: cone-traced error against the cell size, beside its setup and memory.

Two tables.

*Dense grids* (``--grids``, cells along the scene's longest side):
``df_shadow`` (sun angle 0: a hard shadow) on sphere-over-plane against the
hard-shadow truth (misclassified share of receivers), and ``df_ao`` and
``voxel_ao`` (its dense pyramid) on corner-room against the cosine AO truth
(RMSE with the truth's noise taken out, over all and over occluded pixels);
with the volume's build time (setup, libigl) and memory.

*Finest cells* (``--across``: the finest cell is the scene box's longest
side over that many) on ``--scenes`` (corner-room and pillars): ``voxel_ao``
on the sparse voxel clipmap (hybrid/techniques/cone_tracing/clipmap.py) and
``df_ao`` on a dense field of the same cell, their occluded-pixel RMSE
(rmse_occluded, the truth's noise out), the clipmap's memory as built,
stored against dense cells at its finest level, and a dense pyramid's bytes
at that cell; gtao's rmse_occluded on the same pixels beside them. And the
split of voxel_ao's error (unblurred, so each pixel's cones are its own; on
the occluded pixels; hybrid/truth/cone_truth.py): *representation*, the
voxel result against the exact truth of the cones its lifted march traces
(apex a finest cell up the normal, each sample a footprint higher, from a
cell out: what the voxels and the front-to-back accumulation add);
*lift*, those lifted cones' truth against the tracer's own cones' truth;
*cones*, the cones' truth against the AO truth (the estimator's floor: the
cone count and aperture), the AO truth's noise taken out.
"""

import argparse
import math
import sys
from dataclasses import replace

import numpy as np

from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.source import parse_resolution
from hybrid.truth.ambient_occlusion import TruthSampling

OCCLUDED = 0.95  # the truth AO below which a pixel is occluded (as the metrics' rmse_occluded)


def run(scene_name, resolution, techniques, truth=None, whole=False):
    scene = replace(builtin_scene(scene_name).with_resolution(*resolution), techniques=tuple(techniques))
    settings = Settings(ao_truth=truth or TruthSampling(tolerance=0.02, max_samples=1024))
    analysis = analyze(scene, select_techniques(scene, techniques), settings=settings, repeats=1)
    return (analysis, scene) if whole else analysis.document["results"]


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


def split(analysis, scene, options, rays):
    """(representation, lift, cones) RMSE on the occluded pixels: the module docstring's split of an unblurred voxel_ao."""
    from reference import TraceScene

    from hybrid.techniques.cone_tracing.voxel_cones import cone_directions, pixel_turns
    from hybrid.truth.cone_truth import cone_ambient_occlusion, lifted_cones

    layers = analysis.layers
    truth, stderr = layers["truth.ao.cosine.ao"], layers["truth.ao.cosine.stderr"]
    mask = (layers["gbuffer.coverage"] > 0.5) & (truth < OCCLUDED)
    points, normals = layers["gbuffer.position"][mask], layers["gbuffer.normal"][mask][:, :3]
    turns = pixel_turns(analysis.document["seed"], *truth.shape)[mask]
    trace = TraceScene(*scene.triangles())
    axes, tan = cone_directions(options["cones"]).astype(np.float64), math.tan(math.radians(options["aperture"]))
    plain = cone_ambient_occlusion(trace, points[:, :3], normals, turns, axes, tan, options["radius"], rays=rays)
    bent, bent_tan, reach = lifted_cones(axes, tan, options["radius"], options["lift"])
    cell = options["cell"]  # the march lifts by a cell more and starts a cell out: the cones it traces at this cell
    lifted = cone_ambient_occlusion(trace, points[:, :3], normals, turns, bent, bent_tan, reach, rays=rays, apex=cell, start=cell * reach / options["radius"])
    voxel = layers["voxel_ao.ao"][mask]
    rms = lambda a, b: float(np.sqrt(np.mean((a - b) ** 2)))  # noqa: E731
    cones = float(np.sqrt(max(np.mean((plain - truth[mask]) ** 2) - np.mean(stderr[mask] ** 2), 0.0)))
    return rms(voxel, lifted), rms(lifted, plain), cones


def field_split(analysis, scene, options):
    """(field, estimator) RMSE of df_ao on the occluded pixels: against its estimate on the exact distance, and that against the AO truth (its noise out)."""
    from hybrid.truth.cone_truth import field_ambient_occlusion

    layers = analysis.layers
    truth, stderr = layers["truth.ao.cosine.ao"], layers["truth.ao.cosine.stderr"]
    mask = (layers["gbuffer.coverage"] > 0.5) & (truth < OCCLUDED)
    exact = field_ambient_occlusion(*scene.triangles(), layers["gbuffer.position"][mask][:, :3], layers["gbuffer.normal"][mask][:, :3], options["radius"], options["steps"])
    field = float(np.sqrt(np.mean((layers["df_ao.ao"][mask] - exact) ** 2)))
    return field, float(np.sqrt(max(np.mean((exact - truth[mask]) ** 2) - np.mean(stderr[mask] ** 2), 0.0)))


def cell_rows(scenes, across, resolution, rays, lift=1.0, step_correction=False):
    out = []
    for name in scenes:
        scene = builtin_scene(name)
        longest = float(np.subtract(*scene.bounds()[::-1]).max())
        gtao = None
        for n in across:
            cell = longest / n
            voxel = {"volume": "clipmap", "cell": cell, "lift": lift, "step_correction": step_correction}
            main = run(name, resolution, {"voxel_ao": voxel, **({} if gtao is not None else {"gtao": {}})})
            if gtao is None:
                gtao = main["gtao"]["metrics"]["rmse_occluded"]
            clip = next(v for k, v in main.items() if k.startswith("clipmap."))
            analysis, scene_run = run(name, resolution, {"voxel_ao": {**voxel, "blur": False}, "df_ao": {"grid": min(n, 512)}}, whole=True)
            options = analysis.document["results"]["voxel_ao"]["options"]
            representation, lifting, cones = split(analysis, scene_run, options, rays)
            field, estimator = field_split(analysis, scene_run, analysis.document["results"]["df_ao"]["options"])
            m = clip["metrics"]
            out.append(
                {
                    "scene": name,
                    "cells across": n,
                    "cell": cell,
                    "voxel_ao occl.": main["voxel_ao"]["metrics"]["rmse_occluded"],
                    "df_ao occl.": analysis.document["results"]["df_ao"]["metrics"]["rmse_occluded"],
                    "gtao occl.": gtao,
                    "unblurred occl.": analysis.document["results"]["voxel_ao"]["metrics"]["rmse_occluded"],
                    "representation": representation,
                    "lift": lifting,
                    "cones": cones,
                    "df field": field,
                    "df estimator": estimator,
                    "memory MB": m["memory_bytes"] / 2**20,
                    "dense pyr. MB": m["dense_pyramid_bytes"] / 2**20,
                    "finest stored": m["finest_stored_cells"],
                    "finest dense": m["finest_dense_cells"],
                    "levels": m["clip_levels"],
                    "setup s": clip["time_ms"]["setup"] / 1e3,
                    "voxel_ao ms": main["voxel_ao"]["time_ms"]["wall"],
                }
            )
            print(_line(out[-1]), flush=True)
    return out


def _line(row):
    return "  ".join(f"{row[k]:>13.4f}" if isinstance(row[k], float) else f"{row[k]:>13}" for k in row)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grids", type=int, nargs="*", default=[24, 48, 96, 192])
    parser.add_argument("--across", type=int, nargs="*", default=[32, 64, 128, 256], help="finest clipmap cells across the scene's longest side")
    parser.add_argument("--scenes", nargs="+", default=["corner-room", "pillars"])
    parser.add_argument("--rays", type=int, default=64, help="cone-truth rays per cone")
    parser.add_argument("--lift", type=float, default=1.0, help="voxel_ao's lift (footprints) on the clipmap")
    parser.add_argument("--step-correction", action="store_true", help="voxel_ao's step_correction on")
    parser.add_argument("--resolution", type=parse_resolution, default=(320, 240))
    args = parser.parse_args()
    print(f"images {args.resolution[0]}x{args.resolution[1]}, llvmpipe timings")
    if args.grids:
        table = rows(args.grids, args.resolution)
        print("dense grids (corner-room: AO; sphere-over-plane: df_shadow)")
        print("  ".join(f"{k:>18}" for k in table[0]))
        for row in table:
            print("  ".join(f"{row[k]:>18.4f}" if isinstance(row[k], float) else f"{row[k]:>18}" for k in row))
    if args.across:
        keys = ["scene", "cells across", "cell", "voxel_ao occl.", "df_ao occl.", "gtao occl.", "unblurred occl.", "representation", "lift", "cones", "df field", "df estimator", "memory MB", "dense pyr. MB", "finest stored", "finest dense", "levels", "setup s", "voxel_ao ms"]
        print("finest cells (voxel_ao on the clipmap; df_ao dense at the same cell); split of the unblurred voxel_ao on occluded pixels")
        print("  ".join(f"{k:>13}" for k in keys))
        cell_rows(args.scenes, args.across, args.resolution, args.rays, args.lift, args.step_correction)
    return 0


if __name__ == "__main__":
    sys.exit(main())
