"""The scene model: triangle meshes, one camera, lights.

A :class:`Scene` is plain data (float64 numpy arrays); the GL passes and the
ray tracer both read it, so raster and truth see the same triangles. Scenes
come from TOML files (:mod:`hybrid.scene.scene_file`) or from the built-in
procedural scenes (:mod:`hybrid.scene.builtin`).

Conventions (docs/design.md, "Flow and folders", *Conventions*): right-handed
world, +y up; the camera is a look-at with a vertical field of view; pixel
(x, y) has x to the right and y down, and its centre ray passes through NDC
((x+0.5)/W*2-1, 1-(y+0.5)/H*2).
"""

from dataclasses import dataclass, field, replace

import numpy as np

from ..core.results import DEFAULT_AO_RADIUS
from .transforms import look_at, normalize, perspective


@dataclass(frozen=True)
class Mesh:
    """A named triangle mesh in world space.

    ``opacity`` is the fraction of light each of its surfaces stops where a
    shadow ray crosses it: 1 opaque, 0 casting nothing. A ray through a
    closed translucent mesh crosses two surfaces and keeps (1 - opacity)^2.
    """

    name: str
    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int64
    opacity: float = 1.0

    @property
    def triangle_count(self):
        return len(self.faces)


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: look-at, vertical field of view in degrees, W x H pixels."""

    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    fov_y: float
    width: int
    height: int
    near: float
    far: float

    @property
    def aspect(self):
        return self.width / self.height

    @property
    def forward(self):
        return normalize(self.target - self.eye)

    def view_matrix(self):
        return look_at(self.eye, self.target, self.up)

    def projection_matrix(self, far=None):
        return perspective(self.fov_y, self.aspect, self.near, self.far if far is None else far)

    def pixel_rays(self):
        """World-space rays through every pixel centre: origins (3,), directions (H, W, 3) unit, float64."""
        tan_half = np.tan(np.radians(self.fov_y) / 2.0)
        ndc_x = (np.arange(self.width) + 0.5) / self.width * 2.0 - 1.0
        ndc_y = 1.0 - (np.arange(self.height) + 0.5) / self.height * 2.0
        x, y = np.meshgrid(ndc_x * tan_half * self.aspect, ndc_y * tan_half)
        camera_dirs = np.stack([x, y, -np.ones_like(x)], axis=-1)
        to_world = self.view_matrix()[:3, :3].T
        return self.eye.copy(), normalize(camera_dirs @ to_world.T)

    def pixel_angle(self):
        """theta_i per pixel: the square root of each pixel's solid angle, in radians, (H, W).

        On the optical axis this is 2*tan(fov/2)/H; off axis a pixel subtends
        less (cos^3 of the off-axis angle in solid angle), which the
        sampling-error metric d must account for to be exact at the corners.
        """
        _, dirs = self.pixel_rays()
        cos_off_axis = dirs @ self.forward
        on_axis = 2.0 * np.tan(np.radians(self.fov_y) / 2.0) / self.height
        return on_axis * cos_off_axis**1.5

    def pixels_per_unit(self):
        """The focal length in pixels, H / (2 tan(fov/2)): a length L at depth z spans L * this / z pixels."""
        return self.height / (2.0 * np.tan(np.radians(self.fov_y) / 2.0))


@dataclass(frozen=True)
class DirectionalLight:
    """A light at infinity; ``direction`` is the way its light travels."""

    name: str
    direction: np.ndarray
    intensity: float = 1.0
    kind = "directional"

    def to_light(self, points):
        """Unit vectors from ``points`` (N, 3) toward the light."""
        return np.broadcast_to(-normalize(self.direction), np.shape(points)).copy()

    def illuminates(self, points):
        """True where ``points`` (N, 3) are within the light's reach (everywhere, for the sun)."""
        return np.ones(len(points), dtype=bool)


@dataclass(frozen=True)
class PointLight:
    """An isotropic point light."""

    name: str
    position: np.ndarray
    intensity: float = 1.0
    kind = "point"

    def to_light(self, points):
        return normalize(self.position - np.asarray(points, dtype=np.float64))

    def illuminates(self, points):
        return np.ones(len(points), dtype=bool)


@dataclass(frozen=True)
class SpotLight(PointLight):
    """A point light restricted to a cone of full angle ``fov`` degrees around ``target``."""

    target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    fov: float = 60.0
    kind = "spot"

    @property
    def axis(self):
        return normalize(self.target - self.position)

    def illuminates(self, points):
        """True where ``points`` (N, 3) lie inside the spot's cone."""
        cos_angle = -self.to_light(points) @ self.axis
        return cos_angle > np.cos(np.radians(self.fov) / 2.0)



