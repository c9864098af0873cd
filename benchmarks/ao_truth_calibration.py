"""Is the AO truth's error bar right? Bias and calibration against the closed form on sphere-over-plane.

On the plane of ``sphere-over-plane`` (sphere of radius R = 1 centred at
c = (0, 2, 0), fully above every plane point's horizon), cosine-weighted AO
with unbounded radius is exactly ``1 - R^2 (c - p)_y / |c - p|^3`` (the
sphere's projected solid angle over pi). The G-buffer's plane pixels are
traced at several tolerances (and fixed counts) and seeds, with the AO
truth pass's replicates (``TRUTH_REPLICATES``, or ``--replicates``) of the
API's default point set; printed per row:

- bias: mean error over every plane pixel and seed, with its standard error
  (pixels of one seed are independent draws: every pixel has its own shifts);
- calibration: RMS actual error over RMS reported standard error (1 is right),
  for the pixel's own error bar (``reference``) and for the one the truth
  pass reports, pooled over same-surface neighbours
  (``hybrid.truth.pooled_error``);
- within 3 sigma: share of pixels whose error is at most 3 reported errors,
  own and pooled;
- rays per pixel, the pilot's included.

The tessellation of the icosphere (subdivisions 5) alone biases AO by about
+2e-5 (fixed counts see it).
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hybrid.core import names  # noqa: E402
from hybrid.pipeline.frame import Frame  # noqa: E402
from hybrid.core.graph import run_pass  # noqa: E402
from hybrid.raster.gbuffer import GBufferPass  # noqa: E402
from hybrid.scene.builtin import builtin_scene  # noqa: E402
from hybrid.scene.source import parse_resolution  # noqa: E402
from hybrid.truth.ambient_occlusion import TRUTH_REPLICATES  # noqa: E402
from hybrid.truth.pooled_error import pooled_stderr  # noqa: E402
from reference import adaptive_ambient_occlusion, ambient_occlusion  # noqa: E402

CENTRE, RADIUS = np.array([0.0, 2.0, 0.0]), 1.0


def plane_pixels(resolution):
    """The plane pixels of sphere-over-plane: a mask (H, W), their points and normals, the G-buffer, and the frame."""
    scene = builtin_scene("sphere-over-plane").with_resolution(*resolution)
    frame = Frame(scene)
    g = run_pass(GBufferPass(), frame, {})
    positions, normals = g[names.POSITION], g[names.NORMAL]
    plane = g[names.COVERAGE] & (np.abs(positions[..., 1]) < 1e-4) & (normals[..., 1] > 0.999) & (np.abs(positions[..., [0, 2]]) < 4.99).all(axis=-1)
    return plane, positions[plane], normals[plane], g, frame


def closed_form(points):
    offset = CENTRE - points.astype(np.float64)
    return 1.0 - RADIUS**2 * offset[:, 1] / np.linalg.norm(offset, axis=1) ** 3


def row(label, runs, expected, pooled):
    """One printed row: bias, then calibration and share within 3 sigma of the own and of the ``pooled(run)`` error bars."""
    errors = np.concatenate([run.ao - expected for run in runs])
    bias, bias_se = errors.mean(), errors.std(ddof=1) / np.sqrt(errors.size)
    columns = []
    for stderr in (np.concatenate([run.stderr for run in runs]), np.concatenate([pooled(run) for run in runs])):
        columns += [np.sqrt(np.mean(errors**2)) / np.sqrt(np.mean(stderr**2)), np.mean(np.abs(errors) <= 3 * stderr)]
    rays = np.mean([run.rays / len(expected) for run in runs])
    own_cal, own_in, pooled_cal, pooled_in = columns
    print(f"  {label:<22} {bias:+.2e} +- {bias_se:.1e}   {own_cal:6.3f} {own_in:7.4f}   {pooled_cal:6.3f} {pooled_in:7.4f}   {rays:7.1f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(256, 256))
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--tolerances", type=float, nargs="+", default=[0.01, 0.02, 0.03])
    parser.add_argument("--fixed", type=int, nargs="*", default=[256])
    parser.add_argument("--replicates", type=int, default=TRUTH_REPLICATES, help=f"the estimate's replicates (default {TRUTH_REPLICATES}, the AO truth pass's)")
    args = parser.parse_args()
    plane, points, normals, gbuffer, frame = plane_pixels(args.resolution)
    scene = frame.trace_scene
    expected = closed_form(points)

    def pooled(run):
        return pooled_stderr(run.stderr, run.samples, plane, gbuffer[names.POSITION], gbuffer[names.NORMAL], frame.scene.camera.eye)

    print(f"sphere-over-plane {args.resolution[0]}x{args.resolution[1]}: {len(points)} plane pixels, cosine AO, r = inf, {args.seeds} seeds")
    print(f"  {'':<22} {'':<20}   {'own error bar':>14}   {'pooled (reported)':>17}")
    print(f"  {'sampling':<22} {'bias (mean error)':<20} {'calib.':>6} {'in 3 sd':>7}   {'calib.':>6} {'in 3 sd':>7}   {'rays/px':>7}")
    common = dict(weighting="cosine", replicates=args.replicates)
    for tolerance in args.tolerances:
        runs = [adaptive_ambient_occlusion(scene, points, normals, tolerance=tolerance, max_samples=2048, seed=s, **common) for s in range(args.seeds)]
        row(f"adaptive, tol {tolerance:g}", runs, expected, pooled)
    for samples in args.fixed:
        runs = [ambient_occlusion(scene, points, normals, samples=samples, seed=s, **common) for s in range(args.seeds)]
        row(f"fixed {samples}", runs, expected, pooled)


if __name__ == "__main__":
    main()
