"""Scene files: TOML (or a plain dict) validated into a :class:`~hybrid.scene.model.Scene`.

Example::

    name = "two-boxes"
    techniques = ["shadow_map"]          # optional: default every technique of the scene's effects
    options = { shadow_map = { size = 1024, filter = "pcf" } }   # optional: technique options (--set wins)
    effects = ["hard_shadows", "ambient_occlusion"]   # optional: default hard shadows, plus AO if `ambient` is set, translucent shadows if a mesh has opacity < 1
    ambient = 0.15                       # the ambient term of the previews' shading; setting it calls for AO
    ao_radius = 1.0                      # optional: every AO technique's and truth's radius (default: 0.05 of the meshes' size)

    [truth]                              # optional: how the AO truth samples (see hybrid.truth.ambient_occlusion)
    tolerance = 0.01
    max_samples = 2048

    [camera]                             # optional: default a camera framing the meshes (hybrid.scene.defaults)
    eye = [0, 4, 10]
    target = [0, 0, 0]
    fov = 45                             # vertical, degrees
    resolution = [640, 480]
    near = 0.1                           # optional, as far: default from the scene's extent
    far = 100

    [[mesh]]
    file = "ground.obj"                  # any format trimesh loads, relative to this file
    [[mesh]]
    shape = "sphere"                     # or a primitive: box (size), sphere (radius, subdivisions)
    radius = 1.0
    translate = [0, 2, 0]
    rotate = [0, 30, 0]                  # optional: degrees about x, then y, then z (after scale, before translate)
    # matrix = [[1, 0, 0, 0], [0, 1, 0, 2], [0, 0, 1, 0], [0, 0, 0, 1]]   # or one 4x4 affine matrix instead
    opacity = 0.5                        # optional: each surface stops half the light (default 1, opaque)

    [[light]]                            # optional: default a sun 45 degrees up from the camera's right
    name = "sun"
    type = "directional"                 # directional | spot | point | area
    direction = [-0.3, -1, -0.2]         # the way the light travels
    # an area light: type = "area", shape = "rect" | "disk" | "sphere", position (its centre),
    # normal (rect, disk: the side it emits to), size = [w, h] (rect) or radius, tangent (rect: along w)

    [camera_path]                        # optional: the camera moves; shadow maps report their flicker
    frames = 16
    keyframes = [{eye = [0, 2, 8], target = [0, 0, 0]}, {eye = [2, 2, 7], target = [1, 0, 0]}]

    [[penumbra_probe]]                   # optional: measure the 10-90% penumbra of a round blocker's shadow
    light = "disk"                       # a disk area light of the scene, facing the plane
    blocker = [0, 1.2, 0]                # the blocker's centre
    plane = 0.0                          # the receiving plane y = plane

Only the meshes are required; each default taken is said in a note
(``Scene.notes``, printed on stderr by the CLI and kept in metrics.json).
Every problem is reported as one line naming the file and the key, e.g.
``scene.toml: light[0].direction: must be a non-zero vector``.
"""

import math
import tomllib
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ..core.errors import HybridError, unreadable
from ..core.results import AMBIENT_OCCLUSION, EFFECTS, HARD_SHADOWS, SOFT_SHADOWS, TRANSLUCENT_SHADOWS
from . import defaults
from .model import AreaLight, Camera, CameraPath, DirectionalLight, Mesh, PenumbraProbe, PointLight, Scene, SpotLight

Vec3 = tuple[float, float, float]
MAX_RESOLUTION = 16384


class SceneError(HybridError):
    """A scene file or scene dict that cannot be used."""


class _Strict(BaseModel):
    # allow_inf_nan=False: TOML has `inf` and `nan`, and neither is a usable
    # coordinate, distance, scale or intensity.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _finite(values):
    if not all(math.isfinite(v) for v in values):
        raise ValueError("must be finite numbers")
    return values


def _nonzero(values):
    if not any(values):
        raise ValueError("must be a non-zero vector")
    return values


def _positive(values):
    if not all(v > 0 for v in values):
        raise ValueError("must be positive in every component")
    return values


# Light names become parts of result keys, EXR layer names and file names
# (``shadow_map:sun.visibility``, ``shadow_map-sun.d.png``).
LIGHT_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]*$"


class CameraSpec(_Strict):
    eye: Vec3
    target: Vec3
    up: Vec3 = (0.0, 1.0, 0.0)
    fov: float = Field(45.0, gt=0.0, lt=180.0)
    resolution: tuple[Annotated[int, Field(gt=0, le=MAX_RESOLUTION)], Annotated[int, Field(gt=0, le=MAX_RESOLUTION)]] = (
        640,
        480,
    )
    near: float | None = Field(None, gt=0.0)  # None: a share of far (hybrid.scene.defaults)
    far: float | None = Field(None, gt=0.0)  # None: past the scene's farthest corner

    _check_finite = field_validator("eye", "target", "up")(_finite)
    _check_up = field_validator("up")(_nonzero)


