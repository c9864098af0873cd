"""Penumbra width: how far a soft shadow's visibility takes to rise from 10% to 90% across its edge.

For a shadow that is round about a centre c on a receiving plane (a sphere's
under an area light), :func:`penumbra_width` bins the visible fraction of
the plane's pixels near a line through c by distance r from c, and returns
the distance between the radii where the binned profile crosses 0.1 and 0.9.
The similar-triangles estimate of the full penumbra (0 to 100%) of a blocker
of radius rho at height h under a disk light of radius R at height H is
``2 R h / (H - h)`` (:func:`similar_triangles_width`). Across a straight
edge the visible part of a disk is a circular segment, so the 10-90% width
is the share :func:`disk_ramp_share` (0.687) of the full one: the
prediction of the 10-90% width is their product.

:class:`PenumbraPass` measures it for every :class:`~hybrid.scene.model.PenumbraProbe`
of a scene, for the truth and for each soft-shadow technique; the report
plots the widths against the prediction.

The lengths the measurement takes (the strip along the centre line, the
bins, how far out it looks, how near the plane a pixel must lie) are
shares of the probe's own length, the light's height H above the plane,
so that a scene scaled by any factor gives the same widths in its units:
fixed in world units (0.05, 0.01, 1.5, 1e-3) they found no profile once
a scene was scaled by 1e-4 or 1e4. The shares are those world lengths
on the scene they were chosen for (spheres-under-area-light, H = 8), so
its widths are unchanged.
"""

import math

import numpy as np

from ..core import names
from ..core.graph import METRICS, Accounting, Pass

LOW, HIGH = 0.1, 0.9

# The measurement's lengths, as shares of the light's height above the probe's plane (module docstring).
BAND = 0.05 / 8.0  # half the strip's width about the line through the shadow's centre
BIN = 0.01 / 8.0  # the profile's step in r
REACH = 1.5 / 8.0  # how far from the centre the profile reaches (short of the next shadow)
ON_PLANE = 1e-3 / 8.0  # how near the plane a receiver lies


def shadow_centre(light_position, blocker_centre, plane_height=0.0):
    """Where the line from the light's centre through the blocker's meets the plane y = plane_height."""
    light, blocker = np.asarray(light_position, float), np.asarray(blocker_centre, float)
    t = (light[1] - plane_height) / (light[1] - blocker[1])
    return light + t * (blocker - light)


def penumbra_width(visibility, positions, mask, centre, scale):
    """10%-90% width of the profile of ``visibility`` (H, W) around ``centre`` on the plane through it.

    Pixels of ``mask`` within :data:`BAND` ``scale`` of the x line through
    ``centre`` and :data:`REACH` ``scale`` of it are binned by their
    distance r, in steps of :data:`BIN` ``scale``; returns None if the
    profile never crosses both levels.
    """
    band, bin_size, reach = BAND * scale, BIN * scale, REACH * scale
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


def disk_ramp_share(low=LOW, high=HIGH):
    """The ``low``-``high`` width of a disk light's visibility ramp across a straight edge, as a share of the full (0-100%) width.

    With the edge a distance s (in radii, 0 to 2) into the disk, the visible
    fraction is the circular segment's share of the disk,
    ``(acos(1 - s) - (1 - s) sqrt(2s - s^2)) / pi``; inverted by bisection.
    """
    def segment(s):
        return (math.acos(1.0 - s) - (1.0 - s) * math.sqrt(max(2.0 * s - s * s, 0.0))) / math.pi

    def depth(level):
        lo, hi = 0.0, 2.0
        for _ in range(60):
            mid = (lo + hi) / 2.0
            lo, hi = (mid, hi) if segment(mid) < level else (lo, mid)
        return (lo + hi) / 2.0

    return (depth(high) - depth(low)) / 2.0


def predicted_width(light, probe):
    """The similar-triangles 10-90% penumbra width of ``probe``'s blocker under disk ``light``."""
    height = light.position[1] - probe.plane
    return disk_ramp_share() * similar_triangles_width(light.size[0], height, probe.blocker[1] - probe.plane)


class PenumbraPass(Pass):
    """The 10-90% penumbra width of every probe of one light, from one producer's visibility (or the truth's).

    Metrics: ``penumbra_width`` (world units, one per probe, null where the
    ramp never crosses both levels), ``penumbra_predicted`` and
    ``penumbra_blocker_height``. Scene-only for the truth.
    """

    def __init__(self, result_key, visibility, light, probes):
        self.light, self.probes = light, probes
        self.name = f"{result_key}.penumbra"
        self.result = result_key
        self.accounting = Accounting.SCENE if names.is_truth(result_key) else Accounting.ANALYSIS
        self.description = f"10-90% penumbra widths of {len(probes)} round blockers under '{light.name}'"
        self.derived = tuple(sorted({_bands(light.position[1] - probe.plane) for probe in probes}))
        self.inputs = (visibility, names.POSITION, names.COVERAGE)
        self.outputs = (self.name,)  # the widths, planned for the metrics (GraphBuilder.measure)

    def execute(self, frame, inputs):
        visibility, positions, coverage = (inputs[name] for name in self.inputs)
        widths, predicted, heights = [], [], []
        for probe in self.probes:
            scale = self.light.position[1] - probe.plane  # the probe's length: the light's height above its plane
            on_plane = coverage & (np.abs(positions[..., 1] - probe.plane) < ON_PLANE * scale)
            centre = shadow_centre(self.light.position, probe.blocker, probe.plane)
            widths.append(penumbra_width(visibility, positions, on_plane, centre, scale))
            predicted.append(predicted_width(self.light, probe))
            heights.append(float(probe.blocker[1] - probe.plane))
        metrics = {"penumbra_width": widths, "penumbra_predicted": predicted, "penumbra_blocker_height": heights}
        return {self.name: widths, METRICS: metrics}


def _bands(height):
    """The measurement's lengths for a light ``height`` above the probe's plane, in words (PenumbraPass.derived)."""
    lengths = ", ".join(f"{what} {share * height:.3g}" for what, share in (("strip half-width", BAND), ("bin", BIN), ("reach", REACH), ("on-plane tolerance", ON_PLANE)))
    return f"profile lengths {lengths}: shares of the light's height {height:.3g} above the probe's plane"


def request_penumbrae(result_key, visibility, light_name, graph):
    """Measure the penumbrae of ``light_name``'s probes (if the scene has any) from ``visibility``, once per result."""
    probes = tuple(probe for probe in graph.scene.penumbra_probes if probe.light == light_name)
    if probes:
        light = graph.scene.light(light_name)
        penumbra = PenumbraPass(result_key, visibility, light, probes)
        graph.once(("penumbra", result_key), lambda: [penumbra])
        graph.measure(*penumbra.outputs)
