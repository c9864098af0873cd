"""Same-plane screen neighbours: which of a pixel's four neighbours lie on its own plane.

Differences across a crease or a silhouette measure the geometry, not what
varies on one surface: the measured sampling-error metric d differentiates
texel coordinates only between same-plane neighbours
(:mod:`hybrid.compare.sampling_error`), and a caster seam is a jump in the
occluder's distance between them (:mod:`hybrid.compare.error_classes`).
Depends on the G-buffer alone, so an analysis computes it once
(:class:`SamePlanePass`).
"""

import numpy as np

from ..core import names
from ..core.graph import Accounting, Pass

# Neighbours count as the same plane when their normals agree this closely and
# their offset leaves the plane by at most this fraction of its length.
SAME_PLANE_COS = 0.9999
SAME_PLANE_TOLERANCE = 1e-3

#: A pixel's four screen neighbours as (axis, step): along x forward and back, then along y.
NEIGHBOURS = ((1, +1), (1, -1), (0, +1), (0, -1))


def same_plane_neighbours(positions, normals, coverage):
    """(4, H, W) bool: whether each of a pixel's :data:`NEIGHBOURS` is covered and lies on the pixel's plane."""
    return np.stack([_same_plane(positions, normals, coverage, axis, step) for axis, step in NEIGHBOURS])


def _same_plane(positions, normals, coverage, axis, step):
    """Whether the neighbour one pixel along ``axis`` is covered and on this pixel's plane: same normal, offset in the plane."""
    n_positions, n_normals, n_coverage = (np.roll(a, -step, axis=axis) for a in (positions, normals, coverage))
    offset = n_positions.astype(np.float64) - positions
    same_normal = np.einsum("...i,...i", n_normals, normals) > SAME_PLANE_COS
    off_plane = np.abs(np.einsum("...i,...i", offset, normals))
    in_plane = off_plane <= SAME_PLANE_TOLERANCE * np.linalg.norm(offset, axis=-1)
    ok = coverage & n_coverage & same_normal & in_plane
    edge = [slice(None)] * coverage.ndim
    edge[axis] = -1 if step > 0 else 0
    ok[tuple(edge)] = False  # np.roll wraps around the border
    return ok


class SamePlanePass(Pass):
    """``gbuffer.same_plane``: which screen neighbours of each pixel lie on its plane (for measured d and caster seams), once per analysis."""

    name = names.resource(names.GBUFFER, "same_plane")
    description = "the same-plane screen neighbours of each pixel, for measured d and caster seams"
    inputs = (names.POSITION, names.NORMAL, names.COVERAGE)
    outputs = (names.SAME_PLANE,)
    accounting = Accounting.SCENE

    def execute(self, frame, inputs):
        return {names.SAME_PLANE: same_plane_neighbours(*(inputs[name] for name in self.inputs))}
