"""Rays that adaptive AO sampling saves: the same maximum standard error as a fixed count, on corner-room.

For every G-buffer point of the built-in scene ``corner-room`` the classic
AO (uniform, no falloff, r = 1) is estimated two ways:

- ``fixed``: ``reference.ambient_occlusion`` with the same N rays per point,
  N the smallest multiple of ``--batch`` whose largest per-point standard
  error is at most ``--tolerance`` (found by bisection below the binomial
  bound ``1 + 1/(4 tolerance^2)``; a count below it leaves some point above
  the tolerance);
- ``adaptive``: ``reference.adaptive_ambient_occlusion`` with that
  tolerance and ``max_samples = N``: each point is sampled in batches until
  its standard error is within the tolerance. Where it reaches N it has
  traced the very rays of ``fixed``, so its maximum error cannot exceed
  fixed's.

Printed: both ray counts, both maximum standard errors and the ratio
(goal: >= 3). Open and fully occluded points stop early; points where AO is
near 0.5 need as many rays as the fixed count gives every point.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from hybrid.scene.builtin import builtin_scene
from hybrid.pipeline.frame import Frame
from hybrid.raster.gbuffer import COVERAGE, NORMAL, POSITION, GBufferPass
from hybrid.pipeline.graph import run_pass
from hybrid.scene.source import parse_resolution
from reference import TraceScene, adaptive_ambient_occlusion, ambient_occlusion

SCENE = "corner-room"
RADIUS = 1.0
SEED = 0




def smallest_fixed_count(trace, points, normals, tolerance, batch, limit):
    """The smallest multiple of ``batch`` (<= limit) whose fixed-count estimate has max stderr <= tolerance."""
    def max_stderr(count):
        return ambient_occlusion(trace, points, normals, radius=RADIUS, samples=count, seed=SEED).stderr.max()

    # p (1 - p) <= 1/4, so n - 1 >= 1 / (4 tolerance^2) reaches it at every point.
    bound = math.ceil((1.0 / (4.0 * tolerance**2) + 1.0) / batch)
    if bound * batch > limit:
        raise SystemExit(f"the tolerance {tolerance} may need {bound * batch} rays per point; raise --limit")
    low, high = 1, bound  # in batches: high passes
    while low < high:
        middle = (low + high) // 2
        if max_stderr(middle * batch) <= tolerance:
            high = middle
        else:
            low = middle + 1
    return high * batch


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=parse_resolution, default=(256, 192), help="WxH of the G-buffer (default 256x192)")
    parser.add_argument("--tolerance", type=float, default=0.02, help="maximum standard error to reach (default 0.02)")
    parser.add_argument("--batch", type=int, default=32, help="adaptive batch, and the step of fixed counts (default 32)")
    parser.add_argument("--limit", type=int, default=4096, help="largest fixed count tried (default 4096)")
    args = parser.parse_args(argv)

    scene = builtin_scene(SCENE).with_resolution(*args.resolution)
    trace = TraceScene(*scene.triangles())
    gbuf = run_pass(GBufferPass(), Frame(scene), {})
    points, normals = gbuf[POSITION][gbuf[COVERAGE]], gbuf[NORMAL][gbuf[COVERAGE]]

    count = smallest_fixed_count(trace, points, normals, args.tolerance, args.batch, args.limit)
    start = time.perf_counter()
    fixed = ambient_occlusion(trace, points, normals, radius=RADIUS, samples=count, seed=SEED)
    fixed_s = time.perf_counter() - start
    start = time.perf_counter()
    adaptive = adaptive_ambient_occlusion(
        trace, points, normals, tolerance=args.tolerance, max_samples=count,
        min_samples=args.batch, batch=args.batch, radius=RADIUS, seed=SEED,
    )  # fmt: skip
    adaptive_s = time.perf_counter() - start

    print(f"scene {scene.name} {args.resolution[0]}x{args.resolution[1]}, {len(points)} points; classic AO "
          f"(uniform, r = {RADIUS:g}); target: max standard error <= {args.tolerance:g}")
    print(f"{'method':<10}{'rays/point':>12}{'rays':>12}{'max stderr':>12}{'mean AO':>9}{'s':>7}")
    for name, estimate, seconds in (("fixed", fixed, fixed_s), ("adaptive", adaptive, adaptive_s)):
        print(f"{name:<10}{estimate.samples.mean():>12.1f}{estimate.rays:>12}{estimate.stderr.max():>12.4f}"
              f"{estimate.ao.mean():>9.4f}{seconds:>7.2f}")
    ratio = fixed.rays / adaptive.rays
    reached = adaptive.stderr.max() <= args.tolerance
    share = np.mean(adaptive.samples == count)
    print(f"fixed N = {count} is the smallest multiple of {args.batch} that reaches the tolerance; "
          f"{share:.1%} of the points needed all {count} adaptively")
    print(f"rays fixed / adaptive = {ratio:.2f} (goal >= 3); adaptive reached the tolerance: {'yes' if reached else 'NO'}")
    return 0 if reached else 1


if __name__ == "__main__":
    sys.exit(main())
