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

import math
from dataclasses import dataclass

import numpy as np

from ..core import names
from ..scene.transforms import perpendicular_basis
from ..core.graph import METRICS, Accounting, Pass
from .error_classes import FALSE_LIGHT_EDGE, FALSE_SHADOW_EDGE, MISCLASSIFIED, NO_RECEIVERS
from .same_plane import same_plane_neighbours

# Where cos(alpha) is at most this, the light grazes or is behind the surface:
# d is +inf and the pixel is masked out of statistics.
GRAZING_COS = 1e-3


def d_from_factors(texel_world, eye_footprint, projective):
    """(d, d_perspective): d_perspective = d_s r_s / (r_i theta_i) (the texel over the pixel's footprint), d = d_perspective * d_projective."""
    perspective = texel_world / eye_footprint
    return perspective * projective, perspective


def receiver_factors(points, normals, eye, pixel_angle, to_light):
    """What d takes from the receivers and not from the map: ``r_i * theta_i``, the projective factor and ``valid``, (N,) each.

    ``r_i * theta_i`` is the world size of the receiver's pixel at its
    distance; the projective factor cos(beta)/cos(alpha) is +inf where the
    light grazes (``valid`` False).
    """
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    to_eye = eye - points
    r_i = np.linalg.norm(to_eye, axis=1)
    cos_beta = np.einsum("ij,ij->i", normals, to_eye) / r_i
    cos_alpha = np.einsum("ij,ij->i", normals, to_light)
    valid = cos_alpha > GRAZING_COS
    projective = np.full(len(points), np.inf)
    projective[valid] = cos_beta[valid] / cos_alpha[valid]
    return r_i * pixel_angle, projective, valid


def measured_d(texel, positions, normals, receivers, perspective, *, labels=None, same_plane=None):
    """d from the screen-space Jacobian of the texel coordinates, (H, W).

    Parameters
    ----------
    texel : (H, W, 2) shadow-map texel coordinates of each pixel's receiver.
    positions, normals : (H, W, 3) G-buffer.
    receivers : (H, W) bool, pixels that hold a receiver.
    perspective : (H, W) the analytic perspective factor (any value off receivers).
    labels : (H, W), optional: which map each pixel used (parallel splits);
        neighbours in another map are not differenced.
    same_plane : (4, H, W) bool, optional: :func:`same_plane_neighbours` of
        the G-buffer, computed here if not given.

    Returns
    -------
    (d_measured, valid): d_measured is +inf where a pixel lacks a same-plane
    receiver neighbour on either side along a screen axis (and there valid
    is False). The work after ``same_plane`` is on the receivers only.
    """
    if same_plane is None:
        same_plane = same_plane_neighbours(positions, normals, receivers)
    height, width = receivers.shape
    pixels = np.flatnonzero(receivers)
    flat = _Flat(np.asarray(texel).reshape(-1, 2), receivers.reshape(-1), None if labels is None else np.asarray(labels).reshape(-1), pixels)
    du_dx, ok_x = _derivative(flat, same_plane[0:2].reshape(2, -1), stride=1)
    du_dy, ok_y = _derivative(flat, same_plane[2:4].reshape(2, -1), stride=width)
    det = np.abs(du_dx[:, 0] * du_dy[:, 1] - du_dx[:, 1] * du_dy[:, 0])
    p = np.asarray(perspective).reshape(-1)[pixels]
    valid = ok_x & ok_y & (det > 0) & np.isfinite(p) & (p > 0)
    d, valid_image = np.full(height * width, np.inf), np.zeros(height * width, dtype=bool)
    d[pixels[valid]] = 1.0 / (det[valid] * p[valid])
    valid_image[pixels[valid]] = True
    return d.reshape(height, width), valid_image.reshape(height, width)


class _Flat:
    """The flattened images :func:`measured_d` gathers from, and the receiver pixels it measures."""

    def __init__(self, texel, receivers, labels, pixels):
        self.texel, self.receivers, self.labels, self.pixels = texel, receivers, labels, pixels
        self.values = texel[pixels].astype(np.float64)

    def neighbour(self, same_plane, offset):
        """The texel coordinates of each receiver's neighbour ``offset`` pixels on, and whether it can be differenced."""
        ok = same_plane[self.pixels]
        index = np.where(ok, self.pixels + offset, self.pixels)  # off the image only where ok is False
        ok &= self.receivers[index]
        if self.labels is not None:
            ok &= self.labels[index] == self.labels[self.pixels]
        return self.texel[index].astype(np.float64), ok