@dataclass(frozen=True)
class AreaLight:
    """A light of finite size: a rectangle or disk emitting on the side of ``normal``, or a sphere.

    ``size`` is (width, height) of a rectangle (width along ``tangent``), or
    (radius,) of a disk or sphere; ``intensity`` is its radiance L. A
    raster technique sees it from its centre (``position``).
    """

    name: str
    shape: str  # rect | disk | sphere
    position: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray
    size: tuple
    intensity: float = 1.0
    kind = "area"

    def to_light(self, points):
        return normalize(self.position - np.asarray(points, dtype=np.float64))

    def illuminates(self, points):
        """True where ``points`` lie on the emitting side (everywhere outside a sphere)."""
        offset = np.asarray(points, dtype=np.float64) - self.position
        if self.shape == "sphere":
            return np.einsum("ij,ij->i", offset, offset) > self.size[0] ** 2
        return offset @ self.normal > 0.0

    @property
    def extent(self):
        """The light's largest width (a rectangle's diagonal, a disk's or sphere's diameter): what penumbrae scale with."""
        return float(np.hypot(*self.size)) if self.shape == "rect" else 2.0 * self.size[0]

    @property
    def bitangent(self):
        return np.cross(self.normal, self.tangent)

    @property
    def geometry(self):
        """The light as ``reference.AreaLightGeometry`` takes it (keyword arguments)."""
        return {"shape": self.shape, "centre": self.position, "normal": self.normal, "tangent": self.tangent, "size": self.size, "radiance": self.intensity}


@dataclass(frozen=True)
class PenumbraProbe:
    """A round blocker whose soft shadow from disk light ``light`` on the horizontal plane y = ``plane`` the analysis measures.

    The penumbra's 10%-90% width is measured for the truth and for each
    soft-shadow technique beside the similar-triangles prediction
    (:mod:`hybrid.compare.penumbra`).
    """

    light: str
    blocker: np.ndarray  # the blocker's centre
    plane: float = 0.0


@dataclass(frozen=True)
class CameraPath:
    """A camera's way through the scene: keyframes ((eye, target) pairs) visited in ``frames`` frames, linearly between them."""

    keyframes: tuple
    frames: int

    def __post_init__(self):
        if len(self.keyframes) < 2 or self.frames < 2:
            raise ValueError(f"a camera path needs at least 2 keyframes and 2 frames, got {len(self.keyframes)} and {self.frames}")

    def cameras(self, camera):
        """``camera`` at every frame of the path (its lens and resolution kept)."""
        keys = np.asarray(self.keyframes, dtype=np.float64)  # (K, 2, 3)
        at = np.linspace(0.0, len(keys) - 1, self.frames)
        low = np.minimum(at.astype(int), len(keys) - 2)
        t = (at - low)[:, None, None]
        poses = keys[low] * (1.0 - t) + keys[low + 1] * t
        return [replace(camera, eye=eye, target=target) for eye, target in poses]

    def moved(self, place):
        """The same path with every eye and target mapped by ``place``."""
        return replace(self, keyframes=tuple((place(eye), place(target)) for eye, target in self.keyframes))


#: A scene farther than this many times its size from the origin is made camera-relative.
FAR_FROM_ORIGIN = 64.0


