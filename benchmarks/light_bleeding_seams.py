"""Where a filterable map's false light lies, and whether the light-bleeding class finds it: near a seam between two casters' shadows, or elsewhere.

On ``stacked-casters`` (a slab low, a plate high, their shadows meeting on
the ground) the uniform map is run with each filter. Of the receivers with
false light away from a shadow edge (error classes ``FALSE_LIGHT_BIAS`` and
``LIGHT_BLEEDING``) this script reports:

- how many the comparison calls light bleeding;
- how many have a single mesh on their shadow ray (walked hit by hit with
  Embree's closest-hit query, restarting at the Waechter & Binder offset):
  "two casters overlap in depth" read along the ray would miss them;
- the distance in screen pixels from the bleeding pixels, and from the
  others, to the nearest seam as this script finds it on its own: a
  shadowed receiver whose 4-neighbour is shadowed by another mesh (the
  first mesh each shadow ray meets), either side, any depth.

Bleeding (Chebyshev's bound between two casters' depths inside the
filter) lies near a seam; a bias leak need not. Nothing here is timed.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np
from scipy import ndimage

from hybrid.compare.error_classes import FALSE_LIGHT_BIAS, LIGHT_BLEEDING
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
    print(f"{'':>6} {'off-edge':>9} {'':>9} {'one mesh':>9} {'seam distance, median (p90)':>28}")
    print(f"{'filter':>6} {'false lt':>9} {'bleeding':>9} {'on ray':>9} {'bleeding':>14} {'the rest':>13}")
    for name in FILTERS:
        scene = replace(builtin_scene(SCENE).with_resolution(*args.resolution), techniques=("shadow_map",))
        options = {"shadow_map": {"filter": name, "size": args.size, "filter_width": args.filter_width}}
        analysis = analyze(scene, select_techniques(scene, options), settings=Settings(seed=0), repeats=0)
        layers, trace = analysis.layers, Frame(scene).trace_scene  # the G-buffer's coordinates, as the truth traces them
        classes = np.round(layers["shadow_map:sun.error_class"])
        false_light, bleeding = np.isin(classes, (FALSE_LIGHT_BIAS, LIGHT_BLEEDING)), classes == LIGHT_BLEEDING
        shadowed = (classes > 0) & (layers["truth:sun.visibility"] < 0.5)
        meshes = scene.triangle_mesh()
        to_light = -scene.lights[0].direction
        first = np.full(shadowed.shape, -1)
        first[shadowed] = [hits[0] if hits else -1 for hits in meshes_on_rays(trace, layers, shadowed, to_light, meshes)]
        crossed = meshes_on_rays(trace, layers, false_light, to_light, meshes)
        one = sum(len(set(hits)) == 1 for hits in crossed)
        distance = seam_distance(first)
        print(
            f"{name:>6} {int(false_light.sum()):>9} {int(bleeding.sum()):>9} {one:>9}"
            f" {spread(distance[bleeding]):>14} {spread(distance[false_light & ~bleeding]):>13}"
        )
    return 0


def spread(distance):
    """``median (90th percentile)`` of some distances, or ``-`` for none."""
    return f"{np.median(distance):.1f} ({np.percentile(distance, 90):.1f})" if distance.size else "-"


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
