"""Cost of stencil shadow volumes: silhouette against naive volumes, and how it grows with the mesh.

The scene: an icosphere (radius 1) over a ground slab, lit by a point light,
at three tessellations (``--subdivisions``, default 4 5 6: 5,120, 20,480
and 81,920 sphere triangles). What is timed is one light's work, exactly as
its two passes in :mod:`hybrid.techniques.shadow_volumes.shadow_volume` do it: the volume
on the CPU (``build``: the brute-force silhouette search over every edge, the
extrusion to infinity, float32 conversion) and the count on the GL
(``count``: upload, draw into the R32F counter with additive blending, read
back); wall time after ``ctx.finish()``, the median of ``--repeats`` runs
after one warm-up. Not timed: the edge adjacency (load-time work, once per
mesh) and the camera's z-fill (shared by every light and the same for both
methods; printed once). ``total`` is the median of the per-run sums, so it
need not equal the sum of the two medians.

First table: on each mesh the two methods of the ``method`` option, timed
side by side, interleaved (so machine noise hits both):

- ``silhouette``: quads on the silhouette edges only (2 triangles each);
- ``naive``: 3 quads per light-facing triangle (Crow 1977), every one drawn.

``speed-up`` is naive / silhouette total time on the same mesh.

Second table: the silhouette method alone, the three sizes interleaved with
each other (not with the naive runs, whose large buffers leave the next run
a cleanup that grows with the mesh), each part put against the triangle count
and against the silhouette-edge count. The silhouette of a sphere grows with
the square root of its triangles, so the two can be told apart: ``count``
(what the GL draws) should grow by a steady amount per added silhouette edge
(``d count/d edge``) while its growth per added triangle (``d count/d tri``)
falls; ``build`` is the brute-force search of the seed, which tests both
faces of every edge and so is linear in the triangles, at well under a
microsecond each (``ns/tri``). Last, a least-squares line through the three
sizes for each part, against edges and against triangles: a part is linear
in the variable whose line misses least (both cannot be lines, as one count
grows with the square of the other).

With ``--mode zfail`` both methods also draw the caps (every triangle of
the mesh: its light-facing ones in place, the others at infinity), so there
the count is linear in the triangles; the silhouette saving is in the sides.
The default scene runs z-pass (``auto``: the camera is in no shadow).

The visibility of the two methods must be identical, or the script exits
non-zero.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from hybrid.pipeline.frame import Frame
from hybrid.raster.gl import renderer_name
from hybrid.scene.scene_file import scene_from_dict
from hybrid.scene.source import parse_resolution
from hybrid.techniques.shadow_volumes.silhouette import edge_adjacency
from hybrid.techniques.shadow_volumes.shadow_volume import COUNT_THRESHOLD, DepthPass, build_volume, count_volume, uses_zfail

METHODS = ("silhouette", "naive")




def sphere_scene(subdivisions, resolution):
    return scene_from_dict(
        {
            "name": f"icosphere-{subdivisions}",
            "camera": {"eye": [0, 4, 7], "target": [0, 0.5, 0], "fov": 45, "resolution": list(resolution), "near": 0.1, "far": 50},
            "mesh": [
                {"name": "ground", "shape": "box", "size": [12, 0.2, 12], "translate": [0, -0.1, 0]},
                {"name": "sphere", "shape": "sphere", "radius": 1.0, "subdivisions": subdivisions, "translate": [0, 1.6, 0]},
            ],
            "light": [{"name": "lamp", "type": "point", "position": [1.5, 5.0, 1.0]}],
        },
        source="benchmark",
    )


class Setup:
    """One mesh size, ready to time: its scene, GL frame, edge adjacency and camera z-fill."""

    def __init__(self, subdivisions, resolution, mode):
        self.scene = sphere_scene(subdivisions, resolution)
        self.frame = Frame(self.scene)
        self.ctx = self.frame.gl
        self.light = self.scene.lights[0]
        self.adjacencies = [edge_adjacency(mesh) for mesh in self.scene.meshes]
        self.zfail = uses_zfail(mode, self.scene, self.light)
        self.depth_pass = DepthPass("shadow_volume")
        self.zbuffer = self.fill()
        self.triangles = sum(len(mesh.faces) for mesh in self.scene.meshes)

    def fill(self):
        zbuffer = self.depth_pass.execute(self.frame, {})[self.depth_pass.outputs[0]]
        self.ctx.finish()
        return zbuffer

    def one_light(self, method):
        """(build ms, count ms, volume, count image) of one light's work, as its two passes do it."""
        start = time.perf_counter()
        volume = build_volume(self.adjacencies, self.light, method=method, zfail=self.zfail)
        built = time.perf_counter()
        count = count_volume(self.ctx, self.scene.camera, self.zbuffer, volume)
        self.ctx.finish()
        done = time.perf_counter()
        return (built - start) * 1e3, (done - built) * 1e3, volume, count


def timed_ms(fn):
    start = time.perf_counter()
    fn()
    return (time.perf_counter() - start) * 1e3


