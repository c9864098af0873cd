"""The shadow-map family (Williams 1978): depth from the light, a comparison per receiver.

Every member renders one or more maps into one atlas and looks them up with
the same pass; members differ only in how they fit their light frusta:

- ``shadow_map``: one uniform map (:mod:`.shadow_map`);
- ``pssm``: one map per slice of the view frustum (:mod:`.pssm`);
- ``lispsm``: one map with a perspective warp (:mod:`.lispsm`);
- ``cube_map``: six 90-degree faces around a point light (:mod:`.cube_map`);
- ``dual_paraboloid``: two paraboloid hemispheres around a point light (:mod:`.dual_paraboloid`).

Passes: :class:`ShadowMapFitPass` fits the frusta to the receivers the
camera sees, :class:`ShadowMapRenderPass` renders the linear light depth
(a dual-paraboloid map's: the distance to the light);
:class:`ShadowLookupPass` filters the comparisons (nearest, an NxN box, the
hardware's 2x2 bilinear compare, or a rotated, seeded Poisson disk; or, for
a filterable map, reads its blurred moments: VSM, EVSM, MSM,
``shaders/moments.glsl``) and
writes, besides the visibility, each pixel's texel coordinates and map: a
:class:`~hybrid.core.results.HardShadow` result with ``texels=True``, for which
the comparison computes the sampling-error metric d.

Options shared by every member are the fields of :class:`ShadowMapOptions`,
each with its meaning (``hybrid analyze --help`` lists them); biases are in
units of the receiver's texel size.

Per-light bias defaults (:data:`DEFAULT_BIAS`): a texel stores the depth at its
centre and a receiver lies up to sqrt(2)/2 texel from it, where a plane tilted
by alpha is tan(alpha) deeper per unit, so ``slope_bias`` >= 0.71 removes acne
on planes; the constant covers rounding. ``benchmarks/bias_defaults.py``
sweeps a grid: slope 2 beat slope 1 on spot-room (perspective map) and on
long-field (large texels), and equalled it on pillars; a normal offset helped
only long-field's 1024^2 map. Because biases are in local texel sizes, the
same numbers serve both light types.
"""

import math
from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.names import resource
from ...core.graph import METRICS, Accounting, Deferred, Pass, run_pass
from ...raster.gbuffer import GBufferPass
from ...raster.gl import check_texture_size, deferred_read
from ...raster.light_space import FITTED_TO
from ...raster.shader_loader import load_program
from ...scene.transforms import gl_matrix
from ..hard_shadow import HardShadowTechnique
from ..technique import check_one_of, option
from .camera_path import along_path

DEPTH_SHADER = "shadow_depth"
LOOKUP_SHADER = "shadow_lookup"
FILTERS = {"none": 0, "pcf": 1, "bilinear": 2, "poisson": 3, "pcss": 5, "vsm": 6, "evsm": 7, "msm": 8}  # 4: a user's shader (user_shader.py)
#: The filterable maps, by the MOMENTS their maps store (shaders/moments.glsl).
MOMENT_FILTERS = {"vsm": 1, "evsm": 2, "msm": 3}
BLUR_SHADER = "moment_blur"
MAX_SPLITS = 8
MAX_POISSON_SAMPLES = 64
# Cleared value of the map: farther than any geometry, so empty texels never shadow.
EMPTY_DEPTH = 3.0e38
DEFAULT_BIAS = {
    "directional": {"constant_bias": 0.5, "slope_bias": 2.0, "normal_offset": 0.0},
    "spot": {"constant_bias": 0.5, "slope_bias": 2.0, "normal_offset": 0.0},
    "area": {"constant_bias": 0.5, "slope_bias": 2.0, "normal_offset": 0.0},  # a perspective map from its centre, as a spot's
    "point": {"constant_bias": 0.5, "slope_bias": 2.0, "normal_offset": 0.0},  # six perspective faces, as a spot's
}


