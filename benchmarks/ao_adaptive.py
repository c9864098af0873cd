"""Rays that adaptive AO sampling saves, at equal *true* error, on corner-room.

For every G-buffer point of ``corner-room`` the classic AO (uniform, no
falloff, r = 1) is estimated:

- ``reference``: a fixed ``--reference`` rays per point (another seed), the
  stand-in for the exact AO; its own variance (mean squared error bar) is
  taken out of every error below, so the errors are those against the
  exact AO, not against the reference's noise;
- ``adaptive``: ``reference.adaptive_ambient_occlusion`` at ``--tolerance``
  (the pilot's rays included in its count);
- ``fixed N``: ``reference.ambient_occlusion`` with N rays per point, N = 32,
  64, ... up to the reference.

Printed: each estimate's rays per point and RMS true error; then the fixed
count that matches adaptive's RMS true error (log-interpolated between the
two counts around it) and the ratio of rays, fixed / adaptive: the saving
at equal true error, pilot included. Then the error bar's calibration (RMS
true error / RMS reported error) apart where the rays disagree (the
replicates' spread; exits non-zero outside 0.8-1.25) and where all agree
(the Laplace bound ~1/n: an upper bound, which open points never reach).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from hybrid.pipeline.frame import Frame
from hybrid.core.graph import run_pass
from hybrid.raster.gbuffer import COVERAGE, NORMAL, POSITION, GBufferPass
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.source import parse_resolution
from reference import TraceScene, adaptive_ambient_occlusion, ambient_occlusion

SCENE = "corner-room"
RADIUS = 1.0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(256, 192), help="WxH of the G-buffer (default 256x192)")
    parser.add_argument("--tolerance", type=float, default=0.02, help="the adaptive mode's tolerance (default 0.02)")
    parser.add_argument("--reference", type=int, default=4096, help="rays per point of the reference (default 4096)")
    args = parser.parse_args(argv)

    scene = builtin_scene(SCENE).with_resolution(*args.resolution)
    trace = TraceScene(*scene.triangles())
    gbuf = run_pass(GBufferPass(), Frame(scene), {})
    points, normals = gbuf[POSITION][gbuf[COVERAGE]], gbuf[NORMAL][gbuf[COVERAGE]]
    reference = ambient_occlusion(trace, points, normals, radius=RADIUS, samples=args.reference, seed=99)
    noise = np.mean(reference.stderr**2)

    def true_rms(estimate):
        """RMS error against the exact AO: the reference's own variance taken out."""
        return float(np.sqrt(max(np.mean((estimate.ao - reference.ao) ** 2) - noise, 0.0)))

    adaptive = adaptive_ambient_occlusion(trace, points, normals, tolerance=args.tolerance, max_samples=2048, radius=RADIUS, seed=0)
    counts = [n for n in (32, 64, 128, 256, 512, 1024, 2048) if n < args.reference]
    fixed = {n: true_rms(ambient_occlusion(trace, points, normals, radius=RADIUS, samples=n, seed=0)) for n in counts}

    print(f"scene {scene.name} {args.resolution[0]}x{args.resolution[1]}, {len(points)} points; classic AO (uniform, r = {RADIUS:g})")
    print(f"reference: {args.reference} rays per point, RMS error bar {np.sqrt(noise):.5f} (taken out below)")
    print(f"{'estimate':<24}{'rays/point':>12}{'RMS true error':>16}")
    target = true_rms(adaptive)
    rays = adaptive.rays / len(points)
    print(f"{'adaptive, tol ' + format(args.tolerance, 'g'):<24}{rays:>12.1f}{target:>16.5f}")
    for n, error in fixed.items():
        print(f"{'fixed ' + str(n):<24}{n:>12}{error:>16.5f}")
    matched = _matching_count(fixed, target)
    if matched is None:
        print("no fixed count in the table reaches adaptive's true error")
    else:
        print(f"fixed count at adaptive's true error: {matched:.0f} rays/point; fixed / adaptive = {matched / rays:.2f}x rays")
    # Where every ray agreed the error bar is the Laplace bound (~1/n), an upper bound that
    # truly open points (error 0) do not reach; elsewhere it is the replicates' spread.
    agreeing = (adaptive.ao == 0.0) | (adaptive.ao == 1.0)
    for label, where in (("rays disagree", ~agreeing), ("all rays agree", agreeing)):
        error = np.mean((adaptive.ao[where] - reference.ao[where]) ** 2) - np.mean(reference.stderr[where] ** 2)
        reported = np.sqrt(np.mean(adaptive.stderr[where] ** 2))
        print(f"  {label:<15} {where.mean():6.1%} of points: RMS true error / RMS reported = {np.sqrt(max(error, 0.0)) / reported:.3f}")
    calibration = np.sqrt(max(np.mean((adaptive.ao - reference.ao)[~agreeing] ** 2) - np.mean(reference.stderr[~agreeing] ** 2), 0.0))
    calibration /= np.sqrt(np.mean(adaptive.stderr[~agreeing] ** 2))
    return 0 if 0.8 <= calibration <= 1.25 else 1


def _matching_count(fixed, target):
    """The count whose RMS error equals ``target``, log-log interpolated between the table's neighbours."""
    items = sorted(fixed.items())
    for (n0, e0), (n1, e1) in zip(items, items[1:]):
        if e0 >= target >= e1 and e0 > e1 > 0:
            slope = np.log(n1 / n0) / np.log(e1 / e0)
            return n0 * (target / e0) ** slope
    return None


if __name__ == "__main__":
    sys.exit(main())