def _derivative(flat, same_plane, stride):
    """Derivative of the texel coordinates along a screen axis from each receiver and its same-plane neighbours.

    On a plane, texel coordinates are a projective function of the pixel
    position, and along one pixel row each is a Moebius map x -> (ax+b)/(cx+d).
    For such a map the harmonic mean of the forward and backward differences,
    2fb/(f+b), is its exact derivative (a central difference is off by
    c^2/((cx+d)^2 - c^2), e.g. 30% near the horizon of a ground plane). Where
    f and b differ in sign (the component is ~0) the central difference is
    used. A pixel without a same-plane neighbour on both sides is not
    measured: a one-sided difference can be off by 100% where the view grazes.
    """
    forward, ok_forward = flat.neighbour(same_plane[0], +stride)
    backward, ok_backward = flat.neighbour(same_plane[1], -stride)
    f, b = forward - flat.values, flat.values - backward
    with np.errstate(divide="ignore", invalid="ignore"):
        derivative = np.where(f * b > 0, 2.0 * f * b / (f + b), (f + b) / 2.0)
    return derivative, ok_forward & ok_backward


@dataclass(frozen=True)
class ReceiverGeometry:
    """What d needs of one light's receivers apart from the map, scene-only: computed once, reused by every map and sweep setting.

    ``mask`` (H, W) holds the receivers confirmed by primary visibility;
    the rest are (N,) or (N, 3) arrays over ``mask``'s pixels: ``points``,
    ``basis`` (two unit vectors perpendicular to the light's ray), and
    :func:`receiver_factors`' ``eye_footprint``, ``projective``, ``valid``.
    """

    mask: np.ndarray
    points: np.ndarray
    basis: tuple
    eye_footprint: np.ndarray
    projective: np.ndarray
    valid: np.ndarray

    def image(self, values, fill=np.inf):
        """(N,) values over the receivers as an (H, W) float64 image, ``fill`` elsewhere."""
        layer = np.full(self.mask.shape, fill)
        layer[self.mask] = values
        return layer


class ReceiverGeometryPass(Pass):
    """``light:<name>.sampling_geometry``: the :class:`ReceiverGeometry` of a light, once per analysis."""

    accounting = Accounting.SCENE

    def __init__(self, light):
        self.light = light
        self.name = names.sampling_geometry(light.name)
        self.description = f"what d needs of {light.name}'s receivers apart from the map"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name), names.PRIMARY_AGREEMENT)
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        positions, normals, receivers, agreement = (inputs[name] for name in self.inputs)
        mask = receivers & agreement  # as the error classes: where the G-buffer is confirmed
        points = positions[mask].astype(np.float64)
        to_light = self.light.to_light(points)
        camera = frame.scene.camera
        factors = receiver_factors(points, normals[mask], camera.eye, camera.pixel_angle()[mask], to_light)
        return {self.name: ReceiverGeometry(mask, points, perpendicular_basis(to_light), *factors)}


class SamplingErrorPass(Pass):
    """d per pixel with its split's texel size (analytic, with both factors, and measured), and what d explains.

    Attached to every :class:`~hybrid.core.results.HardShadow` result written with
    ``texels=True``: its ``map`` resource gives each split's texel size in the
    world, ``texel`` and ``split`` the lookup's texel coordinates and map.
    What depends on the receivers alone comes from :class:`ReceiverGeometryPass`
    and :class:`SamePlanePass`, so a sweep setting costs only its map's part.
    """

    # d_valid: the receivers counted in d's statistics (light not grazing).
    WHAT = ("d", "d_perspective", "d_projective", "d_measured", "d_valid")

    def __init__(self, result, light):
        self.name = result.resource("sampling_error")
        self.result = result.key
        self.description = "the sampling-error metric d (Stamminger & Drettakis), analytic and measured"
        self.geometry = names.sampling_geometry(light.name)
        self.inputs = (self.geometry, names.SAME_PLANE) + tuple(result.resource(what) for what in ("map", "texel", "split", "error_class"))
        self.outputs = tuple(result.resource(what) for what in self.WHAT)

    def execute(self, frame, inputs):
        geometry, same_plane, maps, texel, split, classes = (inputs[name] for name in self.inputs)
        labels = split[geometry.mask].astype(np.int64)
        texel_world = np.empty(len(geometry.points))
        for index, frustum in enumerate(maps.frusta):
            chosen = labels == index
            basis = tuple(e[chosen] for e in geometry.basis)
            texel_world[chosen] = frustum.texel_world_size(geometry.points[chosen], None, basis=basis)
        d, perspective = (geometry.image(v) for v in d_from_factors(texel_world, geometry.eye_footprint, geometry.projective))
        projective = geometry.image(geometry.projective)
        valid = geometry.image(geometry.valid, fill=False).astype(bool)
        d_meas, _ = measured_d(texel, None, None, geometry.mask, perspective, labels=split, same_plane=same_plane)
        layers = dict(zip(self.outputs, (d, perspective, projective, d_meas)))
        layers = {key: value.astype(np.float32) for key, value in layers.items()}
        metrics = {
            **_d_statistics("d", d[valid]),
            **_d_statistics("d_measured", d_meas[valid & np.isfinite(d_meas)]),
            **_agreement(d, d_meas, valid),
            "d_masked": float(1 - valid[geometry.mask].mean()) if geometry.mask.any() else 0.0,
            **explained_by_d(*(a[geometry.mask] for a in (classes, d, perspective, projective, valid))),
            **map_edge_errors(classes[geometry.mask], texel[geometry.mask], np.array([f.size for f in maps.frusta])[labels]),
        }
        return {**layers, self.outputs[4]: valid, METRICS: metrics}


