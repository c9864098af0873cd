"""Where a filterable map's false light lies: on one caster's shadow ray, near a seam between two casters' shadows, or elsewhere.

On ``stacked-casters`` (a slab low, a plate high, their shadows meeting on
the ground) the uniform map is run with each filter. For every receiver
the comparison calls false light away from a shadow edge (``light_bleeding``
today), this script reports:

- how many distinct meshes its shadow ray crosses (walked hit by hit with
  Embree's closest-hit query, restarting at the Waechter & Binder offset),
  which is the reading of "two casters overlap in depth" along the ray;
- its distance in screen pixels to the nearest *caster seam*: a shadowed
  receiver whose 4-neighbour is shadowed by another mesh (the first mesh
  each shadow ray meets).

Bleeding (Chebyshev's bound between two casters' depths inside the
filter) lies near a seam; a bias leak need not. Nothing here is timed.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np
from scipy import ndimage

from hybrid.compare.error_classes import FALSE_LIGHT_BIAS
from hybrid.pipeline.analysis import Settings, analyze, select_techniques
from hybrid.pipeline.frame import Frame
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.source import parse_resolution
from reference import offset_ray_origin

SCENE = "stacked-casters"
FILTERS = ("vsm", "evsm", "msm", "pcf")
MAX_CROSSINGS = 16


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(480, 360), help="WxH (default 480x360)")
    parser.add_argument("--size", type=int, default=512, help="shadow-map size (default 512)")
    parser.add_argument("--filter-width", type=int, default=9, help="the filters' width in texels (default 9)")
    args = parser.parse_args(argv)
    print(f"{SCENE} {args.resolution[0]}x{args.resolution[1]}, shadow_map size {args.size}, filter_width {args.filter_width}")
    print(f"{'filter':>6} {'off-edge false light':>21} {'one mesh on the ray':>20} {'seam distance: median':>22} {'p90':>6} {'min':>6}")
    for name in FILTERS:
        scene = replace(builtin_scene(SCENE).with_resolution(*args.resolution), techniques=("shadow_map",))
        options = {"shadow_map": {"filter": name, "size": args.size, "filter_width": args.filter_width}}
        analysis = analyze(scene, select_techniques(scene, options), settings=Settings(seed=0), repeats=0)
        layers, trace = analysis.layers, Frame(scene).trace_scene  # the G-buffer's coordinates, as the truth traces them
        false_light = np.round(layers["shadow_map:sun.error_class"]) == FALSE_LIGHT_BIAS
        shadowed = (np.round(layers["shadow_map:sun.error_class"]) > 0) & (layers["truth:sun.visibility"] < 0.5)
        meshes = mesh_of_triangle(scene)
        to_light = -scene.lights[0].direction
        first = np.full(shadowed.shape, -1)
        first[shadowed] = [hits[0] if hits else -1 for hits in meshes_on_rays(trace, layers, shadowed, to_light, meshes)]
        crossed = meshes_on_rays(trace, layers, false_light, to_light, meshes)
        one = sum(len(set(hits)) == 1 for hits in crossed)
        distance = seam_distance(first)[false_light]
        spread = [f"{np.percentile(distance, q):6.1f}" for q in (50, 90, 0)] if distance.size else ["     -"] * 3
        print(f"{name:>6} {int(false_light.sum()):>21} {one:>20} {spread[0]:>22} {spread[1]:>6} {spread[2]:>6}")
    return 0


def mesh_of_triangle(scene):
    """(F,) the index of the mesh each of the scene's triangles belongs to."""
    return np.concatenate([np.full(len(mesh.faces), index) for index, mesh in enumerate(scene.meshes)])


def meshes_on_rays(trace, layers, mask, to_light, meshes):
    """For each pixel of ``mask``, the meshes its shadow ray toward a directional light meets, in order."""
    points = layers["gbuffer.position"][mask].astype(np.float64)
    normals = layers["gbuffer.normal"][mask].astype(np.float64)
    direction = (to_light / np.linalg.norm(to_light)).astype(np.float32)
    found = [[] for _ in range(len(points))]
    live = np.arange(len(points))
    for _ in range(MAX_CROSSINGS):
        if not live.size:
            break
        origins = offset_ray_origin(points, normals, direction)
        t, prim, hit_normals = trace.first_hit(origins, np.broadcast_to(direction, origins.shape))
        hit = prim >= 0
        for index, triangle in zip(live[hit], prim[hit]):
            found[index].append(int(meshes[triangle]))
        live = live[hit]
        points = origins[hit].astype(np.float64) + t[hit, None] * direction.astype(np.float64)
        normals = hit_normals[hit]
    return found


def seam_distance(first):
    """Distance in pixels to the nearest pixel shadowed by one mesh whose 4-neighbour is shadowed by another (``first``: -1 where lit)."""
    seam = np.zeros(first.shape, bool)
    for axis in (0, 1):
        a, b = np.swapaxes(first, 0, axis)[:-1], np.swapaxes(first, 0, axis)[1:]
        differ = (a >= 0) & (b >= 0) & (a != b)
        view = np.swapaxes(seam, 0, axis)
        view[:-1] |= differ
        view[1:] |= differ
    return ndimage.distance_transform_edt(~seam) if seam.any() else np.full(first.shape, np.inf)


if __name__ == "__main__":
    sys.exit(main())
