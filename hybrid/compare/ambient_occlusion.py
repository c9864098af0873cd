"""The comparison of an AO result (:class:`hybrid.core.results.AmbientOcclusion`) with ray-traced AO.

Every producer of AO (``ssao``, ``hbao``, ``gtao``, anything else)
estimates AO under a :class:`hybrid.core.results.Definition` of its own: a
weighting of the hemisphere (uniform or cosine), a falloff of occluders with
distance, and a radius r (``reference.ambient_occlusion`` defines each).
:func:`compare_ambient_occlusion` gives each the same comparison:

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
- every error with the truth's noise taken out and a 95% interval
  (:mod:`hybrid.compare.noisy_truth`), over all compared pixels and per
  region: the occluded pixels (by the truth's independent pilot, below 1 - ``OCCLUDED_THRESHOLD``),
  the halo region, the rest; ``"unresolved"`` only where the interval
  reaches zero, with how many more truth rays would resolve it. A pixel of
  ``<t>.unresolved`` is one whose own error is within 1.96 truth standard
  errors of zero; ``<t>.regions`` codes each pixel's regions
  (:data:`REGION_LABELS`).

The analysis traces one truth per definition, shared by every producer
that uses it; all truths use the same seed, so their difference (the definitional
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

from dataclasses import asdict

import numpy as np

from ..core import names
from ..core.graph import METRICS, Pass
from ..core.results import AMBIENT_OCCLUSION, DEFAULT_AO_RADIUS, SCREEN_RADIUS_LIMIT, AmbientOcclusion, Definition
from ..truth.ambient_occlusion import TRUTH_REPLICATES
from . import compares, truths_of
from .noisy_truth import Z, SampledTruth, error_estimates
from .shading import AOShadePass

# A pixel is *occluded* where the truth's pilot puts its AO below 1 minus this:
# where occlusion happens, so an error there cannot hide among open pixels.
OCCLUDED_THRESHOLD = 0.05

# The codes of ``<t>.regions``: which of the regions the metrics are split by a pixel is in.
NOT_COMPARED, OPEN, OCCLUDED, HALO, HALO_OCCLUDED, EXCLUDED = range(6)
REGION_LABELS = {
    NOT_COMPARED: ("not a surface", "#303030"),
    OPEN: ("the rest: open", "#d9d9d9"),
    OCCLUDED: ("the rest: occluded", "#7f7f7f"),
    HALO: ("halo region: open", "#ff7f0e"),
    HALO_OCCLUDED: ("halo region: occluded", "#8c4a00"),
    EXCLUDED: ("excluded: G-buffer ≠ Embree", "#d62728"),
}


@compares(AmbientOcclusion)
def compare_ambient_occlusion(result, graph):
    """Attach to one AO result its truths (own and classic definition), halo region, comparison and previews."""
    own = result.definition
    for definition in (own, own.classic()):
        _request_truth(definition, graph)
    graph.once(("halo", own.radius), lambda: [HaloRegionPass(own.radius)])
    comparison = AOComparisonPass(result)
    graph.add(AOShadePass(result.producer, result.ao))
    graph.add(comparison)
    graph.request(result.ao, names.image(result.producer), *comparison.outputs, halo_region(own.radius))


@truths_of(AMBIENT_OCCLUSION)
def ambient_occlusion_truths(graph):
    """The classic AO truth and its preview, with no technique to compare."""
    _request_truth(Definition(), graph)


def _request_truth(definition, graph):
    truth = graph.ao_truth(definition)
    graph.once(("shade", definition.truth), lambda: [AOShadePass(definition.truth, truth[0])])
    graph.request(*truth, names.image(definition.truth))


def halo_region(radius):
    """Resource of the halo region of radius r: ``ao.halo_region`` (default r), ``ao.r2.halo_region``."""
    subject = names.AO if radius == DEFAULT_AO_RADIUS else f"{names.AO}.r{radius:g}"
    return names.resource(subject, "halo_region")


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
        self.inputs = (names.DEPTH, names.COVERAGE)
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        from scipy.ndimage import distance_transform_edt

        coverage = inputs[names.COVERAGE]
        depth = np.where(coverage, inputs[names.DEPTH], np.inf).astype(np.float64)
        near_side = _near_side_of_jumps(depth, self.radius)
        if not near_side.any():
            return {self.name: np.zeros_like(coverage)}
        distance, (rows, cols) = distance_transform_edt(~near_side, return_indices=True)
        camera = frame.scene.camera
        with np.errstate(divide="ignore"):
            reach = np.minimum(self.radius * camera.pixels_per_unit() / depth, SCREEN_RADIUS_LIMIT * camera.height)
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
    """A producer's AO against the truth of its definition and the classic truth, per region.

    Compared where the G-buffer is trusted: covered pixels whose point Embree's
    primary ray confirms (``gbuffer.primary_agreement``); the others are
    counted in ``excluded_primary_disagreement``. Every error is reported with
    the truth's noise taken out and a 95% interval (:mod:`hybrid.compare.noisy_truth`),
    over all pixels, the *occluded* ones (below 1 - ``OCCLUDED_THRESHOLD`` by
    the truth's independent pilot, so that the choice does not favour pixels
    where the truth's noise went down),
    the halo region and the rest (``_interior``).
    """

    def __init__(self, result):
        self.definition = definition = result.definition
        own, classic = definition.truth, definition.classic().truth
        self.name = result.resource("compare")
        self.result = result.key
        self.description = f"{result.producer} against {own} (estimator error) and {classic} (definitional bias)"
        truth = [names.resource(subject, what) for subject in (own, classic) for what in ("ao", "stderr", "spread", "samples")]
        self.inputs = (
            result.ao,
            *truth,
            names.resource(own, "selection"),
            halo_region(definition.radius),
            names.COVERAGE,
            names.PRIMARY_AGREEMENT,
            names.image(result.producer),
            names.image(own),
        )
        self.outputs = (result.resource("error"), result.resource("unresolved"), result.resource("regions"))

    def options(self):
        return {"definition": asdict(self.definition), "truth": self.definition.truth, "occluded_threshold": OCCLUDED_THRESHOLD}

    def execute(self, frame, inputs):
        ao, own, own_se, own_spread, own_n, classic, classic_se, classic_spread, classic_n, selection, halo, coverage, agree, image, own_image = (
            inputs[name] for name in self.inputs
        )
        # A ray's occlusion weighs at most 2 (reference.ambient_occlusion: the densities' ratio).
        own_truth = SampledTruth.from_layers(own, own_se, own_spread, own_n, weight=2.0)
        classic_truth = SampledTruth.from_layers(classic, classic_se, classic_spread, classic_n, weight=2.0)
        domain = coverage & agree
        error = np.where(domain, ao.astype(np.float64) - own, 0.0)
        unresolved = domain & (np.abs(error) < Z * own_se)
        occluded = domain & (selection < 1.0 - OCCLUDED_THRESHOLD)  # chosen by the pilot: independent of `own`'s noise

        regions = {"": domain, "_occluded": occluded, "_halo": domain & halo, "_interior": domain & ~halo}
        metrics = error_estimates(ao, own_truth, regions, replicates=TRUTH_REPLICATES)
        metrics.update(error_estimates(ao, classic_truth, {"_classic": domain}, replicates=TRUTH_REPLICATES))
        bias = error_estimates(own, own_truth.joint(classic_truth), {"": domain}, replicates=TRUTH_REPLICATES)
        metrics.update({f"definitional_bias_{key}": value for key, value in bias.items()})
        metrics.update(
            {
                "ssim": masked_ssim(own, ao, domain),
                "flip": masked_flip(own_image, image, domain),
                "halo_fraction": fraction(halo & domain, domain),
                "occluded_fraction": fraction(occluded, domain),
                "unresolved_fraction": fraction(unresolved, domain),
                "truth_stderr_rms": _rms(own_se[domain]),
                "excluded_primary_disagreement": int((coverage & ~agree).sum()),
            }
        )
        codes = region_codes(domain, occluded, halo, coverage)
        return {self.outputs[0]: error.astype(np.float32), self.outputs[1]: unresolved, self.outputs[2]: codes, METRICS: metrics}


def region_codes(domain, occluded, halo, coverage):
    """(H, W) uint8 codes of :data:`REGION_LABELS`: the compared pixels by region, the excluded and the empty ones."""
    codes = np.full(domain.shape, NOT_COMPARED, np.uint8)
    codes[coverage & ~domain] = EXCLUDED
    codes[domain] = np.where(halo, HALO, OPEN)[domain] + occluded[domain]  # each region's occluded code follows its open one
    return codes


# -- metrics ------------------------------------------------------------------


#: SSIM's window, in pixels a side (scikit-image's default); a smaller image takes the largest odd size it holds.
SSIM_WINDOW = 7


def masked_ssim(truth, test, mask):
    """Mean SSIM (Wang et al. 2004, scikit-image) of two [0, 1] images over the windows centred in ``mask``; None under 3 px a side."""
    from skimage.metrics import structural_similarity

    window = min(SSIM_WINDOW, (min(mask.shape) - 1) // 2 * 2 + 1)  # odd, at most the image's smaller side
    if not mask.any() or window < 3:
        return None
    _, ssim_map = structural_similarity(truth.astype(np.float64), test.astype(np.float64), data_range=1.0, full=True, win_size=window)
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


def fraction(part, whole):
    """The share of ``whole``'s pixels that are in ``part``; 0 where ``whole`` is empty."""
    return float(part.sum() / whole.sum()) if whole.any() else 0.0