@dataclass(frozen=True)
class ShadowMapOptions:
    size: int = option(2048, "texels per side of each map")
    constant_bias: float | None = option(None, "depth bias in texels (rounding, rasterisation); None: per light type")
    slope_bias: float | None = option(None, "depth bias in texels per unit tan(alpha); None: per light type")
    normal_offset: float | None = option(None, "lookup point moved along the normal, in texels; None: per light type")
    max_slope: float = option(10.0, "tan(alpha) is clamped here in the slope bias (grazing light)")
    filter: str = option("none", "none | pcf (NxN box) | bilinear (hardware 2x2 compare) | poisson (rotated disk) | pcss (area lights) | vsm | evsm | msm (filterable moment maps)")
    filter_width: int = option(3, "PCF box width / Poisson disk diameter / a moment map's blur, in texels")
    samples: int = option(16, f"Poisson disk taps (1 to {MAX_POISSON_SAMPLES})")
    evsm_positive: float = option(40.0, "EVSM's positive exponent c+ (float32 overflows beyond about 42)")
    evsm_negative: float = option(5.0, "EVSM's negative exponent c-")
    min_variance: float = option(1e-5, "VSM/EVSM variance floor, in squared depth-range units")
    moment_bias: float = option(3e-5, "MSM's moment bias alpha (Peters & Klein 2015)")

    def __post_init__(self):
        check_one_of("filter", self.filter, FILTERS)
        if self.size < 1 or self.filter_width < 1 or not 1 <= self.samples <= MAX_POISSON_SAMPLES:
            raise ValueError(f"size and filter_width must be >= 1 and samples in 1..{MAX_POISSON_SAMPLES}")
        if not (0.0 < self.evsm_positive <= 42.0 and 0.0 < self.evsm_negative <= 42.0):
            raise ValueError(f"evsm_positive and evsm_negative must lie in (0, 42] (exp(2 c) must fit float32), got {self.evsm_positive}, {self.evsm_negative}")
        if not (0.0 <= self.min_variance < 1.0 and 0.0 <= self.moment_bias < 1.0):
            raise ValueError("min_variance and moment_bias must lie in [0, 1)")

    @property
    def moments(self):
        """0 for a depth map; 1, 2, 3 for the moments of VSM, EVSM, MSM."""
        return MOMENT_FILTERS.get(self.filter, 0)

    def biases(self, light):
        """The three biases used for ``light``: given values, else the light type's defaults."""
        defaults = DEFAULT_BIAS[light.kind]
        return {key: defaults[key] if getattr(self, key) is None else getattr(self, key) for key in defaults}


@dataclass
class ShadowMapSet:
    """Rendered maps: an atlas of tiles, one per split, with their frusta."""

    color: object  # R32F linear light depth
    depth: object  # the depth attachment, for the hardware compare
    frusta: list
    depth_ranges: list  # (near, far) light depths each map's moments normalise (filterable maps)
    tiles: list  # (x, y) texel offset of each tile
    split_far: list  # view depth where each split ends (inf for the last)
    size: int
    atlas_size: tuple


