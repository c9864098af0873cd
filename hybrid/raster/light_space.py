"""Light-space projections for shadow maps, fitted to what the camera sees.

A directional light gets an orthographic box whose cross-section is the
tightest square around the receivers' light-space footprint (the G-buffer
points) and whose depth range spans the whole scene, so every caster between
the light and a receiver is inside. A spot light gets a perspective frustum
with the spot's cone angle. Parallel splits fit one box per slice of the view
frustum; light-space perspective maps
(:mod:`hybrid.techniques.shadow_maps.perspective_warp`) add a perspective warp
to the box.

Whatever the projection, :meth:`LightFrustum.texel_world_size` measures the
world size of one texel at a point from the projection's own Jacobian, so the
depth bias and the metric d use the same local texel size for uniform, split
and warped maps alike. A point light's dual-paraboloid map is no matrix
projection: :class:`ParaboloidFrustum` gives its two hemispheres the same
interface (:func:`fit_dual_paraboloid`).
"""

from dataclasses import dataclass

import numpy as np

from ..scene.transforms import any_up, look_at, normalize, orthographic, perpendicular_basis, perspective, transform_points

# Widen the fitted box by this fraction of its width on each side, so that
# receivers on the border still have texel neighbours for filtering.
FIT_MARGIN = 0.01
# The spot frustum's near plane, as a fraction of the distance to the farthest geometry.
SPOT_NEAR_FRACTION = 1e-3
# The widest frustum an area light's map may take (receivers beyond it are not mapped).
MAX_AREA_FOV = 160.0


@dataclass(frozen=True)
class LightFrustum:
    """The view and projection of one shadow map of ``size`` x ``size`` texels.

    ``view`` is a rigid light view (its -z is the light's depth axis: the map
    stores -z of view space); ``projection`` maps view space to clip space,
    possibly with a perspective warp.
    """

    view: np.ndarray
    projection: np.ndarray
    size: int

    @property
    def matrix(self):
        return self.projection @ self.view

    def texel_coordinates(self, points):
        """Continuous texel coordinates (u, v) of ``points`` (N, 3) in the map, float64."""
        clip = _homogeneous(points) @ self.matrix.T
        return (clip[:, :2] / clip[:, 3:4] * 0.5 + 0.5) * self.size

    def texel_world_size(self, points, to_light, *, basis=None):
        """World size of one texel at ``points`` (N, 3), on the plane perpendicular to the light's ray.

        The square root of the world area one texel covers there, from the
        Jacobian of the texel coordinates: d_s * r_s of Stamminger & Drettakis,
        exact for orthographic, perspective and warped maps. ``basis``, the
        :func:`perpendicular_basis` of ``to_light`` if already known, saves
        computing it again for every map of the same receivers.
        """
        e1, e2 = perpendicular_basis(np.broadcast_to(to_light, np.shape(points))) if basis is None else basis
        m = self.matrix
        clip = _homogeneous(points) @ m.T
        w = clip[:, 3]
        # The texel Jacobian (texel_jacobian) times e_j, one (N,) column at a
        # time: (w (M_i . e_j) - clip_i (M_3 . e_j)) / w^2 * size / 2.
        a = [[(w * (e @ m[i, :3]) - clip[:, i] * (e @ m[3, :3])) for e in (e1, e2)] for i in (0, 1)]
        det = np.abs(a[0][0] * a[1][1] - a[0][1] * a[1][0]) * (0.5 * self.size / w**2) ** 2
        with np.errstate(divide="ignore"):
            return 1.0 / np.sqrt(det)

    def depth_range(self, scene_bounds):
        """The (near, far) light depths a filterable map's moments normalise: :func:`light_depth_range` of this view."""
        return light_depth_range(self.view, scene_bounds)

    def texel_jacobian(self, points):
        """d(texel u, v)/d(world x, y, z) at ``points``: (N, 2, 3), float64."""
        m = self.matrix
        clip = _homogeneous(points) @ m.T
        w = clip[:, 3]
        rows = m[:2, :3][None] * w[:, None, None] - clip[:, :2, None] * m[3, :3][None, None]
        return rows / (w**2)[:, None, None] * (0.5 * self.size)


