"""Light-space projections for shadow maps, fitted to what the camera sees.

A directional light gets an orthographic box whose cross-section is the
tightest square around the receivers' light-space footprint (the G-buffer
points) and whose depth range spans the whole scene, so every caster between
the light and a receiver is inside. A spot light gets a perspective frustum
with the spot's cone angle. :class:`LightFrustum` also knows the world size
of one texel at a point, which the depth bias and the metric d both need.
"""

from dataclasses import dataclass

import numpy as np

from .transforms import any_up, look_at, normalize, orthographic, perspective, transform_points

# Widen the fitted box by this fraction of its width on each side, so that
# receivers on the border still have a texel neighbour for filtering.
FIT_MARGIN = 0.01
# The spot frustum's near plane, as a fraction of the distance to the farthest geometry.
SPOT_NEAR_FRACTION = 1e-3


@dataclass(frozen=True)
class LightFrustum:
    """The view and projection of a shadow map, and its texel geometry."""

    view: np.ndarray
    projection: np.ndarray
    orthographic: bool
    texel_angle: float  # perspective: 2*tan(fov/2)/R at unit distance on the axis; ortho: unused
    texel_size: float  # ortho: world width of one texel; perspective: unused
    size: int

    def texel_world_size(self, points):
        """World size of one texel at ``points`` (N, 3), perpendicular to the light's rays.

        For a perspective map this is the square root of the texel's solid
        angle times the distance, d_s * r_s of Stamminger & Drettakis.
        """
        if self.orthographic:
            return np.full(len(points), self.texel_size)
        view_points = transform_points(self.view, points)
        distance = np.linalg.norm(view_points, axis=1)
        cos_off_axis = -view_points[:, 2] / distance
        return self.texel_angle * cos_off_axis**1.5 * distance

    def texel_coordinates(self, points):
        """Continuous texel coordinates (u, v) of ``points`` (N, 3) in the map, float64."""
        view_points = np.concatenate([transform_points(self.view, points), np.ones((len(points), 1))], axis=1)
        clip = view_points @ self.projection.T
        ndc = clip[:, :2] / clip[:, 3:4]
        return (ndc * 0.5 + 0.5) * self.size


def box_corners(bounds):
    """The 8 corners (8, 3) of an axis-aligned box given as (min, max)."""
    lo, hi = bounds
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def fit_directional(direction, receivers, scene_bounds, size):
    """Orthographic frustum of a directional light, tight around ``receivers`` (N, 3)."""
    direction = normalize(direction)
    lo, hi = scene_bounds
    corners = box_corners(scene_bounds)
    center = (lo + hi) / 2.0
    radius = max(np.linalg.norm(hi - lo) / 2.0, 1e-6)
    view = look_at(center - direction * 2.0 * radius, center, any_up(direction))
    footprint = transform_points(view, receivers if len(receivers) else corners)[:, :2]
    f_lo, f_hi = footprint.min(axis=0), footprint.max(axis=0)
    half = max((f_hi - f_lo).max() / 2.0, 1e-6 * radius) * (1.0 + 2.0 * FIT_MARGIN)
    mid = (f_lo + f_hi) / 2.0
    depths = -transform_points(view, corners)[:, 2]
    near, far = depths.min() * 0.99, depths.max() * 1.01
    projection = orthographic(mid[0] - half, mid[0] + half, mid[1] - half, mid[1] + half, near, far)
    return LightFrustum(view, projection, True, 0.0, 2.0 * half / size, size)


def fit_spot(position, axis, fov, scene_bounds, size):
    """Perspective frustum of a spot light with full cone angle ``fov`` degrees."""
    corners = box_corners(scene_bounds)
    far = max(np.linalg.norm(corners - position, axis=1).max(), 1e-6)
    view = look_at(position, position + axis, any_up(axis))
    projection = perspective(fov, 1.0, far * SPOT_NEAR_FRACTION, far)
    return LightFrustum(view, projection, False, 2.0 * np.tan(np.radians(fov) / 2.0) / size, 0.0, size)


def fit_light(light, receivers, scene_bounds, size):
    """The shadow-map frustum for ``light``: orthographic for directional, perspective for spot."""
    if light.kind == "directional":
        return fit_directional(light.direction, receivers, scene_bounds, size)
    if light.kind == "spot":
        return fit_spot(light.position, light.axis, light.fov, scene_bounds, size)
    raise ValueError(f"no single shadow-map frustum for a {light.kind} light")
