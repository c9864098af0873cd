"""The ambient-occlusion family: screen-space AO measured against ray-traced AO.

Every member (``ssao``, ``hbao``, ``gtao`` in :mod:`hybrid.techniques`)
estimates AO under a :class:`Definition` of its own: a weighting of the
hemisphere (uniform or cosine), a falloff of occluders with distance, and a
radius r (``reference.ambient_occlusion`` defines each). :class:`AOTechnique`
gives every member the same comparison, the one DESIGN.md asks for:

- the ray-traced truth under the technique's *own* definition
  (``truth.ao.<definition>``, e.g. ``truth.ao.cosine``), and under the
  *classic* one, uniform with no falloff (``truth.ao``), each with its
  per-pixel standard error, traced at the G-buffer's own points;
- the *estimator error*: technique minus its own truth (``<t>.error``),
  summarised as MAE, RMSE, mean error, SSIM (scikit-image) of the AO image
  and FLIP (Andersson et al. 2020) of the AO-shaded images; the error in
  the halo region (``ao.halo_region``: surfaces within the kernel's screen
  radius of a nearer surface more than r in front, where screen-space AO
  draws halos) and elsewhere, apart;
- the *definitional bias*: own truth minus classic truth, what a perfect
  estimator of the technique's definition still differs from the classic
  AO; and the total error against the classic truth;
- *unresolved*: a pixel whose error is below twice the truth's standard
  error (``<t>.unresolved``), and a summary error below twice what the
  truth's noise alone would give (:func:`error_summary`), is reported as
  ``"unresolved"``, not as a number.

Truths of the same definition are one pass, shared by the techniques that
use it; all truths use the same seed, so their difference (the definitional
bias) has correlated, small noise.

References: L. Bavoil, M. Sainz, "Screen space ambient occlusion", NVIDIA
2008; M. Mittring, "Finding next gen: CryEngine 2", SIGGRAPH 2007 course;
L. Bavoil, M. Sainz, R. Dimitrov, "Image-space horizon-based ambient
occlusion", SIGGRAPH 2008 talks; J. Jimenez, X. Wu, A. Pesce, A. Jarabo,
"Practical real-time strategies for accurate indirect occlusion", SIGGRAPH
2016 course; Z. Wang et al., "Image quality assessment: from error
visibility to structural similarity", IEEE TIP 13(4), 2004; P. Andersson
et al., "FLIP: a difference evaluator for alternating images", HPG 2020.
"""

from dataclasses import asdict, dataclass

import numpy as np

from reference import adaptive_ambient_occlusion

from . import gbuffer
from .graph import METRICS, Pass
from .screen_space_ao import MAX_RADIUS_FRACTION, AOResolvePass, pixels_per_unit
from .shading import BACKGROUND
from .technique import Technique, option

DEFAULT_RADIUS = 1.0
CLASSIC_TRUTH = "truth.ao"
HALO_REGION = "ao.halo_region"
UNRESOLVED = "unresolved"
# An error below this many truth standard errors is unresolved (DESIGN.md).
RESOLUTION_FACTOR = 2.0
# The ambient light AO-shaded images are lit by: a uniform white sky.
SKY = 1.0


@dataclass(frozen=True)
class Definition:
    """What an AO value means: weighting, falloff and radius (``reference.ambient_occlusion``)."""

    weighting: str = "uniform"
    falloff: str = "none"
    radius: float = DEFAULT_RADIUS

    def classic(self):
        """The classic definition at the same radius: uniform weighting, no falloff."""
        return Definition("uniform", "none", self.radius)

    @property
    def truth(self):
        """Name of this definition's truth (a result key and resource prefix): ``truth.ao.cosine``, ..."""
        parts = []
        if (self.weighting, self.falloff) != ("uniform", "none"):
            parts.append(self.weighting if self.falloff == "none" else f"{self.weighting}-{self.falloff}")
        if self.radius != DEFAULT_RADIUS:
            parts.append(f"r{self.radius:g}")
        return ".".join([CLASSIC_TRUTH, "-".join(parts)]) if parts else CLASSIC_TRUTH