def _homogeneous(points):
    points = np.asarray(points, dtype=np.float64)
    return np.concatenate([points, np.ones((len(points), 1))], axis=1)


def box_corners(bounds):
    """The 8 corners (8, 3) of an axis-aligned box given as (min, max)."""
    lo, hi = bounds
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def directional_view(direction, scene_bounds, up=None):
    """A light view looking along ``direction``, its eye outside the scene's bounding sphere."""
    direction = normalize(direction)
    lo, hi = scene_bounds
    center = (lo + hi) / 2.0
    radius = max(np.linalg.norm(hi - lo) / 2.0, 1e-6)
    return look_at(center - direction * 2.0 * radius, center, any_up(direction) if up is None else up)


def depth_range(view, scene_bounds):
    """Light-view depths that hold every corner of the scene's box, slightly padded."""
    depths = -transform_points(view, box_corners(scene_bounds))[:, 2]
    return depths.min() * 0.99, depths.max() * 1.01


def light_depth_range(view, scene_bounds):
    """:func:`depth_range` kept in front of the light (a perspective map's eye may stand inside the box): what a filterable map's moments normalise."""
    near, far = depth_range(view, scene_bounds)
    return max(float(near), 0.0), max(float(far), 1e-6)


def fit_directional(direction, receivers, scene_bounds, size):
    """Orthographic frustum of a directional light, tight around ``receivers`` (N, 3)."""
    view = directional_view(direction, scene_bounds)
    points = receivers if len(receivers) else box_corners(scene_bounds)
    footprint = transform_points(view, points)[:, :2]
    f_lo, f_hi = footprint.min(axis=0), footprint.max(axis=0)
    scale = np.linalg.norm(scene_bounds[1] - scene_bounds[0])
    half = max((f_hi - f_lo).max() / 2.0, 1e-6 * scale) * (1.0 + 2.0 * FIT_MARGIN)
    mid = (f_lo + f_hi) / 2.0
    near, far = depth_range(view, scene_bounds)
    projection = orthographic(mid[0] - half, mid[0] + half, mid[1] - half, mid[1] + half, near, far)
    return LightFrustum(view, projection, size)


def fit_directional_stable(direction, corners, scene_bounds, size):
    """Orthographic frustum of a directional light that does not shimmer as the camera moves (Valient 2008).

    Its square is the bounding sphere of ``corners`` (a camera frustum
    slice's 8 corners: their centroid and farthest distance), whose size is
    the same wherever the camera stands and however it turns; its centre
    moves in whole texels of the light's view, so a texel's footprint on
    the ground stays put and the map samples the same points frame after
    frame. The price: a square wider than a tight fit, so larger texels.
    """
    view = directional_view(direction, scene_bounds)
    centre = corners.mean(axis=0)
    radius = float(np.linalg.norm(corners - centre, axis=1).max())
    texel = 2.0 * radius / size
    mid = np.floor(transform_points(view, centre[None])[0, :2] / texel) * texel
    near, far = depth_range(view, scene_bounds)
    projection = orthographic(mid[0] - radius, mid[0] + radius, mid[1] - radius, mid[1] + radius, near, far)
    return LightFrustum(view, projection, size)


def fit_spot(position, axis, fov, scene_bounds, size):
    """Perspective frustum of a spot light with full cone angle ``fov`` degrees."""
    corners = box_corners(scene_bounds)
    far = max(np.linalg.norm(corners - position, axis=1).max(), 1e-6)
    view = look_at(position, position + axis, any_up(axis))
    projection = perspective(fov, 1.0, far * SPOT_NEAR_FRACTION, far)
    return LightFrustum(view, projection, size)


def fit_area(light, receivers, scene_bounds, size):
    """Perspective frustum from an area light's centre, wide enough for every receiver the camera sees.

    It looks along the light's normal (a sphere: toward the receivers'
    centroid); its full angle is twice the widest receiver's angle from
    that axis plus the fitting margin, at most ``MAX_AREA_FOV`` degrees.
    """
    centre = light.position
    points = np.asarray(receivers, dtype=np.float64)
    axis = light.normal if light.shape != "sphere" or not len(points) else normalize(points.mean(axis=0) - centre)
    if len(points):
        cosines = normalize(points - centre) @ axis
        half = np.degrees(np.arccos(np.clip(cosines.min(), -1.0, 1.0)))
    else:
        half = 45.0
    fov = min(2.0 * half * (1.0 + 2.0 * FIT_MARGIN) + 1.0, MAX_AREA_FOV)
    return fit_spot(centre, axis, fov, scene_bounds, size)


