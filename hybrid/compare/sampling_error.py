"""The sampling-error metric d of Stamminger & Drettakis, analytic and measured, per pixel.

    d = d_s * r_s * cos(beta) / (r_i * cos(alpha)) / theta_i

is the size, in screen pixels, of one shadow-map texel projected onto the
receiver and seen from the eye (M. Stamminger, G. Drettakis, "Perspective
Shadow Maps", SIGGRAPH 2002, sec. 3). d > 1 means a texel covers more than a
pixel: undersampling, visible aliasing. It factors into the *perspective*
factor d_s*r_s/(r_i*theta_i) and the *projective* factor cos(beta)/cos(alpha).

Two refinements make the formula exact per pixel rather than on the axis:
theta_i is the square root of each pixel's own solid angle (smaller off
axis), and d_s*r_s is the square root of the texel's solid angle times its
distance, which :meth:`hybrid.raster.light_space.LightFrustum.texel_world_size`
measures from the map's projection Jacobian. With that local texel size the
formula holds for split and warped maps as well as for uniform ones.

The *measured* d comes from the shadow-map texel coordinates that the lookup
wrote for each pixel. Their screen-space Jacobian J = d(texel)/d(pixel), from
differences between neighbours on the same plane (exact for the projective
maps a plane undergoes, see :func:`_derivative`), gives the area of
one texel's footprint on screen, 1/|det J| pixels^2. On a planar receiver
that area is exactly d_perspective * d in every configuration (the paper's
1D formula is a 2D-plane analysis; the footprint area is its orientation-free
3D counterpart), so

    d_measured = 1 / (|det J| * d_perspective)

checks the map's real projection, fitting and texel size against the
analytic d without assuming them.
"""

import numpy as np

from .. import names
from ..pipeline.graph import METRICS, Pass
from .error_classes import FALSE_LIGHT_BIAS, FALSE_LIGHT_EDGE, FALSE_SHADOW_BIAS, FALSE_SHADOW_EDGE

# Where cos(alpha) is at most this, the light grazes or is behind the surface:
# d is +inf and the pixel is masked out of statistics.
GRAZING_COS = 1e-3
# Neighbours count as the same plane when their normals agree this closely and
# their offset leaves the plane by at most this fraction of its length.
SAME_PLANE_COS = 0.9999
SAME_PLANE_TOLERANCE = 1e-3


def analytic_d(points, normals, eye, pixel_angle, to_light, texel_world):
    """d and its two factors for (N,) receivers.

    Parameters
    ----------
    points, normals : (N, 3) receiver positions and unit normals (toward the eye).
    eye : (3,) camera position.
    pixel_angle : (N,) theta_i, the angular size of each receiver's pixel.
    to_light : (N, 3) unit vectors toward the light.
    texel_world : (N,) d_s * r_s, world size of one texel at each receiver.

    Returns
    -------
    dict of (N,) float64 arrays ``d``, ``perspective``, ``projective`` and
    the boolean ``valid`` (cos(alpha) > GRAZING_COS); d and projective are
    +inf where not valid, never NaN.
    """
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    to_eye = eye - points
    r_i = np.linalg.norm(to_eye, axis=1)
    cos_beta = np.einsum("ij,ij->i", normals, to_eye) / r_i
    cos_alpha = np.einsum("ij,ij->i", normals, to_light)
    valid = cos_alpha > GRAZING_COS
    perspective = texel_world / (r_i * pixel_angle)
    projective = np.full(len(points), np.inf)
    projective[valid] = cos_beta[valid] / cos_alpha[valid]
    return {"d": perspective * projective, "perspective": perspective, "projective": projective, "valid": valid}