class MeshSpec(_Strict):
    name: str | None = None
    file: str | None = None
    shape: Literal["box", "sphere"] | None = None
    size: Vec3 = (1.0, 1.0, 1.0)
    radius: float = Field(1.0, gt=0.0)
    subdivisions: int = Field(3, ge=0, le=6)
    translate: Vec3 = (0.0, 0.0, 0.0)
    scale: float = Field(1.0, gt=0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)  # degrees about x, then y, then z (after scale, before translate)
    matrix: tuple[tuple[float, float, float, float], ...] | None = None  # 4x4, rows, acting on column vectors: instead of scale/rotate/translate
    opacity: float = Field(1.0, ge=0.0, le=1.0)  # per surface a shadow ray crosses; below 1 calls for translucent shadows

    _check_finite = field_validator("size", "translate", "rotate")(_finite)
    _check_size = field_validator("size")(_positive)

    @field_validator("matrix")
    @classmethod
    def _check_matrix(cls, rows):
        if rows is None:
            return rows
        m = np.asarray(rows, dtype=np.float64)
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise ValueError("must be 4 rows of 4 finite numbers")
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]) or abs(np.linalg.det(m[:3, :3])) < 1e-12:
            raise ValueError("must be an affine transform: last row [0, 0, 0, 1], an invertible 3x3 part")
        return rows


class LightSpec(_Strict):
    name: Annotated[str, Field(pattern=LIGHT_NAME_PATTERN)]
    type: Literal["directional", "spot", "point", "area"]
    direction: Vec3 | None = None
    position: Vec3 | None = None
    target: Vec3 | None = None
    fov: float = Field(60.0, gt=0.0, lt=180.0)
    intensity: float = Field(1.0, ge=0.0)
    shape: Literal["rect", "disk", "sphere"] | None = None  # area lights
    normal: Vec3 | None = None  # rect, disk: the side they emit to
    tangent: Vec3 | None = None  # rect: the direction of its width (default: any perpendicular to normal)
    size: tuple[float, float] | None = None  # rect: width, height
    radius: float | None = None  # disk, sphere

    _check_finite = field_validator("direction", "position", "target", "normal", "tangent")(lambda v: v if v is None else _finite(v))
    _check_direction = field_validator("direction", "normal")(lambda v: v if v is None else _nonzero(v))


class TruthSpec(_Strict):
    """The AO truth's sampling: its keys and their types; absent keys keep the defaults.

    Their limits are checked in one place, where the values become a
    sampling (hybrid.truth.ambient_occlusion.TruthSampling.from_values),
    before anything is rendered.
    """

    tolerance: float | None = None
    min_samples: int | None = None
    max_samples: int | None = None
    samples: int | None = None
    seed: int | None = None
    sequence: str | None = None


class ProbeSpec(_Strict):
    """A penumbra probe (hybrid.scene.model.PenumbraProbe): a round blocker under a disk light."""

    light: str
    blocker: Vec3
    plane: float = 0.0

    _check_finite = field_validator("blocker")(lambda v: _finite(v))


class KeyframeSpec(_Strict):
    eye: Vec3
    target: Vec3

    _check_finite = field_validator("eye", "target")(_finite)


class CameraPathSpec(_Strict):
    """A camera path (hybrid.scene.model.CameraPath): keyframes visited in ``frames`` frames."""

    frames: int = Field(16, ge=2, le=1000)
    keyframes: tuple[KeyframeSpec, ...] = Field(min_length=2)


class SceneSpec(_Strict):
    # A scene's name names its report folder (reports/NAME): no path separators, no "..".
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$")] = "scene"
    techniques: tuple[str, ...] = ()
    options: dict[str, dict[str, bool | int | float | str]] = {}  # technique -> option -> value; --set wins
    effects: tuple[Literal[EFFECTS], ...] | None = None
    ambient: float | None = Field(None, ge=0.0)
    truth: TruthSpec = TruthSpec()
    camera: CameraSpec | None = None  # None: one framing the meshes (hybrid.scene.defaults)
    mesh: tuple[MeshSpec, ...] = Field(min_length=1)
    light: tuple[LightSpec, ...] = ()  # none: a sun from the camera's side
    ao_radius: float | None = Field(None, gt=0.0)  # None: a share of the meshes' size
    penumbra_probe: tuple[ProbeSpec, ...] = ()
    camera_path: CameraPathSpec | None = None


