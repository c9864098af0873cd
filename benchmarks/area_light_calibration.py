"""Is the area-light truth's error bar right? Calibration against a high-sample reference on spheres-under-area-light.

No closed form covers a sphere's penumbra from a disk light, so the
reference is the fixed-count estimate at ``--reference`` rays per receiver
(its own error, reported, is subtracted in quadrature where it matters:
the printed ``ref. error share`` is its RMS error bar over the RMS error
measured). Each receiver of the built-in scene ``spheres-under-area-light``
is traced at several tolerances and seeds; printed per row, over the
*penumbra* (receivers whose reference visibility lies in (0.02, 0.98),
where the error is) and over every receiver:

- calibration: RMS actual error over RMS reported error bar (1 is right),
  for the pixel's own error bar and for the pooled one the truth pass
  reports (``hybrid.truth.pooled_error``);
- within 3 sigma: share of pixels whose error is at most 3 error bars;
- rays per receiver, the pilot's included.
"""

import argparse
import sys

import numpy as np

from hybrid.core import names
from hybrid.pipeline.frame import Frame
from hybrid.core.graph import run_pass
from hybrid.raster.gbuffer import GBufferPass
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.source import parse_resolution
from hybrid.truth.pooled_error import pooled_stderr
from hybrid.truth.receivers import receivers
from reference import AreaLightGeometry, adaptive_area_light_visibility, area_light_visibility


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(240, 180), help="WxH (default 240x180)")
    parser.add_argument("--seeds", type=int, default=4, help="seeds per tolerance (default 4)")
    parser.add_argument("--tolerances", type=float, nargs="+", default=[0.01, 0.02, 0.03])
    parser.add_argument("--reference", type=int, default=8192, help="rays per receiver of the reference (default 8192)")
    args = parser.parse_args(argv)

    scene = builtin_scene("spheres-under-area-light").with_resolution(*args.resolution)
    frame = Frame(scene)
    g = run_pass(GBufferPass(), frame, {})
    light = scene.lights[0]
    mask = receivers(light, g[names.POSITION], g[names.COVERAGE], g[names.NORMAL])
    points, normals = g[names.POSITION][mask], g[names.NORMAL][mask]
    geometry = AreaLightGeometry(**light.geometry)
    trace = frame.trace_scene
    reference = area_light_visibility(trace, points, normals, geometry, samples=args.reference, seed=10_000)
    penumbra = (reference.visibility > 0.02) & (reference.visibility < 0.98)

    def pooled(run):
        return pooled_stderr(run.visibility_stderr, run.samples, mask, g[names.POSITION], g[names.NORMAL], scene.camera.eye)

    print(f"{scene.name} {args.resolution[0]}x{args.resolution[1]}: {len(points)} receivers, {int(penumbra.sum())} in the penumbra; "
          f"reference {args.reference} rays each; {args.seeds} seeds")
    print(f"  {'sampling':<16} {'region':<9} {'own calib.':>10} {'in 3 sd':>8}   {'pooled calib.':>13} {'in 3 sd':>8}   {'ref. error share':>16} {'rays/px':>8}")
    worst = 0.0
    for tolerance in args.tolerances:
        runs = [adaptive_area_light_visibility(trace, points, normals, geometry, tolerance=tolerance, max_samples=2048, seed=s) for s in range(args.seeds)]
        errors = np.concatenate([r.visibility - reference.visibility for r in runs])
        own = np.concatenate([r.visibility_stderr for r in runs])
        pool = np.concatenate([pooled(r) for r in runs])
        ref_error = np.tile(reference.visibility_stderr, args.seeds)
        region = np.tile(penumbra, args.seeds)
        rays = np.mean([r.rays / len(points) for r in runs])
        for label, chosen in (("penumbra", region), ("all", np.ones_like(region))):
            e = errors[chosen]
            rms_error = np.sqrt(np.mean(e**2))
            cells = []
            for bars in (own[chosen], pool[chosen]):
                total = np.sqrt(bars**2 + ref_error[chosen] ** 2)  # the reference's own noise is in the error too
                cells += [rms_error / np.sqrt(np.mean(total**2)), np.mean(np.abs(e) <= 3 * total)]
            share = np.sqrt(np.mean(ref_error[chosen] ** 2)) / max(rms_error, 1e-300)
            print(f"  tol {tolerance:<12g} {label:<9} {cells[0]:>10.3f} {cells[1]:>8.4f}   {cells[2]:>13.3f} {cells[3]:>8.4f}   {share:>16.3f} {rays:>8.1f}")
            if label == "penumbra":
                worst = max(worst, abs(cells[2] - 1.0))
    print(f"largest |pooled calibration - 1| in the penumbra: {worst:.3f} (goal <= 0.25)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