class ShadowMapFamily(HardShadowTechnique):
    """Base of the shadow-map techniques: subclasses implement :meth:`fit`."""

    Options = ShadowMapOptions
    texels = True  # the lookup writes texel coordinates and the split: the comparison computes d

    def fit(self, frame, light, positions, coverage, depth):
        """(frusta, split_far): the light frusta and the view depth where each ends."""
        raise NotImplementedError

    def fitted_to(self, light):
        """What :meth:`fit` fits ``light``'s frusta to, in words (the fit pass's derived setting)."""
        return FITTED_TO.get(light.kind, "the scene's box")

    map_count = 1  # maps per light in the atlas (PSSM: its splits)
    cube = False  # True: the lookup picks a map by the direction from the light (a cube map's faces), not by view depth
    # Nonzero: a dual-paraboloid map's two hemispheres, picked by direction; the shaders' PARABOLOID define (dual_paraboloid.py).
    paraboloid = 0
    casters = "all"  # the triangles the depth map holds (Frame.triangle_buffer): a deep shadow map's are the opaque ones
    layer_count = 0  # translucent layers the lookup multiplies in (a deep shadow map's); their resource is <t>:<light>.layers

    def atlas_shape(self):
        """(width, height) in texels of the atlas that holds this technique's maps of one light."""
        return atlas_layout(self.map_count, self.options.size)[0]

    def map_defines(self):
        """The defines the depth and lookup shaders take beyond the family's own: a dual-paraboloid map's PARABOLOID, else none."""
        return {"PARABOLOID": self.paraboloid} if self.paraboloid else {}

    def lookup_program(self, ctx, defines):
        """The lookup program with ``defines``; a user's shader technique swaps in its own filter."""
        return load_program(ctx, LOOKUP_SHADER, defines)

    def light_passes(self, light):
        return [
            ShadowMapFitPass(self, light),
            ShadowMapRenderPass(self, light),
            ShadowLookupPass(self, light),
        ]

    def light_outputs(self, light):
        return (resource(self.name, "split", light.name),)

    def passes(self, scene, settings):
        # A scene with a camera path: the flicker of this technique's maps along it, per directional light.
        path = [PathFlickerPass(self, light, scene.camera_path) for light in self._path_lights(scene)]
        return super().passes(scene, settings) + path

    def outputs(self, scene):
        return super().outputs(scene) + [resource(self.name, "flicker", light.name) for light in self._path_lights(scene)]

    def _path_lights(self, scene):
        """The lights whose maps follow the camera (directional: fitted to what it sees), where the scene has a camera path."""
        return [light for light in self.lights(scene) if scene.camera_path and light.kind == "directional"]


class PathFlickerPass(Pass):
    """The technique's flicker along the scene's camera path (:mod:`hybrid.techniques.shadow_maps.camera_path`): analysis, not cost."""

    accounting = Accounting.ANALYSIS

    def __init__(self, technique, light, path):
        self.technique, self.light, self.path = technique, light, path
        self.name = resource(technique.name, "path", light.name)
        self.result = names.result_key(technique.name, light.name)
        self.description = f"refit the {technique.name} maps of '{light.name}' at each of {path.frames} frames of the camera path; count what flickers"
        self.inputs = (names.TEXTURES, names.receivers(light.name), names.truth_visibility(light.name))
        self.outputs = (resource(technique.name, "flicker", light.name),)

    def execute(self, frame, inputs):
        textures, mask, truth = (inputs[name] for name in self.inputs)
        fit, render = ShadowMapFitPass(self.technique, self.light), ShadowMapRenderPass(self.technique, self.light)

        def look_up(moving, camera):  # this frame's maps, refitted to what ``camera`` sees, at the scene camera's pixels
            gbuffer = run_pass(GBufferPass(), moving, {})
            frusta = run_pass(fit, moving, gbuffer)[fit.outputs[0]]
            maps = run_pass(render, moving, {render.inputs[0]: frusta})[render.outputs[0]]
            lookup = ShadowLookupPass(self.technique, self.light, split_camera=camera)
            return run_pass(lookup, frame, {names.TEXTURES: textures, lookup.inputs[1]: maps})[lookup.outputs[0]]

        measured = along_path(frame, self.path, mask, truth[mask] >= 0.5, look_up)
        metrics = {
            "flicker_total": measured["flicker_total"],
            "flicker_max": max(measured["flicker"]),
            "path_frames": measured["frames"],
            "path_misclassified_mean": float(np.mean(measured["misclassified"])),
        }
        return {self.outputs[0]: measured["flips"], METRICS: metrics}


