"""Error bars pooled over neighbouring pixels: a sampled truth's standard error with the tails of a normal.

A pixel's standard error from its own ``REPLICATES`` = 16 replicates
(:mod:`reference.replicates`) is right on average but is itself a noisy
estimate, and one correlated with the pixel's error: where the rays happen
to miss a small occluder more often than its share, the estimate is too
high *and* its spread too small. Measured on ``sphere-over-plane`` against
the closed form (256x256, cosine AO), 1.1-1.4% of pixels fell outside 3 of
their own error bars, where a normal error leaves 0.27%.

Neighbouring pixels on the same surface traced with the same count have
nearly the same variance but independent replicates. So the error bar of a
pixel is the root mean square of the standard errors in its 3x3 window,
over the neighbours that share its sample count and its surface (normals
within ``SAME_SURFACE_COS``, positions within ``SAME_SURFACE_REACH`` of the
eye distance); a pixel with no such neighbour keeps its own. Pooled this
way (same command) the share within 3 error bars rose to 99.5-99.7% at
fixed counts and at tolerances 0.01 and 0.03, and actual RMS error over
reported RMS error stayed 1.00, 0.97 and 1.00.

The estimate itself is untouched, and so is its ``spread`` (what removing
the truth's noise from a squared error needs: there the pixel's own,
unbiased variance is the right one).
"""

import numpy as np

#: Neighbours pool their error bars only where their normals agree this closely...
SAME_SURFACE_COS = 0.95
#: ...and they lie within this fraction of the eye distance of each other.
SAME_SURFACE_REACH = 0.05


def pooled_stderr(stderr, samples, traced, positions, normals, eye):
    """(N,) error bars: the RMS of ``stderr`` over each traced pixel's same-count, same-surface 3x3 neighbours.

    Parameters
    ----------
    stderr, samples : (N,) each traced pixel's own standard error and ray count.
    traced : (H, W) bool, the N pixels traced (in row-major order).
    positions, normals : (H, W, 3) the G-buffer.
    eye : (3,) the camera position.
    """
    coverage = np.asarray(traced, dtype=bool)
    variance, counts = np.zeros(coverage.shape), np.zeros(coverage.shape)
    variance[coverage], counts[coverage] = np.asarray(stderr, dtype=np.float64) ** 2, samples
    positions = np.asarray(positions, dtype=np.float64)
    reach = SAME_SURFACE_REACH * np.linalg.norm(positions - eye, axis=-1)
    total, count = np.zeros_like(variance), np.zeros_like(variance)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            shift = (lambda a: _shifted(a, dy, dx))
            same = coverage & shift(coverage) & (shift(counts) == counts)
            same &= np.einsum("...i,...i", shift(normals), normals) > SAME_SURFACE_COS
            same &= np.linalg.norm(shift(positions) - positions, axis=-1) <= reach
            total += np.where(same, shift(variance), 0.0)
            count += same
    return np.sqrt(total[coverage] / count[coverage])


def _shifted(image, dy, dx):
    """``image`` moved so that pixel (y, x) holds (y + dy, x + dx); zeros (False) past the border."""
    out = np.zeros_like(image)
    height, width = image.shape[:2]
    target = (slice(max(0, -dy), height - max(0, dy)), slice(max(0, -dx), width - max(0, dx)))
    source = (slice(max(0, dy), height - max(0, -dy)), slice(max(0, dx), width - max(0, -dx)))
    out[target] = image[source]
    return out