@dataclass(frozen=True)
class TruthSampling:
    """How the AO truth samples: adaptive, until a pixel's standard error is at most ``tolerance``.

    The defaults give a truth whose RMS standard error is about 0.008 on the
    built-in scenes (250 to 330 rays per pixel on average on pillars, 3 to 5 s
    per definition at 640x480 on 2 cores), so MAEs above about 0.013 (twice
    the noise floor sqrt(2/pi) * 0.008) are resolved: the techniques' MAEs on
    spot-room, long-field and corner-room are; pillars' (~0.007, mostly open
    ground) are not, its RMSEs are. Tighten ``tolerance`` (and raise
    ``max_samples``) for finer comparisons.
    """

    tolerance: float = 0.01
    min_samples: int = 32
    batch: int = 32
    max_samples: int = 2048
    sequence: str = "sobol"


DEFAULT_TRUTH = TruthSampling()


@dataclass(frozen=True)
class AOOptions:
    """Options every AO technique has."""

    radius: float = option(DEFAULT_RADIUS, "AO radius r in world units: occluders farther away do not count")
    blur: bool = option(True, "depth-aware box blur over the 4x4 noise tile")

    def __post_init__(self):
        if not self.radius > 0.0:
            raise ValueError(f"radius must be positive, got {self.radius}")


class AOTechnique(Technique):
    """Base of the screen-space AO techniques: the comparison of the module docstring.

    Subclasses set ``Options`` (an :class:`AOOptions`) and implement
    :meth:`definition` and :meth:`render_pass` (a
    :class:`hybrid.screen_space_ao.ScreenSpaceAOPass` writing
    ``<name>.raw``). ``truth`` says how the truth samples; techniques that
    share a definition share its truth pass, so give them the same.
    """

    def __init__(self, options=None, truth=DEFAULT_TRUTH):
        super().__init__(options)
        self.truth = truth

    @classmethod
    def supports(cls, light):
        """AO needs no light: it applies to every scene, whatever its lights."""
        return True

    def definition(self):
        raise NotImplementedError

    def render_pass(self, settings):
        raise NotImplementedError

    def graph(self, scene, settings):
        own = self.definition()
        truths = {d.truth: d for d in (own, own.classic())}
        passes = [self.render_pass(settings), AOResolvePass(self), AOShadePass(self.name, f"{self.name}.ao")]
        requested = [f"{self.name}.ao", f"{self.name}.image", f"{self.name}.error", f"{self.name}.unresolved"]
        for definition in truths.values():
            passes.append(AOTruthPass(definition, self.truth, settings.seed))
            passes.append(AOShadePass(definition.truth, f"{definition.truth}.ao"))
            requested += [f"{definition.truth}.{what}" for what in (*AOTruthPass.WHAT, "image")]
        passes += [HaloRegionPass(own.radius), AOComparisonPass(self.name, own)]
        requested.append(halo_region(own.radius))
        return passes, requested


def halo_region(radius):
    """Resource name of the halo region of radius r: ``ao.halo_region`` (default r) or ``ao.halo_region.r2``."""
    return HALO_REGION if radius == DEFAULT_RADIUS else f"{HALO_REGION}.r{radius:g}"


# -- passes -------------------------------------------------------------------


class AOTruthPass(Pass):
    """Ray-traced AO of one definition at every covered G-buffer point, with its standard error."""

    WHAT = ("ao", "stderr", "samples")
    counts_as_cost = True
    reusable = True  # depends on the scene and seed only: a sweep traces it once

    def __init__(self, definition, sampling, seed):
        self.definition, self.sampling, self.seed = definition, sampling, seed
        self.name = self.result = definition.truth
        d = definition
        self.description = (
            f"trace {d.weighting}-weighted AO rays, falloff {d.falloff}, radius {d.radius:g}, "
            f"until stderr <= {sampling.tolerance:g} or {sampling.max_samples} rays (Embree)"
        )
        self.inputs = (gbuffer.POSITION, gbuffer.NORMAL, gbuffer.COVERAGE)
        self.outputs = tuple(f"{self.name}.{what}" for what in self.WHAT)

    def options(self):
        return {**asdict(self.definition), **asdict(self.sampling), "seed": self.seed}

    def execute(self, frame, inputs):
        coverage = inputs[gbuffer.COVERAGE]
        estimate = adaptive_ambient_occlusion(
            frame.trace_scene,
            inputs[gbuffer.POSITION][coverage],
            inputs[gbuffer.NORMAL][coverage],
            tolerance=self.sampling.tolerance,
            max_samples=self.sampling.max_samples,
            min_samples=self.sampling.min_samples,
            batch=self.sampling.batch,
            radius=self.definition.radius,
            weighting=self.definition.weighting,
            falloff=self.definition.falloff,
            sequence=self.sampling.sequence,
            seed=self.seed,
        )
        layers = {}
        for what, values, sky in zip(self.WHAT, (estimate.ao, estimate.stderr, estimate.samples), (1.0, 0.0, 0.0)):
            layer = np.full(coverage.shape, sky, dtype=np.float32)
            layer[coverage] = values
            layers[f"{self.name}.{what}"] = layer
        return {**layers, METRICS: _truth_metrics(estimate)}