def atlas_layout(count, size):
    """((width, height) of an atlas of ``count`` square maps of ``size``, [(x, y) of each tile])."""
    columns = math.ceil(math.sqrt(count))
    rows = math.ceil(count / columns)
    tiles = [((i % columns) * size, (i // columns) * size) for i in range(count)]
    return (columns * size, rows * size), tiles


class ShadowMapFitPass(Pass):
    """Fit the light frusta to the receivers the camera sees.

    Setup, not cost: hybrid fits on the CPU over every read-back G-buffer
    point, where an engine would reduce the depth buffer on the GPU; its time
    is reported apart (``time_ms.setup``) so it does not distort the
    technique's cost.
    """

    accounting = Accounting.SETUP

    def __init__(self, technique, light):
        self.technique, self.light = technique, light
        self.name = resource(technique.name, "fit", light.name)
        self.result = names.result_key(technique.name, light.name)
        self.description = f"fit the {technique.name} frusta of '{light.name}' to the visible receivers"
        self.inputs = (names.POSITION, names.COVERAGE, names.DEPTH)
        self.outputs = (resource(technique.name, "frusta", light.name),)
        self.derived = (f"the frusta of '{light.name}': {technique.fitted_to(light)}",)

    def execute(self, frame, inputs):
        frusta, split_far = self.technique.fit(frame, self.light, inputs[names.POSITION], inputs[names.COVERAGE], inputs[names.DEPTH])
        metrics = {"split_boundaries": [float(f) for f in split_far[:-1]]} if len(frusta) > 1 and not (self.technique.cube or self.technique.paraboloid) else {}
        return {self.outputs[0]: (frusta, split_far), METRICS: metrics}


class ShadowMapRenderPass(Pass):
    accounting = Accounting.RENDER

    def __init__(self, technique, light):
        self.technique, self.light = technique, light
        self.name = resource(technique.name, "render", light.name)
        self.result = names.result_key(technique.name, light.name)
        self.description = f"render the {technique.name} depth maps of '{light.name}' into one atlas"
        self.inputs = (resource(technique.name, "frusta", light.name),)
        self.outputs = (resource(technique.name, "map", light.name),)

    def execute(self, frame, inputs):
        ctx, options = frame.gl, self.technique.options
        size, moments = options.size, options.moments
        frusta, split_far = inputs[self.inputs[0]]
        atlas, tiles = atlas_layout(len(frusta), size)
        check_texture_size(ctx, *atlas, f"{self.technique.name} map atlas ({len(frusta)} maps of {size}^2)")
        fbo = frame.gl_object(self, (atlas, moments), lambda: _atlas_framebuffer(ctx, atlas, 4 if moments else 1))
        program = load_program(ctx, DEPTH_SHADER, {"MOMENTS": moments, **self.technique.map_defines()})
        ranges = [f.depth_range(frame.scene.bounds()) for f in frusta]
        fbo.use()
        fbo.clear(*(empty_moments(options) if moments else (EMPTY_DEPTH, 0.0, 0.0, 0.0)), depth=1.0)
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)
        vao = frame.triangle_vao(program, self.technique.casters)
        if vao is not None:  # no caster of its kind (a deep map's scene of glass alone): the cleared map is the answer
            for frustum, tile, depth_range in zip(frusta, tiles, ranges):
                fbo.viewport = (*tile, size, size)
                program["light_view"].write(gl_matrix(frustum.view))
                if "light_projection" in program:  # a paraboloid is no matrix: its vertex stage does without
                    program["light_projection"].write(gl_matrix(frustum.projection))
                for name, value in (("depth_range", depth_range), ("evsm_exponents", (options.evsm_positive, options.evsm_negative))):
                    if name in program:  # the compiler drops what a kind of map does not use
                        program[name].value = value
                vao.render()
        fbo.viewport = (0, 0, *atlas)
        color = _blurred(frame, self, fbo.color_attachments[0], atlas, options) if moments else fbo.color_attachments[0]
        maps = ShadowMapSet(color, fbo.depth_attachment, frusta, ranges, tiles, list(split_far), size, atlas)
        return {self.outputs[0]: maps}


def empty_moments(options):
    """The moments of a texel no geometry covers: those of the farthest depth, z = 1."""
    if options.moments == 2:
        positive, negative = math.exp(options.evsm_positive), -math.exp(-options.evsm_negative)
        return positive, positive * positive, negative, negative * negative
    return (1.0, 1.0, 0.0, 0.0) if options.moments == 1 else (1.0, 1.0, 1.0, 1.0)


def _blurred(frame, owner, moments, atlas, options):
    """``moments`` after the separable box pre-filter of ``filter_width`` texels, within each tile (shaders/moment_blur.glsl)."""
    ctx = frame.gl
    program = load_program(ctx, BLUR_SHADER, {"KERNEL": options.filter_width})
    targets = [frame.gl_object(owner, ("blur", axis, atlas), lambda: _moment_framebuffer(ctx, atlas)) for axis in (0, 1)]
    source = moments
    for axis, target in enumerate(targets):
        target.use()
        source.use(0)
        program["moments"].value = 0
        program["axis"].value = (1, 0) if axis == 0 else (0, 1)
        program["map_size"].value = float(options.size)
        ctx.disable(ctx.DEPTH_TEST)
        frame.fullscreen_vao(program).render(vertices=3)
        source = target.color_attachments[0]
    return source


def _moment_framebuffer(ctx, atlas):
    color = ctx.texture(atlas, 4, dtype="f4")
    color.filter = (ctx.LINEAR, ctx.LINEAR)
    color.repeat_x = color.repeat_y = False
    return ctx.framebuffer(color_attachments=[color])


def _atlas_framebuffer(ctx, atlas, components=1):
    color = ctx.texture(atlas, components, dtype="f4")
    color.filter = (ctx.NEAREST, ctx.NEAREST)
    depth = ctx.depth_texture(atlas)
    depth.compare_func = "<="
    depth.filter = (ctx.LINEAR, ctx.LINEAR)
    return ctx.framebuffer(color_attachments=[color], depth_attachment=depth)


class ShadowLookupPass(Pass):
    """Look the maps up at every G-buffer point.

    ``split_camera``, if given, is the camera whose view depth picks a
    point's split, where the maps were made for another camera than the
    G-buffer's (a camera path: :mod:`hybrid.techniques.shadow_maps.camera_path`).
    """

    accounting = Accounting.RENDER

    def __init__(self, technique, light, split_camera=None):
        self.technique, self.light, self.split_camera = technique, light, split_camera
        name = technique.name
        # A lookup for another camera is a pass of its own: its render target is not the technique's.
        self.name = resource(name, "lookup" if split_camera is None else "path_lookup", light.name)
        self.result = names.result_key(name, light.name)
        self.description = f"filter the depth comparisons of every G-buffer point ({technique.options.filter})"
        layers = (resource(name, "layers", light.name),) if technique.layer_count else ()
        self.inputs = (names.TEXTURES, resource(name, "map", light.name), *layers)
        self.outputs = tuple(resource(name, what, light.name) for what in ("visibility", "texel", "split"))

    def options(self):
        return self.technique.options.biases(self.light)

    def execute(self, frame, inputs):
        ctx, camera, options = frame.gl, frame.scene.camera, self.technique.options
        maps, textures = inputs[self.inputs[1]], inputs[names.TEXTURES]
        defines = {
            "FILTER": FILTERS[options.filter],
            "KERNEL": options.filter_width,
            "SAMPLES": options.samples,
            "DIRECTIONAL": int(self.light.kind == "directional"),
            "CUBE": int(self.technique.cube),
            "SPLIT_CAMERA": int(self.split_camera is not None),
            "MAX_SPLITS": MAX_SPLITS,
            "EMPTY_DEPTH": EMPTY_DEPTH,
            "LAYERS": self.technique.layer_count,
            **self.technique.map_defines(),
        }
        program = self.technique.lookup_program(ctx, defines)
        self._set_uniforms(program, maps, frame.seed)
        if self.split_camera is not None and "camera_view" in program:  # one split: nothing to pick
            program["camera_view"].write(gl_matrix(self.split_camera.view_matrix()))
        fbo = frame.gl_object(self, (camera.width, camera.height), lambda: _lookup_framebuffer(ctx, camera))
        fbo.use()
        bound = [textures.position, textures.normal, maps.color, maps.depth]
        if self.technique.layer_count:  # a deep shadow map's translucent layers: unit 4
            layers = inputs[self.inputs[2]]
            bound.append(layers.texture)
            program["layer_tile"].write(np.array(layers.tiles, dtype=np.float32).tobytes())
        for unit, texture in enumerate(bound):
            texture.use(unit)
        ctx.disable(ctx.DEPTH_TEST)
        frame.fullscreen_vao(program).render(vertices=3)
        result = deferred_read(fbo.color_attachments[0], 4)  # read back after timing: analysis, not the technique
        parts = (Deferred(lambda: result()[..., 0]), Deferred(lambda: result()[..., 1:3]), Deferred(lambda: result()[..., 3]))
        return dict(zip(self.outputs, parts))

    def _set_uniforms(self, program, maps, seed):
        options, light = self.technique.options, self.light
        count = len(maps.frusta)
        pad = MAX_SPLITS - count
        values = {
            "positions": 0,
            "normals": 1,
            "shadow_atlas": 2,
            "depth_atlas": 3,
            "layer_atlas": 4,
            "split_count": count,
            "map_size": float(maps.size),
            "atlas_size": tuple(float(v) for v in maps.atlas_size),
            "max_slope": options.max_slope,
            "seed": seed % 2**32,
            "light_size": float(getattr(light, "extent", 0.0)),
            "evsm_exponents": (options.evsm_positive, options.evsm_negative),
            "min_variance": options.min_variance,
            "moment_bias": options.moment_bias,
            **options.biases(light),
        }
        if light.kind == "directional":
            values["to_light"] = tuple(-light.direction / np.linalg.norm(light.direction))
        else:
            values["light_position"] = tuple(light.position)
        for name, value in values.items():
            if name in program:
                program[name].value = value
        matrices = [f.matrix for f in maps.frusta] + [np.eye(4)] * pad
        arrays = {
            "light_view": gl_matrix(maps.frusta[0].view),
            "split_view": b"".join(gl_matrix(m) for m in [f.view for f in maps.frusta] + [np.eye(4)] * pad),
            "split_matrix": b"".join(gl_matrix(m) for m in matrices),
            "split_tile": np.array(maps.tiles + [(0, 0)] * pad, dtype=np.float32).tobytes(),
            "split_far": np.array([min(f, EMPTY_DEPTH) for f in maps.split_far] + [EMPTY_DEPTH] * pad, dtype=np.float32).tobytes(),
            "split_depth_range": np.array(list(maps.depth_ranges) + [(0.0, 1.0)] * pad, dtype=np.float32).tobytes(),
            "poisson_disk": poisson_disk(options.samples, seed).astype(np.float32).tobytes(),
        }
        for name, data in arrays.items():
            if name in program:  # the compiler drops what a filter does not use
                program[name].write(data)


def _lookup_framebuffer(ctx, camera):
    return ctx.framebuffer(color_attachments=[ctx.texture((camera.width, camera.height), 4, dtype="f4")])


def poisson_disk(count, seed, candidates=32):
    """``count`` well-spread points in the unit disk (Mitchell's best candidate), reproducible from ``seed``."""
    rng = np.random.default_rng(seed)
    points = np.zeros((0, 2))
    for _ in range(count):
        radius = np.sqrt(rng.random(candidates))
        angle = rng.random(candidates) * 2 * np.pi
        trial = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
        if len(points) == 0:
            points = trial[:1]
            continue
        spacing = np.linalg.norm(trial[:, None] - points[None], axis=-1).min(axis=1)
        points = np.vstack([points, trial[np.argmax(spacing)]])
    return points