def measured_d(texel, positions, normals, receivers, perspective, *, labels=None):
    """d from the screen-space Jacobian of the texel coordinates, (H, W).

    Parameters
    ----------
    texel : (H, W, 2) shadow-map texel coordinates of each pixel's receiver.
    positions, normals : (H, W, 3) G-buffer.
    receivers : (H, W) bool, pixels that hold a receiver.
    perspective : (H, W) the analytic perspective factor (any value off receivers).
    labels : (H, W), optional: which map each pixel used (parallel splits);
        neighbours in another map are not differenced.

    Returns
    -------
    (d_measured, valid): d_measured is +inf where a pixel lacks a same-plane
    neighbour on either side along a screen axis (and there valid is False).
    """
    texel = np.asarray(texel, dtype=np.float64)
    labels = np.zeros(receivers.shape) if labels is None else labels
    du_dx, ok_x = _derivative(texel, positions, normals, receivers, labels, axis=1)
    du_dy, ok_y = _derivative(texel, positions, normals, receivers, labels, axis=0)
    det = np.abs(du_dx[..., 0] * du_dy[..., 1] - du_dx[..., 1] * du_dy[..., 0])
    valid = receivers & ok_x & ok_y & (det > 0) & np.isfinite(perspective) & (perspective > 0)
    d = np.full(receivers.shape, np.inf)
    d[valid] = 1.0 / (det[valid] * perspective[valid])
    return d, valid


def _derivative(values, positions, normals, receivers, labels, axis):
    """Derivative of ``values`` along a screen axis from the pixel and its same-plane neighbours.

    On a plane, texel coordinates are a projective function of the pixel
    position, and along one pixel row each is a Moebius map x -> (ax+b)/(cx+d).
    For such a map the harmonic mean of the forward and backward differences,
    2fb/(f+b), is its exact derivative (a central difference is off by
    c^2/((cx+d)^2 - c^2), e.g. 30% near the horizon of a ground plane). Where
    f and b differ in sign (the component is ~0) the central difference is
    used. A pixel without a same-plane neighbour on both sides is not
    measured: a one-sided difference can be off by 100% where the view grazes.
    """
    forward, ok_forward = _neighbour(values, positions, normals, receivers, labels, axis, +1)
    backward, ok_backward = _neighbour(values, positions, normals, receivers, labels, axis, -1)
    f, b = forward - values, values - backward
    with np.errstate(divide="ignore", invalid="ignore"):
        derivative = np.where(f * b > 0, 2.0 * f * b / (f + b), (f + b) / 2.0)
    return derivative, ok_forward & ok_backward


def _neighbour(values, positions, normals, receivers, labels, axis, step):
    """The neighbour's values one pixel along ``axis``, and whether it lies on this pixel's plane and map."""
    shifted = [np.roll(a, -step, axis=axis) for a in (values, positions, normals, receivers, labels)]
    n_values, n_positions, n_normals, n_receivers, n_labels = shifted
    offset = n_positions.astype(np.float64) - positions
    same_normal = np.einsum("...i,...i", n_normals, normals) > SAME_PLANE_COS
    off_plane = np.abs(np.einsum("...i,...i", offset, normals))
    in_plane = off_plane <= SAME_PLANE_TOLERANCE * np.linalg.norm(offset, axis=-1)
    ok = receivers & n_receivers & same_normal & in_plane & (n_labels == labels)
    edge = [slice(None)] * receivers.ndim
    edge[axis] = -1 if step > 0 else 0
    ok[tuple(edge)] = False  # np.roll wraps around the border
    return n_values, ok