def _truth_metrics(estimate):
    """Ray counts and the truth's own uncertainty (rays_per_s is added from the pass's timing)."""
    if not estimate.samples.size:
        return {"rays": 0}
    return {
        "rays": estimate.rays,
        "samples_mean": float(estimate.samples.mean()),
        "samples_max": int(estimate.samples.max()),
        "stderr_max": float(estimate.stderr.max()),
        "stderr_rms": float(np.sqrt(np.mean(estimate.stderr**2))),
    }


class AOShadePass(Pass):
    """``<source>.image``: the G-buffer lit by a uniform sky, attenuated by an AO image.

    Linear RGB ``albedo * SKY * AO``, the background in the report's colour:
    the image AO is made for, and what FLIP compares.
    """

    def __init__(self, source, ao_resource):
        self.name = f"{source}.shade"
        self.description = f"shade the G-buffer with {ao_resource} under a uniform sky"
        self.inputs = (ao_resource, gbuffer.COVERAGE)
        self.outputs = (f"{source}.image",)

    def execute(self, frame, inputs):
        ao, coverage = inputs[self.inputs[0]], inputs[gbuffer.COVERAGE]
        image = np.empty((*coverage.shape, 3), dtype=np.float32)
        image[:] = BACKGROUND
        image[coverage] = (frame.scene.albedo * SKY * ao[coverage])[:, None]
        return {self.outputs[0]: image}


class HaloRegionPass(Pass):
    """Pixels where screen-space AO draws halos: around a nearer surface that cannot occlude them.

    A depth jump is a pair of neighbouring surface pixels whose linear
    depths differ by more than r: within r in 3D the nearer surface cannot
    occlude the farther, yet a screen-space kernel around a far pixel sees
    it. The region holds the far pixels within the kernel's screen radius
    (r projected at the pixel's depth) of the nearest pixel on the near side
    of a jump that is more than r in front of them.
    """

    def __init__(self, radius):
        self.radius = radius
        self.name = halo_region(radius)
        self.description = f"far-side pixels within the kernel's screen radius of a depth jump > {radius:g}"
        self.inputs = (gbuffer.DEPTH, gbuffer.COVERAGE)
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        from scipy.ndimage import distance_transform_edt

        coverage = inputs[gbuffer.COVERAGE]
        depth = np.where(coverage, inputs[gbuffer.DEPTH], np.inf).astype(np.float64)
        near_side = _near_side_of_jumps(depth, self.radius)
        if not near_side.any():
            return {self.name: np.zeros_like(coverage)}
        distance, (rows, cols) = distance_transform_edt(~near_side, return_indices=True)
        camera = frame.scene.camera
        with np.errstate(divide="ignore"):
            reach = np.minimum(self.radius * pixels_per_unit(camera) / depth, MAX_RADIUS_FRACTION * camera.height)
        behind = depth > depth[rows, cols] + self.radius
        return {self.name: coverage & behind & (distance <= reach)}


def _near_side_of_jumps(depth, radius):
    """(H, W) bool: surface pixels with a surface 4-neighbour more than ``radius`` farther (sky is no surface)."""
    near = np.zeros(depth.shape, dtype=bool)
    for axis in (0, 1):
        first, second = _slices(axis, 0), _slices(axis, 1)
        a, b = depth[first], depth[second]
        both = np.isfinite(a) & np.isfinite(b)
        with np.errstate(invalid="ignore"):  # sky next to sky: inf - inf
            near[first] |= both & (b - a > radius)
            near[second] |= both & (a - b > radius)
    return near


def _slices(axis, offset):
    """Index of all rows (or columns) but the last (offset 0) or the first (offset 1)."""
    part = slice(None, -1) if offset == 0 else slice(1, None)
    return (part, slice(None)) if axis == 0 else (slice(None), part)