def load_scene_file(path):
    """Read and validate a TOML scene file; raises :class:`SceneError` naming the file and key."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such scene file (run 'hybrid scenes' for the built-in ones)")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise SceneError(f"{path}: not valid TOML: {err}") from None
    except OSError as err:
        raise SceneError(unreadable(path, err)) from None
    data.setdefault("name", path.stem)
    return scene_from_dict(data, source=str(path), base_dir=path.parent)


def scene_from_dict(data, *, source, base_dir=None):
    """Validate a scene dict (the TOML layout) and build the :class:`Scene`."""
    try:
        spec = SceneSpec.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        raise SceneError(f"{source}: {_key_path(first['loc'])}: {_message(first)}") from None
    meshes = tuple(_build_mesh(m, i, source, base_dir) for i, m in enumerate(spec.mesh))
    spec, notes = _with_defaults(spec, meshes, source)
    lights = tuple(_build_light(spec_light, i, source) for i, spec_light in enumerate(spec.light))
    _check_unique_light_names(lights, source)
    camera = _build_camera(spec.camera, source)
    extra = {"ambient": spec.ambient} if spec.ambient is not None else {}
    extra.update(ao_radius=spec.ao_radius, notes=notes)
    if spec.camera_path is not None:
        keys = tuple((np.array(k.eye, dtype=np.float64), np.array(k.target, dtype=np.float64)) for k in spec.camera_path.keyframes)
        extra["camera_path"] = CameraPath(keys, spec.camera_path.frames)
    truth = spec.truth.model_dump(exclude_none=True)  # its limits are checked on load, above this layer (hybrid.api.load_scene)
    probes = tuple(_build_probe(probe, i, lights, source) for i, probe in enumerate(spec.penumbra_probe))
    scene = Scene(name=spec.name, meshes=meshes, camera=camera, lights=lights, techniques=spec.techniques, options=spec.options, effects=_effects(spec), truth=truth, penumbra_probes=probes, **extra)
    return scene.camera_relative()


def _build_probe(spec, index, lights, source):
    """A penumbra probe: its light must be a disk light above the blocker, which must be above the plane."""
    where = f"{source}: penumbra_probe[{index}]"
    light = next((light for light in lights if light.name == spec.light), None)
    if light is None or light.kind != "area" or light.shape != "disk":
        raise SceneError(f"{where}.light: must name a disk area light of the scene, got {spec.light!r}")
    if not light.position[1] > spec.blocker[1] > spec.plane:
        raise SceneError(f"{where}.blocker: must lie between the plane (y = {spec.plane:g}) and the light (y = {light.position[1]:g})")
    return PenumbraProbe(light=spec.light, blocker=np.asarray(spec.blocker, dtype=np.float64), plane=spec.plane)


def _effects(spec):
    """The effects a scene calls for: as listed, else hard shadows for its point-like lights, soft shadows
    for its area lights, and AO where it sets an ambient term."""
    if spec.effects is not None:
        return tuple(spec.effects)
    kinds = {light.type for light in spec.light}
    effects = ((HARD_SHADOWS,) if kinds - {"area"} else ()) + ((SOFT_SHADOWS,) if "area" in kinds else ())
    translucent = kinds - {"area"} and any(mesh.opacity < 1.0 for mesh in spec.mesh)
    return effects + ((AMBIENT_OCCLUSION,) if spec.ambient else ()) + ((TRANSLUCENT_SHADOWS,) if translucent else ())


def _message(error):
    """Pydantic's message for one error, without its "Value error, " prefix."""
    if error["type"] == "string_pattern_mismatch":
        return "must be letters, digits, '-' or '_', starting with a letter or digit"
    return error["msg"].removeprefix("Value error, ")


def _key_path(loc):
    parts = []
    for item in loc:
        parts.append(f"[{item}]" if isinstance(item, int) else ("." if parts else "") + str(item))
    return "".join(parts) or "(top level)"