class SamplingErrorPass(Pass):
    """d per pixel with its split's texel size (analytic, with both factors, and measured), and what d explains.

    Attached to every :class:`~hybrid.results.HardShadow` result written with
    ``texels=True``: its ``map`` resource gives each split's texel size in the
    world, ``texel`` and ``split`` the lookup's texel coordinates and map.
    """

    # d_valid: the receivers counted in d's statistics (light not grazing).
    WHAT = ("d", "d_perspective", "d_projective", "d_measured", "d_valid")

    def __init__(self, result, light):
        self.light = light
        self.name = result.resource("sampling_error")
        self.result = result.key
        self.description = "the sampling-error metric d (Stamminger & Drettakis), analytic and measured"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name)) + tuple(
            result.resource(what) for what in ("map", "texel", "split", "error_class")
        ) + (names.PRIMARY_AGREEMENT,)
        self.outputs = tuple(result.resource(what) for what in self.WHAT)

    def execute(self, frame, inputs):
        positions, normals, receivers = (inputs[name] for name in self.inputs[:3])
        mask = receivers & inputs[names.PRIMARY_AGREEMENT]  # as the error classes: where the G-buffer is confirmed
        maps, texel, split = (inputs[name] for name in self.inputs[3:6])
        d, perspective, projective, valid = self._analytic(frame.scene.camera, positions, normals, mask, maps, split)
        d_meas, _ = measured_d(texel, positions, normals, mask, perspective, labels=split)
        layers = dict(zip(self.outputs, (d, perspective, projective, d_meas)))
        layers = {key: value.astype(np.float32) for key, value in layers.items()}
        metrics = {
            **_d_statistics("d", d[valid]),
            **_d_statistics("d_measured", d_meas[valid & np.isfinite(d_meas)]),
            **_agreement(d, d_meas, valid),
            "d_masked": float(1 - valid[mask].mean()) if mask.any() else 0.0,
            **explained_by_d(inputs[self.inputs[6]], d, perspective, projective, valid),
        }
        return {**layers, self.outputs[4]: valid, METRICS: metrics}

    def _analytic(self, camera, positions, normals, mask, maps, split):
        points = positions[mask].astype(np.float64)
        to_light = self.light.to_light(points)
        texel_world = np.empty(len(points))
        labels = split[mask].astype(np.int64)
        for index, frustum in enumerate(maps.frusta):
            chosen = labels == index
            texel_world[chosen] = frustum.texel_world_size(points[chosen], to_light[chosen])
        analytic = analytic_d(points, normals[mask], camera.eye, camera.pixel_angle()[mask], to_light, texel_world)
        layers = []
        for what in ("d", "perspective", "projective"):
            layer = np.full(mask.shape, np.inf)
            layer[mask] = analytic[what]
            layers.append(layer)
        valid = np.zeros(mask.shape, dtype=bool)
        valid[mask] = analytic["valid"]
        return (*layers, valid)


def _d_statistics(prefix, values):
    if values.size == 0:
        return {f"{prefix}_median": float("inf"), f"{prefix}_p95": float("inf"), f"{prefix}_above_1": 0.0}
    return {
        f"{prefix}_median": float(np.median(values)),
        f"{prefix}_p95": float(np.percentile(values, 95)),
        f"{prefix}_above_1": float((values > 1).mean()),
    }


def _agreement(d, measured, valid):
    """How far measured d is from analytic d on the pixels that have both (d_median and
    d_measured_median are over different pixel sets: measured d needs same-plane neighbours)."""
    both = valid & np.isfinite(measured)
    if not both.any():
        return {"d_measured_rel_error_p95": None}
    relative = np.abs(measured[both] / d[both] - 1.0)
    return {"d_measured_rel_error_p95": float(np.percentile(relative, 95))}


def explained_by_d(classes, d, perspective, projective, valid):
    """How much of the error the metric predicts.

    ``edge_aliasing_where_d_above_1``: share of edge-aliasing pixels with d > 1
    (undersampled, as d predicts); ``misclassified_perspective_dominated`` and
    ``misclassified_projective_dominated``: shares of misclassified pixels whose
    larger factor of d (in log scale, how far from 1) is the perspective or the
    projective one. Pixels with masked d (grazing light) count in neither.
    """
    edge = np.isin(classes, (FALSE_SHADOW_EDGE, FALSE_LIGHT_EDGE))
    wrong = edge | np.isin(classes, (FALSE_SHADOW_BIAS, FALSE_LIGHT_BIAS))
    with np.errstate(divide="ignore", invalid="ignore"):
        perspective_dominates = np.abs(np.log(perspective)) >= np.abs(np.log(projective))

    def share(part, whole):
        return float(part.sum() / whole.sum()) if whole.any() else 0.0

    return {
        "edge_aliasing_where_d_above_1": share(edge & valid & (d > 1), edge),
        "misclassified_perspective_dominated": share(wrong & valid & perspective_dominates, wrong),
        "misclassified_projective_dominated": share(wrong & valid & ~perspective_dominates, wrong),
    }