def _d_statistics(prefix, values):
    if values.size == 0:
        return {f"{prefix}_median": float("inf"), f"{prefix}_p95": float("inf"), f"{prefix}_above_1": 0.0}
    return {
        f"{prefix}_median": float(np.median(values)),
        f"{prefix}_p95": _percentile(values, 95),
        f"{prefix}_above_1": float((values > 1).mean()),
    }


def _percentile(values, q):
    """The ``q``-th percentile of ``values`` (no NaN among them), +inf where it lies between two infinite ones.

    An infinite d is a texel seen edge-on (a map whose plane holds the
    light's rays, as a user's frustum for another light does); numpy
    interpolates inf - inf there, which is NaN.
    """
    with np.errstate(invalid="ignore"):
        value = float(np.percentile(values, q))
    return math.inf if math.isnan(value) else value


def _agreement(d, measured, valid):
    """How far measured d is from analytic d on the pixels that have both (d_median and
    d_measured_median are over different pixel sets: measured d needs same-plane neighbours)."""
    both = valid & np.isfinite(measured)
    if not both.any():
        return {"d_measured_rel_error_p95": None}
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.abs(measured[both] / d[both] - 1.0)
    relative = relative[~np.isnan(relative)]  # inf / inf: neither says how far the other is
    return {"d_measured_rel_error_p95": _percentile(relative, 95) if relative.size else None}


#: Receivers whose texel lies within this many texels of their map's edge are "near the edge".
MAP_EDGE_TEXELS = 1.0


def map_edge_errors(classes, texel, size):
    """The misclassified shares of receivers within ``MAP_EDGE_TEXELS`` of their map's edge and of the others.

    ``texel`` (N, 2) are the receivers' lookup texels and ``size`` (N,) the
    texels per side of each one's map.

    A filter's taps beyond a map's edge read no occluder: a cube map's seams
    and a cascade's borders err there, which the whole image's share would
    dilute. ``near_map_edge`` is the share of receivers there; a share over
    no receiver is ``"no receivers"``.
    """
    near = ((texel < MAP_EDGE_TEXELS) | (texel > np.asarray(size)[:, None] - MAP_EDGE_TEXELS)).any(axis=-1)
    wrong = np.isin(classes, MISCLASSIFIED)

    def share(where):
        return float(wrong[where].mean()) if where.any() else NO_RECEIVERS

    return {
        "near_map_edge": float(near.mean()) if near.size else 0.0,
        "misclassified_near_map_edge": share(near),
        "misclassified_away_from_map_edge": share(~near),
    }


def explained_by_d(classes, d, perspective, projective, valid):
    """How much of the error the metric predicts.

    ``edge_aliasing_where_d_above_1``: share of edge-aliasing pixels with d > 1
    (undersampled, as d predicts); ``misclassified_perspective_dominated`` and
    ``misclassified_projective_dominated``: shares of misclassified pixels whose
    larger factor of d (in log scale, how far from 1) is the perspective or the
    projective one. Pixels with masked d (grazing light) count in neither.
    """
    edge = np.isin(classes, (FALSE_SHADOW_EDGE, FALSE_LIGHT_EDGE))
    wrong = np.isin(classes, MISCLASSIFIED)
    with np.errstate(divide="ignore", invalid="ignore"):
        perspective_dominates = np.abs(np.log(perspective)) >= np.abs(np.log(projective))

    def share(part, whole):
        return float(part.sum() / whole.sum()) if whole.any() else 0.0

    return {
        "edge_aliasing_where_d_above_1": share(edge & valid & (d > 1), edge),
        "misclassified_perspective_dominated": share(wrong & valid & perspective_dominates, wrong),
        "misclassified_projective_dominated": share(wrong & valid & ~perspective_dominates, wrong),
    }