def _with_defaults(spec, meshes, source):
    """``spec`` with a camera, its planes, a light and the AO radius where the file gives none (hybrid.scene.defaults), and a note for each."""
    notes = []
    camera = spec.camera
    if camera is None:
        chosen, note = defaults.default_camera(meshes, CameraSpec.model_fields["resolution"].default)
        camera = CameraSpec.model_validate(chosen)
        notes.append(f"no camera: {note}")
    _check_view(camera, source)  # the planes and the sun are taken along the view
    if camera.near is None or camera.far is None:
        lo, hi = np.min([m.vertices.min(axis=0) for m in meshes], axis=0), np.max([m.vertices.max(axis=0) for m in meshes], axis=0)
        near, far = defaults.default_planes(np.asarray(camera.eye, dtype=np.float64), camera.target, lo, hi)
        near, far = camera.near or min(near, 0.5 * (camera.far or far)), camera.far or far
        notes.append(f"camera near {near:.3g}, far {far:.3g}: from the scene's extent (set camera.near, camera.far to choose)")
        camera = camera.model_copy(update={"near": near, "far": far})
    light = spec.light
    if not light:
        direction = defaults.default_sun(np.asarray(camera.eye, dtype=np.float64), camera.target, camera.up)
        light = (LightSpec.model_validate({"name": "sun", "type": "directional", "direction": direction}),)
        notes.append(f"no light: a sun 45 degrees up from the camera's right, travelling along ({', '.join(f'{x:.3g}' for x in direction)})")
    ao_radius = spec.ao_radius
    if ao_radius is None:
        ao_radius = defaults.default_ao_radius(meshes)
        if AMBIENT_OCCLUSION in _effects(spec):  # said where it is used
            notes.append(f"AO radius {ao_radius:.3g}: {defaults.AO_RADIUS_SHARE:g} of the meshes' size (set ao_radius to choose)")
    return spec.model_copy(update={"camera": camera, "light": light, "ao_radius": ao_radius}), tuple(notes)


def _check_view(spec, source):
    """Refuse a camera that looks nowhere: its target at its eye, or its up along the view."""
    eye, target, up = (np.array(v, dtype=np.float64) for v in (spec.eye, spec.target, spec.up))
    forward = target - eye
    if not forward.any():
        raise SceneError(f"{source}: camera.target: must differ from camera.eye")
    if np.linalg.norm(np.cross(forward, up)) < 1e-9 * np.linalg.norm(forward) * np.linalg.norm(up):
        raise SceneError(f"{source}: camera.up: must not be parallel to the viewing direction")


def _build_camera(spec, source):
    """The :class:`Camera` of a camera table whose view :func:`_with_defaults` checked."""
    if spec.far <= spec.near:
        raise SceneError(f"{source}: camera.far: must be greater than camera.near ({spec.near})")
    width, height = spec.resolution
    return Camera(*(np.array(v, dtype=np.float64) for v in (spec.eye, spec.target, spec.up)), spec.fov, width, height, spec.near, spec.far)


def _build_mesh(spec, index, source, base_dir):
    key = f"mesh[{index}]"
    if (spec.file is None) == (spec.shape is None):
        raise SceneError(f"{source}: {key}: give exactly one of 'file' or 'shape'")
    from . import shapes  # trimesh's box and icosphere in numpy: a scene of primitives does not import trimesh

    if spec.shape == "box":
        vertices, faces = shapes.box(spec.size)
    elif spec.shape == "sphere":
        vertices, faces = shapes.icosphere(spec.subdivisions, spec.radius)
    else:
        tm = _load_mesh_file(spec.file, key, source, base_dir)
        vertices, faces = tm.vertices, tm.faces
    faces = np.asarray(faces, dtype=np.int64)
    vertices = _placed(np.asarray(vertices, dtype=np.float64), spec, key, source)
    if spec.matrix is not None and np.linalg.det(np.asarray(spec.matrix)[:3, :3]) < 0:
        faces = faces[:, ::-1]  # a mirroring matrix turns the winding: keep the faces' fronts outward
    name = spec.name or (Path(spec.file).stem if spec.file else f"{spec.shape}{index}")
    return Mesh(name=name, vertices=vertices, faces=faces, opacity=spec.opacity)


def _placed(vertices, spec, key, source):
    """The mesh's vertices in the scene: its ``matrix``, else scaled, rotated (x, y, z, degrees), translated."""
    if spec.matrix is not None:
        if spec.scale != 1.0 or any(spec.rotate) or any(spec.translate):
            raise SceneError(f"{source}: {key}.matrix: give either matrix or scale/rotate/translate, not both")
        m = np.asarray(spec.matrix, dtype=np.float64)
        return vertices @ m[:3, :3].T + m[:3, 3]
    from .shapes import rotation

    return (vertices * spec.scale) @ rotation(spec.rotate).T + np.array(spec.translate)


