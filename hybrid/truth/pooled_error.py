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
    """Error bars: the RMS of ``stderr`` over each traced pixel's same-count, same-surface 3x3 neighbours.

    Parameters
    ----------
    stderr : (N,) or (K, N) the traced pixels' own standard errors; K error
        bars of the same pixels (several AO definitions, a light's
        visibility and irradiance) share one neighbourhood, found once.
    samples : (N,) each traced pixel's ray count.
    traced : (H, W) bool, the N pixels traced (in row-major order).
    positions, normals : (H, W, 3) the G-buffer.
    eye : (3,) the camera position.

    Returns the pooled error bars, shaped as ``stderr``.
    """
    coverage = np.asarray(traced, dtype=bool)
    neighbourhood = _same_surface(samples, coverage, positions, normals, eye)
    count = sum(same for _, same in neighbourhood)[coverage]
    errors = np.asarray(stderr, dtype=np.float64)
    # K rows of N, spelled out: reshape(-1, N) cannot infer K where no pixel was traced (N = 0)
    pooled = np.empty((int(np.prod(errors.shape[:-1])), errors.shape[-1]))
    for k, own in enumerate(errors.reshape(pooled.shape)):
        variance = np.zeros(coverage.shape)
        variance[coverage] = own**2
        total = sum(np.where(same, _shifted(variance, *step), 0.0) for step, same in neighbourhood)
        pooled[k] = np.sqrt(total[coverage] / count)
    return pooled.reshape(errors.shape)


def _same_surface(samples, coverage, positions, normals, eye):
    """[((dy, dx), same)] over the 3x3 window: where the pixel (dy, dx) away was traced with the same count on the same surface."""
    counts = np.zeros(coverage.shape)
    counts[coverage] = samples
    positions = np.asarray(positions, dtype=np.float64)
    reach = SAME_SURFACE_REACH * np.linalg.norm(positions - eye, axis=-1)
    out = []
    for step in ((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)):
        same = coverage & _shifted(coverage, *step) & (_shifted(counts, *step) == counts)
        same &= np.einsum("...i,...i", _shifted(normals, *step), normals) > SAME_SURFACE_COS
        same &= np.linalg.norm(_shifted(positions, *step) - positions, axis=-1) <= reach
        out.append((step, same))
    return out


def _shifted(image, dy, dx):
    """``image`` moved so that pixel (y, x) holds (y + dy, x + dx); zeros (False) past the border."""
    out = np.zeros_like(image)
    height, width = image.shape[:2]
    target = (slice(max(0, -dy), height - max(0, dy)), slice(max(0, -dx), width - max(0, dx)))
    source = (slice(max(0, dy), height - max(0, -dy)), slice(max(0, dx), width - max(0, -dx)))
    out[target] = image[source]
    return out
