"""Light-space perspective shadow maps (Wimmer, Scherzer, Purgathofer, "Light Space
Perspective Shadow Maps", EGSR 2004).

A uniform map of a directional light spends as many texels on a far receiver
as on a near one, so near the eye one texel covers many pixels (the
perspective factor of d). LiSPSM keeps the light's orthographic projection
but first applies a perspective transformation along the *view direction
projected into the light's image plane*: texels concentrate near the eye.
Light rays stay parallel under that warp (the perspective's axis is
perpendicular to them), so the map is still one orthographic view of a
warped scene, and the depth compare is unchanged.

The warp's near distance is Wimmer's optimum for an even error distribution,

    n_opt = (z_n + sqrt(z_n * z_f)) / sin(gamma),

with z_n, z_f the eye depths of the nearest and farthest receiver and gamma
the angle between view and light directions. As gamma -> 0 the warp fades
out; below :data:`MIN_SIN_GAMMA` the uniform map is used (as in the paper's
limit).
"""

import numpy as np

from ...raster.light_space import FIT_MARGIN, LightFrustum, box_corners, directional_view, fit_directional
from ...scene.transforms import normalize, transform_points

# Below this sin(gamma) (light within ~3 degrees of the view direction) the warp
# would need n -> inf; the map falls back to the uniform fit.
MIN_SIN_GAMMA = 0.05


def fit_lispsm(direction, camera, receivers, scene_bounds, size):
    """Warped frustum of a directional light, tight around ``receivers`` (N, 3)."""
    to_light = -normalize(direction)
    view_dir = camera.forward
    sin_gamma = np.linalg.norm(np.cross(view_dir, to_light))
    if sin_gamma < MIN_SIN_GAMMA or len(receivers) == 0:
        return fit_directional(direction, receivers, scene_bounds, size)
    up = normalize(view_dir - (view_dir @ to_light) * to_light)  # the warp axis, in the light's image plane
    view = directional_view(direction, scene_bounds, up=up)
    light_points = transform_points(view, receivers)
    y0, y1 = light_points[:, 1].min(), light_points[:, 1].max()
    margin = FIT_MARGIN * max(y1 - y0, 1e-9)
    y0, y1 = y0 - margin, y1 + margin
    near = optimal_near(camera, receivers, sin_gamma)
    eye_x = transform_points(view, camera.eye[None])[0, 0]
    warp = _warp_matrix(center=(eye_x, y0 - near, 0.0), near=near, far=near + (y1 - y0))
    caster_z = transform_points(view, box_corners(scene_bounds))[:, 2]
    fit = _fit_matrix(warp, light_points, caster_z.max(), near, near + (y1 - y0))
    return LightFrustum(view, fit @ warp, size)


def optimal_near(camera, receivers, sin_gamma):
    """n_opt of Wimmer et al. from the receivers' eye-depth range."""
    depths = (receivers - camera.eye) @ camera.forward
    z_n = max(depths.min(), camera.near)
    z_f = max(depths.max(), z_n)
    return (z_n + np.sqrt(z_n * z_f)) / sin_gamma


def _warp_matrix(center, near, far):
    """Perspective along light-view +y from ``center``: y in [near, far] -> NDC v in [-1, 1].

    clip = (X, a*Y + b, -Z, Y) for (X, Y, Z) = point - center: light rays
    (constant X, Y) stay parallel, and NDC depth -Z/Y keeps their order.
    """
    a = (far + near) / (far - near)
    b = -2.0 * far * near / (far - near)
    shape = np.array([[1.0, 0, 0, 0], [0, a, 0, b], [0, 0, -1.0, 0], [0, 1.0, 0, 0]])
    translate = np.eye(4)
    translate[:3, 3] = -np.asarray(center)
    return shape @ translate


def _fit_matrix(warp, light_points, caster_z_max, near, far):
    """Scale and offset NDC x and depth so the receivers (x) and every caster (depth) fit in [-1, 1]."""
    clip = np.concatenate([light_points, np.ones((len(light_points), 1))], axis=1) @ warp.T
    ndc_x = clip[:, 0] / clip[:, 3]
    x_lo, x_hi = ndc_x.min(), ndc_x.max()
    half_x = max((x_hi - x_lo) / 2.0, 1e-12) * (1.0 + 2.0 * FIT_MARGIN)
    # depth -Z/Y over receivers' Z up to the highest caster, for Y anywhere in [near, far]
    z_values = np.array([light_points[:, 2].min(), caster_z_max])
    depth = np.concatenate([-z_values / near, -z_values / far])
    d_lo, d_hi = depth.min(), depth.max()
    pad = 0.01 * (d_hi - d_lo) + 1e-12
    d_lo, d_hi = d_lo - pad, d_hi + pad
    fit = np.eye(4)
    fit[0, 0], fit[0, 3] = 1.0 / half_x, -(x_lo + x_hi) / 2.0 / half_x
    fit[2, 2], fit[2, 3] = 2.0 / (d_hi - d_lo), -(d_hi + d_lo) / (d_hi - d_lo)
    return fit