#: The six faces of a cube map, in the order the lookup numbers them: +x, -x, +y, -y, +z, -z.
CUBE_FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


def fit_cube(position, scene_bounds, size):
    """The six 90-degree perspective frusta of a cube map around a point light, one per face of :data:`CUBE_FACES`.

    A point belongs to the face of its direction's largest component, so
    the faces tile every direction once; each face is a 90-degree spot's
    frustum (:func:`fit_spot`).
    """
    return [fit_spot(position, axis, 90.0, scene_bounds, size) for axis in CUBE_FACES]


#: The world axis the front paraboloid of a dual-paraboloid map looks along, by the name its option takes.
PARABOLOID_AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}


def paraboloid_coordinates(view_points):
    """(N, 2) paraboloid coordinates of view-space points (N, 3), the hemisphere's axis being -z.

    With the unit direction d = q / |q| and s = -d_z its cosine to the axis,
    (u, v) = (d_x, d_y) / (1 + s) = (q_x, q_y) / (|q| - q_z) (Brabec, Annen
    & Seidel 2002): the hemisphere s >= 0 fills the unit disk, the axis at
    its centre, the rim s = 0 on the unit circle. The mapping is the
    stereographic projection from the opposite pole, rho = tan(theta / 2)
    for a direction theta from the axis: conformal, so a texel is square in
    angle everywhere; a direction behind (s < 0) maps outside the disk.
    """
    q = np.asarray(view_points, dtype=np.float64)
    return q[:, :2] / (np.linalg.norm(q, axis=1) - q[:, 2])[:, None]


@dataclass(frozen=True)
class ParaboloidFrustum:
    """One hemisphere of a dual-paraboloid map of ``size`` x ``size`` texels, with the interface of :class:`LightFrustum`.

    ``view`` is a rigid view from the light whose -z is the hemisphere's
    axis; the map stores the distance to the light, in [0, ``far``]. There
    is no projection matrix (``matrix`` is the view itself: the shaders
    compute the paraboloid from view space, ``PARABOLOID``). Texel
    coordinates are ((u, v) / 2 + 1/2) * size (:func:`paraboloid_coordinates`).

    A texel spans 2 / size of (u, v), and d(rho)/d(theta) = 1 / (1 + s),
    the same across and along the radius (conformal): one texel covers
    2 (1 + s) / size radians, 4 / size at the centre and 2 / size at the
    rim, so its world size on the plane perpendicular to the light's ray
    at distance r is 2 r (1 + s) / size (:meth:`texel_world_size`). A cube
    face's texel, by the same measure, covers 2 / size radians at the
    face's centre and 2 / (3^(3/4) size) = 0.88 / size at its corners: at
    one size a paraboloid's texel is never finer than a cube face's
    coarsest, and up to 4.6 times as wide as its finest (two tiles, whose
    disks use pi/4 of their texels, instead of six).
    """

    view: np.ndarray
    size: int
    far: float

    @property
    def projection(self):
        return np.eye(4)

    @property
    def matrix(self):
        return self.view

    def depth_range(self, scene_bounds):
        """(0, far): the distances the map stores and a filterable map's moments normalise."""
        return 0.0, float(self.far)

    def _view_points(self, points):
        return transform_points(self.view, points)

    def texel_coordinates(self, points):
        """Continuous texel coordinates (u, v) of ``points`` (N, 3) in this hemisphere's map, float64."""
        return (paraboloid_coordinates(self._view_points(points)) * 0.5 + 0.5) * self.size

    def texel_jacobian(self, points):
        """d(texel u, v)/d(world x, y, z) at ``points``: (N, 2, 3), float64, differentiated in closed form.

        With q the view-space point, r = |q| and D = r - q_z:
        d(q_x / D)/dq = e_x / D - q_x (q / r - e_z) / D^2, likewise for y;
        then times the view's rotation and size / 2.
        """
        q = self._view_points(points)
        r = np.linalg.norm(q, axis=1)
        denominator = r - q[:, 2]
        radial = q / r[:, None] - np.array([0.0, 0.0, 1.0])
        rows = np.stack([np.eye(3)[axis][None] / denominator[:, None] - q[:, axis : axis + 1] * radial / (denominator**2)[:, None] for axis in (0, 1)], axis=1)
        return rows @ self.view[:3, :3] * (0.5 * self.size)

    def texel_world_size(self, points, to_light, *, basis=None):
        """World size of one texel at ``points`` (N, 3), on the plane perpendicular to the light's ray.

        The square root of the world area one texel covers on the plane
        spanned by ``basis`` (default: the :func:`perpendicular_basis` of
        ``to_light``), from :meth:`texel_jacobian`, as
        :meth:`LightFrustum.texel_world_size` measures it. Perpendicular to
        the ray from the light it is 2 r (1 + s) / size (the class's
        docstring), which the lookup shader uses in closed form.
        """
        e1, e2 = perpendicular_basis(np.broadcast_to(to_light, np.shape(points))) if basis is None else basis
        jacobian = self.texel_jacobian(points)
        a = [[np.einsum("ij,ij->i", jacobian[:, i], e) for e in (e1, e2)] for i in (0, 1)]
        det = np.abs(a[0][0] * a[1][1] - a[0][1] * a[1][0])
        with np.errstate(divide="ignore"):
            return 1.0 / np.sqrt(det)

    def rim_distance(self, texel):
        """Texels from the paraboloid's rim (the hemisphere's boundary) to texel coordinates (N, 2): negative beyond it."""
        return 0.5 * self.size - np.linalg.norm(np.asarray(texel, dtype=np.float64) - 0.5 * self.size, axis=-1)