def _load_mesh_file(file, key, source, base_dir):
    path = Path(file) if base_dir is None else Path(base_dir) / file
    if not path.is_file():
        raise SceneError(f"{source}: {key}.file: no such mesh file '{path}'")
    import trimesh

    if path.suffix.lower() == ".obj":
        _check_obj_indices(path, f"{source}: {key}.file")
    try:
        tm = trimesh.load(path, force="mesh", process=False)
    except Exception as err:  # trimesh raises many types for unreadable files
        raise SceneError(f"{source}: {key}.file: cannot read '{path}' as a mesh: {err}") from None
    if len(tm.faces) == 0:
        raise SceneError(f"{source}: {key}.file: '{path}' holds no triangles")
    if tm.faces.min() < 0 or tm.faces.max() >= len(tm.vertices):  # trimesh keeps a PLY's (or OFF's) indices unchecked
        bad = tm.faces.max() if tm.faces.max() >= len(tm.vertices) else tm.faces.min()
        raise SceneError(f"{source}: {key}.file: '{path}' has face index {bad}, outside its {len(tm.vertices)} vertices (they count from 0)")
    if not np.isfinite(tm.vertices).all():
        bad = int((~np.isfinite(tm.vertices)).any(axis=1).sum())
        raise SceneError(f"{source}: {key}.file: '{path}' has {bad} vertices with NaN or inf coordinates")
    return tm


def _check_obj_indices(path, where):
    """Refuse an OBJ face whose vertex index is 0 or past the vertices read so far: OBJ counts from 1 (negative: back from the last)."""
    try:
        text = path.read_text(errors="replace")
    except OSError as err:
        raise SceneError(f"{where}: {unreadable(path, err)}") from None
    vertices = 0
    for number, line in enumerate(text.splitlines(), 1):
        words = line.split()
        if words[:1] == ["v"]:
            vertices += 1
        elif words[:1] == ["f"]:
            for word in words[1:]:
                index = word.split("/")[0]
                if not index.lstrip("-").isdigit() or int(index) == 0 or abs(int(index)) > vertices:
                    raise SceneError(f"{where}: '{path}' line {number}: face index {index!r} is not a vertex (OBJ counts vertices from 1, {vertices} so far)")


def _build_light(spec, index, source):
    key = f"light[{index}]"
    needs = {"directional": ("direction",), "point": ("position",), "spot": ("position", "target"), "area": ("position", "shape")}[spec.type]
    for attribute in needs:
        if getattr(spec, attribute) is None:
            raise SceneError(f"{source}: {key}.{attribute}: required for a {spec.type} light")
    if spec.type == "directional":
        return DirectionalLight(spec.name, np.array(spec.direction, dtype=np.float64), spec.intensity)
    position = np.array(spec.position, dtype=np.float64)
    if spec.type == "area":
        return _area_light(spec, position, key, source)
    if spec.type == "point":
        return PointLight(spec.name, position, spec.intensity)
    target = np.array(spec.target, dtype=np.float64)
    if not (target - position).any():
        raise SceneError(f"{source}: {key}.target: must differ from the light's position")
    return SpotLight(spec.name, position, spec.intensity, target=target, fov=spec.fov)


def _area_light(spec, position, key, source):
    """An :class:`AreaLight`; a zero-sized one, or one missing its shape's keys, is one line naming the key."""
    if spec.shape == "rect":
        if spec.size is None or not all(math.isfinite(v) and v > 0 for v in spec.size):
            raise SceneError(f"{source}: {key}.size: a rect light needs size = [width, height], both positive and finite")
        size = tuple(float(v) for v in spec.size)
    else:
        if spec.radius is None or not (math.isfinite(spec.radius) and spec.radius > 0):
            raise SceneError(f"{source}: {key}.radius: a {spec.shape} light needs a positive, finite radius")
        size = (float(spec.radius),)
    if spec.shape != "sphere" and spec.normal is None:
        raise SceneError(f"{source}: {key}.normal: a {spec.shape} light needs the direction it emits to")
    normal = np.array(spec.normal if spec.normal is not None else (0.0, -1.0, 0.0), dtype=np.float64)
    normal /= np.linalg.norm(normal)
    hint = np.array(spec.tangent, dtype=np.float64) if spec.tangent is not None else np.array([1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 0.0, 1.0])
    tangent = hint - (hint @ normal) * normal
    if np.linalg.norm(tangent) < 1e-9:
        raise SceneError(f"{source}: {key}.tangent: must not be parallel to the normal")
    tangent /= np.linalg.norm(tangent)
    return AreaLight(spec.name, spec.shape, position, normal, tangent, size, spec.intensity)


def _check_unique_light_names(lights, source):
    first = {}
    for index, light in enumerate(lights):
        if light.name in first:
            raise SceneError(
                f"{source}: light[{index}].name: '{light.name}' is already the name of light[{first[light.name]}]; "
                "light names must be unique"
            )
        first[light.name] = index