def compare_methods(setup, repeats):
    """Silhouette against naive on one mesh, interleaved, after a warm-up of each."""
    times = {method: {"build": [], "count": [], "total": []} for method in METHODS}
    results = {}
    for method in METHODS:
        _, _, volume, count = setup.one_light(method)
        results[method] = (volume, count)
    for _ in range(repeats):
        for method in METHODS:
            build_ms, count_ms, _, _ = setup.one_light(method)
            for part, ms in (("build", build_ms), ("count", count_ms), ("total", build_ms + count_ms)):
                times[method][part].append(ms)
    lit = {method: count < COUNT_THRESHOLD for method, (_, count) in results.items()}
    return {
        "volume_triangles": {method: volume.triangle_count for method, (volume, _) in results.items()},
        "silhouette_edges": results["silhouette"][0].silhouette_edges,
        **{part: {method: statistics.median(times[method][part]) for method in METHODS} for part in ("build", "count", "total")},
        "fill": statistics.median(timed_ms(setup.fill) for _ in range(repeats)),
        "same": bool(np.array_equal(lit["silhouette"], lit["naive"])),
        "shadowed": int((~lit["silhouette"]).sum()),
    }


def silhouette_growth(setups, repeats):
    """Median (build ms, count ms) of the silhouette method per mesh size, the sizes interleaved.

    Timed apart from the naive runs, whose large buffers would otherwise
    leave the next run a cleanup proportional to the mesh.
    """
    times = [{"build": [], "count": []} for _ in setups]
    for setup in setups:
        setup.one_light("silhouette")
    for _ in range(repeats):
        for setup, record in zip(setups, times):
            build_ms, count_ms, _, _ = setup.one_light("silhouette")
            record["build"].append(build_ms)
            record["count"].append(count_ms)
    return [{part: statistics.median(values) for part, values in record.items()} for record in times]


def line_fit(x, y):
    """(intercept, slope, largest absolute residual) of the least-squares line y = a + b x."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    slope, intercept = np.polyfit(x, y, 1)
    return intercept, slope, float(np.abs(intercept + slope * x - y).max())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(640, 480), help="WxH of the image (default 640x480)")
    parser.add_argument("--repeats", type=int, default=7, help="timed runs of each method; the median is reported (default 7)")
    parser.add_argument("--subdivisions", type=int, nargs=3, default=[4, 5, 6], help="icosphere subdivisions of the three meshes")
    parser.add_argument("--mode", choices=("auto", "zpass", "zfail"), default="auto", help="counting mode (default auto)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")

    setups = [Setup(s, args.resolution, args.mode) for s in args.subdivisions]
    rows = [compare_methods(setup, args.repeats) for setup in setups]
    growth = silhouette_growth(setups, args.repeats)
    width, height = args.resolution
    print(f"icosphere over a ground slab, one point light, {width}x{height}, {renderer_name(setups[0].ctx)}")
    modes = ", ".join(sorted({"zfail" if setup.zfail else "zpass" for setup in setups}))
    print(f"median of {args.repeats} after a warm-up, wall time after ctx.finish(); mode {args.mode} ran {modes}")
    print()
    print("silhouette against naive volumes, interleaved on each mesh")
    print(f"{'triangles':>9} {'sil. edges':>10} {'method':<10} {'volume tris':>11} {'build ms':>9} {'count ms':>9} {'total ms':>9} {'speed-up':>9}")
    for setup, row in zip(setups, rows):
        for method in METHODS:
            speed_up = row["total"]["naive"] / row["total"][method]
            print(
                f"{setup.triangles:>9} {row['silhouette_edges']:>10} {method:<10} {row['volume_triangles'][method]:>11} "
                f"{row['build'][method]:>9.2f} {row['count'][method]:>9.2f} {row['total'][method]:>9.2f} {speed_up:>8.1f}x"
            )
        ratio = row["volume_triangles"]["naive"] / row["volume_triangles"]["silhouette"]
        print(f"{'':>9} {'':>10} naive/silhouette volume triangles: {ratio:.0f}x; camera z-fill (not in totals) {row['fill']:.2f} ms")
    print()
    print("silhouette method alone, the three sizes interleaved: each part against triangles and against silhouette edges")
    print(f"{'triangles':>9} {'sil. edges':>10} {'build ms':>9} {'ns/tri':>7} {'count ms':>9} {'us/edge':>8} "
          f"{'d count/d edge':>15} {'d count/d tri':>14}")
    edges = [row["silhouette_edges"] for row in rows]
    triangles = [setup.triangles for setup in setups]
    for i, times in enumerate(growth):
        steps = ""
        if i:
            d_count = times["count"] - growth[i - 1]["count"]
            per_edge = d_count / (edges[i] - edges[i - 1])
            per_tri = d_count / (triangles[i] - triangles[i - 1])
            steps = f"{per_edge * 1e3:>12.2f} us {per_tri * 1e3:>11.4f} us"
        print(
            f"{triangles[i]:>9} {edges[i]:>10} {times['build']:>9.2f} {times['build'] / triangles[i] * 1e6:>7.1f} "
            f"{times['count']:>9.2f} {times['count'] / edges[i] * 1e3:>8.2f} {steps}"
        )
    print()
    print("least-squares lines through the three sizes (residual: the largest miss of the line)")
    for part in ("count", "build"):
        times_ms = [times[part] for times in growth]
        fits = []
        for name, x in (("edges", edges), ("tris", triangles)):
            intercept, slope, residual = line_fit(x, times_ms)
            fits.append(f"{intercept:6.2f} + {slope * 1e3:8.4f} us * {name:<5} (residual {residual:5.2f} ms)")
        print(f"  {part} ms = " + "   |   ".join(fits))
    same = all(row["same"] for row in rows)
    print()
    print(f"visibility identical for both methods at every size: {'yes' if same else 'NO'} "
          f"({', '.join(str(row['shadowed']) for row in rows)} pixels in shadow)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