@dataclass(frozen=True)
class Scene:
    """Everything a run needs to know about the world.

    ``effects`` are what the analysis measures (:data:`hybrid.core.results.EFFECTS`);
    ``techniques`` name the techniques to run, overriding the effects'
    default set; ``truth`` holds the AO truth's sampling options the scene sets.
    """

    name: str
    meshes: tuple
    camera: Camera
    lights: tuple
    techniques: tuple = ()
    options: dict = field(default_factory=dict)  # technique name -> {option: value}, as the scene file sets them
    effects: tuple = ("hard_shadows",)
    truth: dict = field(default_factory=dict)
    penumbra_probes: tuple = ()
    albedo: float = 0.8
    ambient: float = 0.15
    # Where the camera moves, for temporal stability (hybrid.techniques.shadow_maps.camera_path); None: it stands still.
    camera_path: CameraPath | None = None
    # Where the scene's coordinates start in the world of its file: world = local + origin.
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # What the loader assumed where the file said nothing (a camera, a light, the AO radius): shown to the user.
    notes: tuple = ()
    # The AO radius every AO technique takes where no option names its own (hybrid.scene.defaults: a share of the scene's size).
    ao_radius: float = DEFAULT_AO_RADIUS

    def triangles(self):
        """All meshes concatenated: vertices (V, 3) float64, faces (F, 3) int64."""
        offsets = np.cumsum([0] + [len(m.vertices) for m in self.meshes])
        vertices = np.concatenate([m.vertices for m in self.meshes])
        faces = np.concatenate([m.faces + o for m, o in zip(self.meshes, offsets)])
        return vertices, faces

    def triangle_mesh(self):
        """(F,) int64: the index in :attr:`meshes` of each triangle of :meth:`triangles`."""
        return np.repeat(np.arange(len(self.meshes)), [len(m.faces) for m in self.meshes])

    def triangle_opacity(self):
        """(F,) float64: the opacity of each triangle of :meth:`triangles`, its mesh's."""
        return np.array([float(m.opacity) for m in self.meshes])[self.triangle_mesh()]

    @property
    def translucent(self):
        """True if some mesh lets part of the light through (opacity < 1)."""
        return any(m.opacity < 1.0 for m in self.meshes)

    def bounds(self):
        """Axis-aligned bounding box of all geometry: (min (3,), max (3,))."""
        vertices, _ = self.triangles()
        return vertices.min(axis=0), vertices.max(axis=0)

    def light(self, name):
        return next(light for light in self.lights if light.name == name)

    def with_resolution(self, width, height):
        """The same scene seen at another resolution."""
        return replace(self, camera=replace(self.camera, width=width, height=height))

    def camera_relative(self):
        """The same scene relative to the camera's eye (``origin`` moves by the eye) where it lies far from the origin.

        Float32, which the GPU and Embree compute in, spaces its values by
        about 1e-7 of their magnitude: a scene a million units from the world's
        origin has its vertices, G-buffer and rays rounded to 0.06. Relative
        to the eye, where every image is made, the magnitudes are the scene's
        own size; the shift itself is float64. A scene within
        ``FAR_FROM_ORIGIN`` of its own size from the origin is kept as it is
        (its float32 rounding is already a millionth of its size), so its
        positions stay those of its file. Every loaded scene goes through
        here (:func:`hybrid.scene.scene_file.scene_from_dict`).
        """
        lo, hi = self.bounds()
        size = max(float(np.linalg.norm(hi - lo)), np.finfo(np.float64).tiny)
        reach = max(np.abs(lo).max(), np.abs(hi).max(), np.abs(self.camera.eye).max())
        if reach <= FAR_FROM_ORIGIN * size:
            return self
        return self._shifted(np.asarray(self.camera.eye, dtype=np.float64))

    def transformed(self, *, scale=1.0, offset=(0.0, 0.0, 0.0)):
        """The scene scaled about the world origin by ``scale``, then moved by ``offset``, relative to its camera.

        Positions and lengths (the camera's near and far, an area light's
        size) follow; directions stay. For the hard cases: a scene a
        million units away, or a hundred thousand times smaller, must give
        the same images and truth.
        """
        world, offset = self.in_world(), np.asarray(offset, dtype=np.float64)

        def placed(point):
            return np.asarray(point, dtype=np.float64) * scale + offset

        meshes = tuple(replace(mesh, vertices=placed(mesh.vertices)) for mesh in world.meshes)
        camera = replace(world.camera, eye=placed(world.camera.eye), target=placed(world.camera.target), near=world.camera.near * scale, far=world.camera.far * scale)
        lights = tuple(_scaled_light(light, placed, scale) for light in world.lights)
        probes = tuple(replace(p, blocker=placed(p.blocker), plane=float(p.plane * scale + offset[1])) for p in world.penumbra_probes)
        path = world.camera_path and world.camera_path.moved(placed)
        return replace(world, meshes=meshes, camera=camera, lights=lights, penumbra_probes=probes, camera_path=path, ao_radius=world.ao_radius * scale).camera_relative()

    def in_world(self):
        """The same scene in the coordinates of its file (``origin`` 0): for files other tools read."""
        return self._shifted(-np.asarray(self.origin, dtype=np.float64))

    def _shifted(self, shift):
        """Every position moved by ``-shift`` (directions stay); ``origin`` moves by ``+shift``."""
        if not shift.any():
            return self

        def moved(point):
            return np.asarray(point, dtype=np.float64) - shift

        meshes = tuple(replace(mesh, vertices=moved(mesh.vertices)) for mesh in self.meshes)
        camera = replace(self.camera, eye=moved(self.camera.eye), target=moved(self.camera.target))
        lights = tuple(_moved_light(light, moved) for light in self.lights)
        probes = tuple(replace(p, blocker=moved(p.blocker), plane=float(p.plane - shift[1])) for p in self.penumbra_probes)
        path = self.camera_path and self.camera_path.moved(moved)
        return replace(self, meshes=meshes, camera=camera, lights=lights, penumbra_probes=probes, camera_path=path, origin=self.origin + shift)


def _scaled_light(light, placed, scale):
    """A light placed by ``placed``, its size scaled."""
    light = _moved_light(light, placed)
    return replace(light, size=tuple(s * scale for s in light.size)) if light.kind == "area" else light


def _moved_light(light, moved):
    """A light with its position and target moved; directions stay."""
    changes = {key: moved(getattr(light, key)) for key in ("position", "target") if hasattr(light, key)}
    return replace(light, **changes)