class AOComparisonPass(Pass):
    """A technique's AO against the truth of its definition and the classic truth."""

    def __init__(self, technique, definition):
        self.technique, self.definition = technique, definition
        own, classic = definition.truth, definition.classic().truth
        self.name = f"{technique}.compare"
        self.result = technique
        self.description = f"{technique} against {own} (estimator error) and {classic} (definitional bias)"
        self.inputs = (
            f"{technique}.ao",
            f"{own}.ao",
            f"{own}.stderr",
            f"{classic}.ao",
            f"{classic}.stderr",
            halo_region(definition.radius),
            gbuffer.COVERAGE,
            f"{technique}.image",
            f"{own}.image",
        )
        self.outputs = (f"{technique}.error", f"{technique}.unresolved")

    def options(self):
        return {"definition": asdict(self.definition), "truth": self.definition.truth}

    def execute(self, frame, inputs):
        ao, own, own_se, classic, classic_se, halo, coverage, image, own_image = (inputs[name] for name in self.inputs)
        error = np.where(coverage, ao.astype(np.float64) - own, 0.0)
        unresolved = coverage & (np.abs(error) < RESOLUTION_FACTOR * own_se)
        metrics = {
            **error_summary(ao, own, own_se, coverage),
            **{f"{k}_halo": v for k, v in error_summary(ao, own, own_se, coverage & halo, signed=False).items()},
            **{f"{k}_interior": v for k, v in error_summary(ao, own, own_se, coverage & ~halo, signed=False).items()},
            **{f"{k}_classic": v for k, v in error_summary(ao, classic, classic_se, coverage).items()},
            **{f"definitional_bias_{k}": v for k, v in error_summary(own, classic, np.hypot(own_se, classic_se), coverage).items()},
            "ssim": masked_ssim(own, ao, coverage),
            "flip": masked_flip(own_image, image, coverage),
            "halo_fraction": _fraction(halo & coverage, coverage),
            "unresolved_fraction": _fraction(unresolved, coverage),
            "truth_stderr_rms": _rms(own_se[coverage]),
        }
        return {self.outputs[0]: error.astype(np.float32), self.outputs[1]: unresolved, METRICS: metrics}


# -- metrics ------------------------------------------------------------------


def error_summary(test, truth, stderr, mask, *, signed=True):
    """MAE, RMSE (and the mean error) of ``test - truth`` over ``mask``, each a number or ``"unresolved"``.

    Each is compared with its *noise floor*, what the truth's noise alone
    (standard error s per pixel) gives a perfect technique: sqrt(2/pi) mean(s)
    for the MAE, RMS(s) for the RMSE, RMS(s)/sqrt(n) for the mean error. One
    below twice its floor is unresolved (DESIGN.md).
    """
    if not mask.any():
        return {"mae": None, "rmse": None, **({"mean_error": None} if signed else {})}
    error = test[mask].astype(np.float64) - truth[mask]
    s = stderr[mask].astype(np.float64)
    summary = {
        "mae": _resolved(np.abs(error).mean(), np.sqrt(2.0 / np.pi) * s.mean()),
        "rmse": _resolved(_rms(error), _rms(s)),
    }
    if signed:
        summary["mean_error"] = _resolved(error.mean(), _rms(s) / np.sqrt(error.size))
    return summary


def _resolved(value, floor):
    value = float(value)
    return value if abs(value) >= RESOLUTION_FACTOR * floor else UNRESOLVED


def masked_ssim(truth, test, mask):
    """Mean SSIM (Wang et al. 2004, scikit-image) of two [0, 1] images over the windows centred in ``mask``."""
    from skimage.metrics import structural_similarity

    if not mask.any():
        return None
    _, ssim_map = structural_similarity(truth.astype(np.float64), test.astype(np.float64), data_range=1.0, full=True)
    return float(ssim_map[mask].mean())


def masked_flip(reference, test, mask):
    """Mean FLIP (Andersson et al. 2020) of two linear RGB images in [0, 1] over ``mask``."""
    import flip_evaluator

    if not mask.any():
        return None
    error_map, _, _ = flip_evaluator.evaluate(
        np.ascontiguousarray(reference, dtype=np.float32),
        np.ascontiguousarray(test, dtype=np.float32),
        "LDR",
        inputsRGB=False,
        applyMagma=False,
        computeMeanError=False,
    )
    return float(np.asarray(error_map)[..., 0][mask].mean())


def _rms(values):
    return float(np.sqrt(np.mean(np.square(values, dtype=np.float64)))) if values.size else 0.0


def _fraction(part, whole):
    return float(part.sum() / whole.sum()) if whole.any() else 0.0
