"""Embree scene build: the triangle soup hybrid used to hand Embree against the indexed mesh it hands it now.

The mesh is an icosphere of about 1.3M triangles (trimesh, subdivisions 8),
the size issue 31 measured. Each way builds an ``EmbreeScene`` with one
``TriangleMesh`` and commits it (one occlusion query, as ``TraceScene``
does), timed side by side, interleaved, after a warm-up, median of repeats:

- ``soup``: ``vertices[faces]`` as (F, 3, 3) float32, no indices (one
  vertex per corner);
- ``indexed``: (V, 3) float32 vertices and (F, 3) int32 indices, as
  ``reference.TraceScene`` now builds it.

Both give Embree the same float32 triangles (primID = face index), so every
hit is the same: the script checks it on 10,000 random rays through the
sphere (primID and distance equal) and exits non-zero where they differ.

Run: ``.venv/bin/python benchmarks/embree_build.py [--subdivisions 8] [--repeats 5]``
"""

import argparse
import statistics
import time

import numpy as np
import trimesh
from embreex import mesh_construction, rtcore_scene


def build(vertices, indices=None):
    scene = rtcore_scene.EmbreeScene(robust=True)
    if indices is None:
        mesh_construction.TriangleMesh(scene, vertices)
    else:
        mesh_construction.TriangleMesh(scene, vertices, indices)
    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32), query="OCCLUDED")  # commits
    return scene


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--subdivisions", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    mesh = trimesh.creation.icosphere(subdivisions=args.subdivisions)
    vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int32)
    ways = {"soup": lambda: build(np.ascontiguousarray(vertices[faces])), "indexed": lambda: build(vertices, faces)}
    times = {name: [] for name in ways}
    for name, way in ways.items():
        way()  # warm-up
    for _ in range(args.repeats):
        for name, way in ways.items():
            start = time.perf_counter()
            way()
            times[name].append(time.perf_counter() - start)
    rng = np.random.default_rng(0)
    origins = (rng.normal(size=(10_000, 3)) * 3.0).astype(np.float32)
    directions = (-origins + rng.normal(size=origins.shape) * 0.3).astype(np.float32)
    hits = [scene.run(origins, directions, output=1) for scene in (ways["soup"](), ways["indexed"]())]
    same = all(np.array_equal(hits[0][key], hits[1][key]) for key in ("primID", "tfar"))
    base = statistics.median(times["soup"])
    print(f"{len(faces)} triangles, {len(vertices)} vertices, median of {args.repeats}")
    for name, samples in times.items():
        print(f"  {name:8s} {statistics.median(samples) * 1e3:8.1f} ms   {base / statistics.median(samples):5.2f}x the soup's speed")
    print(f"same hits on 10000 rays: {same}")
    if not same:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
