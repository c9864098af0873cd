"""Penumbra width: how far a soft shadow's visibility takes to rise from 10% to 90% across its edge.

For a shadow that is round about a centre c on a receiving plane (a sphere's
under an area light), :func:`penumbra_width` bins the visible fraction of
the plane's pixels near a line through c by distance r from c, and returns
the distance between the radii where the binned profile crosses 0.1 and 0.9.
The similar-triangles estimate of the full penumbra (0 to 100%) of a blocker
of radius rho at height h under a disk light of radius R at height H is
``2 R h / (H - h)`` (:func:`similar_triangles_width`): the 10-90% width is a
fixed share of it for one light shape, so widths that follow it grow in
proportion.
"""

import numpy as np

LOW, HIGH = 0.1, 0.9


def shadow_centre(light_position, blocker_centre, plane_height=0.0):
    """Where the line from the light's centre through the blocker's meets the plane y = plane_height."""
    light, blocker = np.asarray(light_position, float), np.asarray(blocker_centre, float)
    t = (light[1] - plane_height) / (light[1] - blocker[1])
    return light + t * (blocker - light)


def penumbra_width(visibility, positions, mask, centre, *, band=0.05, bin_size=0.01, reach=1.5):
    """10%-90% width of the profile of ``visibility`` (H, W) around ``centre`` on the plane through it.

    Pixels of ``mask`` within ``band`` of the x line through ``centre`` and
    ``reach`` of it are binned by their distance r; returns None if the
    profile never crosses both levels.
    """
    points = positions[mask].astype(np.float64)
    values = visibility[mask].astype(np.float64)
    near_line = np.abs(points[:, 2] - centre[2]) < band
    r = np.hypot(points[:, 0] - centre[0], points[:, 2] - centre[2])
    keep = near_line & (r < reach)
    if keep.sum() < 10:
        return None
    bins = np.floor(r[keep] / bin_size).astype(int)
    counts = np.bincount(bins)
    sums = np.bincount(bins, weights=values[keep])
    filled = counts > 0
    radius = (np.arange(len(counts)) + 0.5)[filled] * bin_size
    profile = np.maximum.accumulate(sums[filled] / counts[filled])  # visibility rises outward
    low, high = _crossing(radius, profile, LOW), _crossing(radius, profile, HIGH)
    return None if low is None or high is None else high - low


def _crossing(radius, profile, level):
    above = np.flatnonzero(profile >= level)
    if not len(above) or above[0] == 0:
        return None
    i = above[0]
    return float(np.interp(level, profile[i - 1 : i + 1], radius[i - 1 : i + 1]))


def similar_triangles_width(light_radius, light_height, blocker_height):
    """The full penumbra width 2 R h / (H - h) of a blocker at height h under a disk light of radius R at H."""
    return 2.0 * light_radius * blocker_height / (light_height - blocker_height)
