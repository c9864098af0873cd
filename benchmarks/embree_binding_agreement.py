"""Where the two Embree bindings answer differently: reference.embree_calls (packets from compiled loops) against embreex (one ray at a time).

On every built-in scene's G-buffer (``--resolution``), each truth is run on
a ``TraceScene`` of each binding and the answers compared bit for bit:

- the hard-shadow truth of every point, spot and directional light
  (``directional_visibility`` / ``point_visibility`` of its receivers);
- the first hit from each receiver (moved 1e-3 along its normal) toward
  the light (``first_hit``: t, primID and normal, as the first-occluder
  and transmittance truths ask);
- the AO truth of the covered pixels (``ambient_occlusion``, ``--samples``
  rays a point, uniform, the scene's AO radius; and an infinite radius);

and then on rays made to graze each scene's mesh (``tests/test_embree_calls.py``'s:
at vertices, at points on edges, along edges, in faces' planes, random),
occlusion and closest hits. Each line gives the rays and how many answers
differ; nothing is timed. Exits non-zero if a truth's answers differ.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from hybrid.core.graph import run_pass
from hybrid.pipeline.frame import Frame
from hybrid.raster.gbuffer import COVERAGE, NORMAL, POSITION, GBufferPass
from hybrid.scene.builtin import BUILTIN_SCENES, builtin_scene
from hybrid.scene.source import parse_resolution
from hybrid.truth.receivers import receivers
from reference import TraceScene, ambient_occlusion, directional_visibility, point_visibility

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_embree_calls import _grazing_rays  # noqa: E402  (the tests' grazing rays)


def _differ(a, b) -> int:
    return int(np.sum(a != b)) if a.ndim == 1 else int(np.sum(np.any(a != b, axis=1)))


def _hits_differ(a, b) -> int:
    """Rays whose closest hits differ in t, primID or normal."""
    return int(np.sum((a[0] != b[0]) | (a[1] != b[1]) | np.any(a[2] != b[2], axis=1)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(320, 240), help="WxH of each G-buffer (default 320x240)")
    parser.add_argument("--samples", type=int, default=64, help="AO rays per point (default 64)")
    parser.add_argument("--grazing", type=int, default=20000, help="grazing rays of each kind per scene (default 20000)")
    parser.add_argument("--scenes", nargs="*", default=list(BUILTIN_SCENES), help="built-in scenes (default all)")
    args = parser.parse_args(argv)

    truth_differences = 0
    print(f"{'scene':<26}{'query':<34}{'rays':>10}{'differ':>8}")
    for name in args.scenes:
        scene = builtin_scene(name).with_resolution(*args.resolution)
        vertices, faces = scene.triangles()
        direct = TraceScene(vertices, faces, binding="embree_calls")
        embreex = TraceScene(vertices, faces, binding="embreex")
        gbuf = run_pass(GBufferPass(), Frame(scene), {})
        rows = []
        for light in scene.lights:
            if light.kind == "area":
                continue
            mask = receivers(light, gbuf[POSITION], gbuf[COVERAGE], gbuf[NORMAL])
            points, normals = gbuf[POSITION][mask], gbuf[NORMAL][mask]
            if light.kind == "directional":
                lit = [directional_visibility(s, points, normals, -light.direction) for s in (direct, embreex)]
                toward = np.broadcast_to(-light.direction, points.shape)
            else:
                lit = [point_visibility(s, points, normals, light.position) for s in (direct, embreex)]
                toward = light.position - points
            rows.append((f"shadow '{light.name}'", len(points), _differ(*lit)))
            hits = [s.first_hit(points + 1e-3 * normals, toward) for s in (direct, embreex)]
            rows.append((f"first hit toward '{light.name}'", len(points), _hits_differ(*hits)))
        covered, normals = gbuf[POSITION][gbuf[COVERAGE]], gbuf[NORMAL][gbuf[COVERAGE]]
        for radius in (scene.ao_radius, np.inf):
            ao = [ambient_occlusion(s, covered, normals, radius=radius, samples=args.samples, seed=0) for s in (direct, embreex)]
            rows.append((f"AO, r = {radius:g} (points differ)", len(covered) * args.samples, _differ(ao[0].ao, ao[1].ao)))
        truth_differences += sum(row[2] for row in rows)
        o, d, t = _grazing_rays(_Mesh(vertices, faces), args.grazing, seed=7)
        rows.append(("grazing: occluded", len(o), _differ(direct.occluded(o, d, t), embreex.occluded(o, d, t))))
        rows.append(("grazing: first hit", len(o), _hits_differ(direct.first_hit(o, d), embreex.first_hit(o, d))))
        for query, rays, differ in rows:
            print(f"{name:<26}{query:<34}{rays:>10}{differ:>8}")
    print(f"truths' answers that differ: {truth_differences}")
    return 1 if truth_differences else 0


class _Mesh:
    """What _grazing_rays reads of a trimesh: vertices, faces, face normals."""

    def __init__(self, vertices, faces):
        self.vertices, self.faces = np.asarray(vertices, np.float64), np.asarray(faces)
        tri = self.vertices[self.faces]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        self.face_normals = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


if __name__ == "__main__":
    sys.exit(main())