def fit_dual_paraboloid(position, axis, scene_bounds, size):
    """The two hemispheres of a dual-paraboloid map around a point light: front along ``axis``, back against it.

    A point belongs to the front where (p - light) . axis >= 0, to the back
    elsewhere (the lookup's choice, ``shaders/shadow_lookup.glsl``: the -z side
    of the front's view). Both store distances up to
    the farthest corner of the scene's box, padded by 1%.
    """
    axis = normalize(axis)
    corners = box_corners(scene_bounds)
    far = max(float(np.linalg.norm(corners - position, axis=1).max()), 1e-6) * 1.01
    return [ParaboloidFrustum(look_at(position, position + a, any_up(a)), size, far) for a in (axis, -axis)]


#: What :func:`fit_light` fits a light's frustum to, by the light's kind: what ``hybrid plan`` and the report say.
FITTED_TO = {
    "directional": f"an orthographic square fitted each run to the light-space bounds of the receivers the camera sees ({FIT_MARGIN:.0%} margin), its depths spanning the scene's box",
    "spot": "the spot's cone from its position, its far plane at the scene box's farthest corner",
    "area": f"a perspective view from the light's centre, wide enough for every receiver the camera sees (at most {MAX_AREA_FOV:g} degrees)",
}


def fit_light(light, receivers, scene_bounds, size):
    """The single shadow-map frustum for ``light``: orthographic for directional, perspective for spot."""
    if light.kind == "directional":
        return fit_directional(light.direction, receivers, scene_bounds, size)
    if light.kind == "spot":
        return fit_spot(light.position, light.axis, light.fov, scene_bounds, size)
    if light.kind == "area":
        return fit_area(light, receivers, scene_bounds, size)
    raise ValueError(f"no single shadow-map frustum for a {light.kind} light")


def frustum_slice_corners(camera, near, far):
    """World corners (8, 3) of the camera frustum between view depths ``near`` and ``far``."""
    tan_y = np.tan(np.radians(camera.fov_y) / 2.0)
    tan_x = tan_y * camera.aspect
    to_world = np.linalg.inv(camera.view_matrix())
    corners = [[sx * tan_x * z, sy * tan_y * z, -z] for z in (near, far) for sx in (-1, 1) for sy in (-1, 1)]
    return transform_points(to_world, np.array(corners))
