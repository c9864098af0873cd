"""The metric catalogue: every metric a result can carry, declared once.

A :class:`Metric` says what one metrics.json number is: its ``name``, its
``unit`` (:data:`SHARE` for a share of pixels, in [0, 1], which a person
reads in %; else the unit of the quantity, "pixels", "rays", ...), which
way is ``better`` (:data:`LOWER`, :data:`HIGHER`, :data:`NEARER_ZERO`, or
None for a count, a setting or a measurement that is no one's error), the
``region`` it is taken over (for a share: what it is a share of) and a
one-line ``definition`` (a share's continues "share of <region>":
``misclassified`` is the share of receivers "whose binary visibility ..."). Everything that shows a metric reads it here:
the page's glossary and its % (:mod:`hybrid.report.html`), the summary
tables of the page and the CLI (:mod:`hybrid.report.ranking`), the Pareto
charts' axes and fronts (:mod:`hybrid.report.units`), docs/design.md's
list (*Metrics*, *The metric catalogue*); metrics.json refuses a metric
the catalogue does not declare (:mod:`hybrid.report.metrics_json`).

The built-in metrics are declared below, one block per module that writes
them, so that the catalogue is whole wherever it is read: a reader imports
neither the writers (GL, Embree) nor, by the layering, the packages they
are in (hybrid.report sees neither truth nor techniques). A package's technique
that reports metrics of its own declares them with :func:`declare` when it
is imported. Where one estimator is written over several regions,
:func:`regional` expands it into one metric per region suffix
(``mae``, ``mae_umbra``, ...), each with its region's words and the
family's name.

Three kinds of key are derived from a declared metric rather than
declared (:func:`lookup`): ``<metric>_interval``, its 95% interval, and
``<metric>_more_samples``, how many times the truth's rays would resolve
it (:mod:`hybrid.compare.noisy_truth`), and ``truth.ao.<definition>.stderr_rms``,
the AO truth's error of one definition.
"""

from dataclasses import dataclass, replace

from . import names

SHARE = "share"  # of the pixels ``region`` names, in [0, 1]; shown in %
LOWER, HIGHER, NEARER_ZERO = "lower", "higher", "nearer zero"
BETTER = (LOWER, HIGHER, NEARER_ZERO, None)

# Units several metrics share.
VALUE = "in AO or visibility (0 to 1)"
SIGNED_VALUE = "in AO or visibility (-1 to 1)"
D_UNIT = "shadow-map texel size in screen pixels"
FLIP_UNIT = "FLIP, 0 to 1"
SSIM_UNIT = "SSIM, -1 to 1"
PIXELS, RAYS, PER_PIXEL, WORLD, MESHES = "pixels", "rays", "rays per pixel", "world units", "mesh names"

INTERVAL, MORE_SAMPLES, TRUTH_STDERR = "_interval", "_more_samples", ".stderr_rms"


@dataclass(frozen=True)
class Metric:
    """One metric: name, unit (or :data:`SHARE`), which way is better, its region, a one-line definition.

    ``family`` is the metric a regional one belongs to (``mae`` for
    ``mae_umbra``); "" where it is its own.
    """

    name: str
    unit: str
    better: str | None
    region: str
    definition: str
    family: str = ""

    def __post_init__(self):
        if self.better not in BETTER:
            raise ValueError(f"metric {self.name}: better is one of {BETTER}, not {self.better!r}")

    @property
    def is_share(self) -> bool:
        return self.unit == SHARE

    @property
    def root(self) -> str:
        """The family's name: the metric the glossary and docs/design.md list it under."""
        return self.family or self.name


class UndeclaredMetric(KeyError):
    """A metric name the catalogue does not declare: a bug of whatever wrote it, so no :class:`~hybrid.core.errors.HybridError`."""

    def __str__(self):
        return self.args[0]  # KeyError would quote the message


CATALOGUE: dict[str, Metric] = {}


def declare(*metrics: Metric) -> tuple[Metric, ...]:
    """Add ``metrics`` to the catalogue; declaring a name again means the same metric or is refused."""
    for metric in metrics:
        known = CATALOGUE.get(metric.name)
        if known is not None and known != metric:
            raise ValueError(f"metric {metric.name} is declared twice, differently: {known} and {metric}")
        CATALOGUE[metric.name] = metric
    return metrics


def regional(metric: Metric, regions) -> tuple[Metric, ...]:
    """``metric`` over each of ``regions``, (suffix, words) pairs ("" the metric itself): one metric each, of ``metric``'s family."""
    return tuple(replace(metric, name=metric.name + suffix, region=words, family=metric.name) for suffix, words in regions)


def lookup(name: str) -> Metric:
    """The metric ``name`` declares, or derives (module docstring); :class:`UndeclaredMetric` naming it otherwise."""
    metric = find(name)
    if metric is None:
        raise UndeclaredMetric(f"metric '{name}' is not in the metric catalogue (hybrid.core.metrics): declare it where metrics are declared")
    return metric


def find(name: str) -> Metric | None:
    """The metric ``name`` declares or derives, or None: for a reader, which shows an unknown metric by its bare name."""
    if name in CATALOGUE:
        return CATALOGUE[name]
    for suffix, derive in ((INTERVAL, _interval), (MORE_SAMPLES, _more_samples)):
        base = CATALOGUE.get(name.removesuffix(suffix)) if name.endswith(suffix) else None
        if base is not None:
            return derive(name, base)
    if name.startswith(names.AO_TRUTH + ".") and name.endswith(TRUTH_STDERR):
        subject = name.removesuffix(TRUTH_STDERR)
        return replace(CATALOGUE["stderr_rms"], name=name, region=f"covered pixels, under {subject}", family="stderr_rms")
    return None


def _interval(name: str, base: Metric) -> Metric:
    return Metric(name, base.unit, None, base.region, f"the 95% interval [low, high] of {base.name}", family=base.root)


def _more_samples(name: str, base: Metric) -> Metric:
    definition = f"where {base.name} is unresolved: how many times the truth's rays would let its interval clear zero"
    return Metric(name, "times the truth's rays", None, base.region, definition, family=base.root)


def family_regions() -> dict[str, str]:
    """{suffix: region words} of every regional family's members ("" its own region); one suffix has one region."""
    regions: dict[str, str] = {}
    for metric in CATALOGUE.values():
        if metric.family:
            suffix = metric.name[len(metric.family) :]
            if regions.setdefault(suffix, metric.region) != metric.region:
                raise ValueError(f"region suffix '{suffix}' means both '{regions[suffix]}' and '{metric.region}'")
    return regions


# -- the built-in metrics, by the module that writes them ----------------------

RECEIVERS = "receivers"  # a light's pixels whose G-buffer point Embree's primary ray confirms: what a comparison's shares are of
COMPARED = "receivers (AO: compared pixels)"  # a metric every comparison writes; AO compares every covered pixel the check confirms
AO_PIXELS = "compared pixels"

# hybrid.compare.error_classes: the error class of each receiver (docs/design.md, "Hard shadows: error classes").
HARD_SHADOW_CLASSES = declare(
    Metric("receivers", PIXELS, None, "the image", "pixels the light reaches; a comparison's are those the G-buffer check confirms, what its shares are of"),
    Metric("misclassified", SHARE, LOWER, RECEIVERS, "whose binary visibility (lit at 0.5) differs from the truth's: edge_aliasing + bias_error + light_bleeding + bias_displacement, + field_step_limit + field_sign + field_thin_caster + field_start_offset for a march through a distance field"),
    Metric("misclassified_pixels", PIXELS, LOWER, RECEIVERS, "how many receivers are misclassified"),
    Metric("false_shadow", SHARE, LOWER, RECEIVERS, "shadowed where the truth is lit: acne, over-shadowing"),
    Metric("false_light", SHARE, LOWER, RECEIVERS, "lit where the truth is dark: leaks, peter-panning, bleeding"),
    Metric("edge_aliasing", SHARE, LOWER, RECEIVERS, "misclassified within edge_width pixels of a truth shadow boundary"),
    Metric("bias_error", SHARE, LOWER, RECEIVERS, "misclassified away from every boundary, not a displaced shadow: acne (false shadow) or a leak (false light)"),
    Metric("light_bleeding", SHARE, LOWER, RECEIVERS, "falsely lit beside a seam where two casters' shadows meet at different depths: a filtered map mixing their depths"),
    Metric("bias_displacement", SHARE, LOWER, RECEIVERS, "misclassified where the truth from points moved by a bias is right: a shadow moved by its normal or depth offset, which a smaller offset in world units fixes"),
    Metric("normal_bias_offset", WORLD, None, RECEIVERS, "the normal offset the shadow looks moved by, fitted to its errors; 0 where no bias explains them"),
    Metric("depth_bias_offset", WORLD, None, RECEIVERS, "the depth offset along the light the shadow looks moved by, fitted to its errors; 0 where no bias explains them"),
    Metric("partial_darkening", SHARE, LOWER, RECEIVERS, "lit by the truth, darkened by more than 0.05 yet kept at 0.5 or above: a soft buffer's shadow the threshold does not count"),
    Metric("partial_light", SHARE, LOWER, RECEIVERS, "shadowed by the truth, lightened by more than 0.05 yet kept below 0.5"),
    Metric("fractional", SHARE, None, RECEIVERS, "whose visibility lies strictly between 0.05 and 0.95: how soft the buffer is"),
    Metric("field_thin_caster", SHARE, LOWER, RECEIVERS, "falsely lit through a caster thinner than a distance-field cell where the shadow ray crosses it: the field need hold no sample inside it"),
    Metric("field_step_limit", SHARE, LOWER, RECEIVERS, "falsely lit where the march ran out of steps short of the truth's first occluder"),
    Metric("field_sign", SHARE, LOWER, RECEIVERS, "misclassified where the distance field's sign (the winding number's) contradicts the surfaces the march's own ray crosses: a caster whose inside reads outside, an inside no surface bounds"),
    Metric("field_start_offset", SHARE, LOWER, RECEIVERS, "misclassified where the march's own ray, from its origin 1.5 cells off the surface, is right: the shadow seen from the offset point, which a finer grid brings nearer"),
    Metric("caster_seam_pixels", PIXELS, None, RECEIVERS, "receivers on the near side of a seam between two casters' shadows"),
    Metric("excluded_primary_disagreement", PIXELS, None, "the light's receivers (AO: covered pixels)", "pixels left out of the comparison where Embree's primary hit disagrees with the G-buffer"),
)

# hybrid.compare.field_errors: what a march through a distance field recorded (docs/design.md, "Hard shadows: error classes").
FIELD_ERRORS = declare(
    Metric("march_step_limited", SHARE, LOWER, RECEIVERS, "whose march ran out of its steps before the light or a surface, wrong or not"),
    Metric("thin_caster_shadowed", SHARE, None, RECEIVERS, "that the truth shadows by a caster thinner than a distance-field cell where the shadow ray crosses it: the shadow a field may lose"),
)

# hybrid.compare.sampling_error: the sampling-error metric d (docs/design.md, "The sampling-error metric d").
D_VALID = "receivers the light does not graze"
D_MEASURED = "ungrazed receivers with same-plane neighbours on both sides"
SAMPLING_ERROR = declare(
    Metric("d_median", D_UNIT, LOWER, D_VALID, "median sampling-error metric d (Stamminger & Drettakis 2002): a texel's size on screen, > 1 under-sampled"),
    Metric("d_p95", D_UNIT, LOWER, D_VALID, "95th percentile of d"),
    Metric("d_above_1", SHARE, LOWER, D_VALID, "where d > 1: a texel covers more than a pixel"),
    Metric("d_measured_median", D_UNIT, LOWER, D_MEASURED, "median d measured from the lookup's texel coordinates, not from the formula"),
    Metric("d_measured_p95", D_UNIT, LOWER, D_MEASURED, "95th percentile of measured d"),
    Metric("d_measured_above_1", SHARE, LOWER, D_MEASURED, "where measured d > 1"),
    Metric("d_measured_rel_error_p95", "relative error", None, D_MEASURED, "95th percentile of abs(measured d / d - 1): the formula checked against the map's real projection"),
    Metric("d_masked", SHARE, None, RECEIVERS, "left out of d's statistics: the light grazes them"),
    Metric("edge_aliasing_where_d_above_1", SHARE, None, "edge-aliasing receivers", "where d > 1: the edge aliasing d predicts"),
    Metric("misclassified_perspective_dominated", SHARE, None, "misclassified receivers", "whose larger factor of d (in log scale) is the perspective one"),
    Metric("misclassified_projective_dominated", SHARE, None, "misclassified receivers", "whose larger factor of d (in log scale) is the projective one"),
    Metric("near_map_edge", SHARE, None, RECEIVERS, "whose lookup lies within a texel of its map's edge: a cube map's seam, a cascade's border"),
    Metric("misclassified_near_map_edge", SHARE, LOWER, "receivers within a texel of their map's edge", "that are misclassified"),
    Metric("misclassified_away_from_map_edge", SHARE, LOWER, "receivers farther from their map's edge", "that are misclassified"),
)

# Regions of the estimator errors, by metric suffix (docs/design.md: "Ambient occlusion", "Soft shadows", *Translucent casters*).
ALL = ("", COMPARED)
UMBRA = ("_umbra", "receivers in the umbra: the truth's pilot below umbra_below")
PENUMBRA = ("_penumbra", "receivers in the penumbra: the truth's pilot from umbra_below to lit_above")
LIT = ("_lit", "receivers the truth lights fully: soft shadows' pilot above lit_above, a transmittance of 1")
OCCLUDED = ("_occluded", "compared pixels the truth's pilot puts below 1 - occluded_threshold")
HALO = ("_halo", "compared pixels of the halo region: within the kernel's screen radius of a surface more than r in front")
INTERIOR = ("_interior", "compared pixels outside the halo region")
CLASSIC = ("_classic", "compared pixels, against the classic truth (uniform, no falloff) instead of the technique's own")
BLOCKED = ("_blocked", "receivers an opaque caster blocks: a transmittance of 0")
TRANSLUCENT = ("_translucent", "receivers the truth's transmittance puts strictly between 0 and 1")

# hybrid.compare.noisy_truth, for every comparison (error_classes and transmittance: plain errors against an exact truth).
ESTIMATOR_REGIONS = (ALL, UMBRA, PENUMBRA, LIT, OCCLUDED, HALO, INTERIOR, CLASSIC, BLOCKED, TRANSLUCENT)
ERRORS = declare(
    *regional(Metric("mae", VALUE, LOWER, "", "mean absolute error against the truth; a sampled truth's noise taken out, with a 95% interval"), ESTIMATOR_REGIONS),
    *regional(Metric("rmse", VALUE, LOWER, "", "root-mean-square error against the truth, as mae"), ESTIMATOR_REGIONS),
    *regional(Metric("mean_error", SIGNED_VALUE, NEARER_ZERO, "", "signed mean error, technique minus truth: > 0 too bright (too little shadow or occlusion)"), ESTIMATOR_REGIONS),
    Metric("ssim", SSIM_UNIT, HIGHER, COMPARED, "structural similarity (Wang et al. 2004) of the technique's values to the truth's: 1 the same structure"),
)

# hybrid.compare.soft_shadow (docs/design.md, "Soft shadows").
SOFT_SHADOW = declare(
    *regional(Metric("flip", FLIP_UNIT, LOWER, "", "FLIP perceptual difference (Andersson et al. 2020) of the shaded previews: 0 indistinguishable"), (ALL, UMBRA, PENUMBRA, LIT)),
    Metric("flip_visibility", FLIP_UNIT, LOWER, RECEIVERS, "FLIP of the visible fractions, as grey images"),
    Metric("fraction_all", SHARE, None, RECEIVERS, "compared, every region together: 1, or 0 where there is none"),
    Metric("fraction_umbra", SHARE, None, RECEIVERS, "in the umbra (the region of mae_umbra)"),
    Metric("fraction_penumbra", SHARE, None, RECEIVERS, "in the penumbra (the region of mae_penumbra)"),
    Metric("fraction_lit", SHARE, None, RECEIVERS, "fully lit by the truth (the region of mae_lit)"),
)

# hybrid.compare.penumbra: one value per penumbra probe (docs/design.md, "Soft shadows", *Penumbra width*).
PROBES = "each penumbra probe's plane, along its shadow's centre line"
PENUMBRA_WIDTH = declare(
    Metric("penumbra_width", WORLD, None, PROBES, "10-90% width of the visibility ramp across a round blocker's shadow edge, per probe (null where it never crosses both)"),
    Metric("penumbra_predicted", WORLD, None, PROBES, "the similar-triangles prediction of penumbra_width"),
    Metric("penumbra_blocker_height", WORLD, None, PROBES, "the blocker's centre height above its receiving plane"),
)

# hybrid.compare.ambient_occlusion (docs/design.md, "Ambient occlusion").
BIAS = "the own definition's truth minus the classic truth: what a perfect estimator of the technique's definition still differs by"
AMBIENT_OCCLUSION = declare(
    Metric("definitional_bias_mae", VALUE, None, AO_PIXELS, f"{BIAS}, as mae"),
    Metric("definitional_bias_rmse", VALUE, None, AO_PIXELS, f"{BIAS}, as rmse"),
    Metric("definitional_bias_mean_error", SIGNED_VALUE, None, AO_PIXELS, f"{BIAS}, as mean_error"),
    Metric("halo_fraction", SHARE, None, AO_PIXELS, "in the halo region (the region of mae_halo)"),
    Metric("occluded_fraction", SHARE, None, AO_PIXELS, "occluded by the truth's pilot (the region of mae_occluded)"),
    Metric("unresolved_fraction", SHARE, None, AO_PIXELS, "whose error is within 1.96 truth standard errors of zero"),
    Metric("truth_stderr_rms", VALUE, None, AO_PIXELS, "root-mean-square standard error of the technique's own truth"),
)

# hybrid.compare.transmittance (docs/design.md, "The sampling-error metric d", *Translucent casters*).
TRANSMITTANCE_REGIONS = (ALL, BLOCKED, TRANSLUCENT, LIT)
TRANSMITTANCE = declare(
    *regional(Metric("max_error", VALUE, LOWER, "", "largest absolute error against the exact transmittance"), TRANSMITTANCE_REGIONS),
    *regional(Metric("large_error", SHARE, LOWER, "", "off by more than the comparison's large_error option: a shade a viewer sees as wrong"), TRANSMITTANCE_REGIONS),
    Metric("fraction_blocked", SHARE, None, RECEIVERS, "blocked by an opaque caster (the region of mae_blocked)"),
    Metric("fraction_translucent", SHARE, None, RECEIVERS, "partly lit through translucent casters (the region of mae_translucent)"),
)

# hybrid.truth: the truths' own numbers (docs/design.md, "Truth conventions").
TRUTH = declare(
    Metric("rays", RAYS, None, "the light's receivers, or the covered pixels (AO)", "rays traced, a sampled truth's pilot apart"),
    Metric("pilot_rays", RAYS, None, "the light's receivers, or the covered pixels (AO)", "rays of the discarded pilot that chose each pixel's count and the regions"),
    Metric("samples_mean", PER_PIXEL, None, "the light's receivers, or the covered pixels (AO)", "mean rays per pixel of a sampled truth"),
    Metric("samples_max", PER_PIXEL, None, "covered pixels", "the most rays a pixel of the AO truth took"),
    Metric("stderr_max", VALUE, None, "covered pixels", "the AO truth's largest standard error"),
    Metric("stderr_rms", VALUE, None, "the light's receivers, or the covered pixels (AO: under the first definition traced)", "root-mean-square standard error of a sampled truth"),
    Metric("occluder_rays", RAYS, None, "receivers the truth shadows", "closest-hit rays that found each one's first occluder, for caster seams"),
    Metric("displaced_rays", RAYS, None, "the light's receivers", "shadow rays from the receivers moved by each rung of the bias ladder, for bias displacement"),
    Metric("thickness_rays", RAYS, None, "receivers the truth shadows", "rays to each one's first occluder and across it, for the distance-field error classes"),
    Metric("primary_agreement", SHARE, None, "covered pixels", "whose G-buffer point Embree's primary ray confirms: the G-buffer check"),
    Metric("translucent_share", SHARE, None, "the light's receivers", "that it reaches partly, through translucent casters"),
)

# hybrid.pipeline.analysis: added to every result that reports rays.
ANALYSIS = declare(Metric("rays_per_s", "rays per second", None, "the result's rays", "rays over the result's wall time"))

# hybrid.techniques: what a technique reports of itself.
TECHNIQUES = declare(
    # shadow_maps/family.py, along a scene's camera path
    Metric("flicker_total", SHARE, LOWER, RECEIVERS, "whose visibility changed between consecutive frames of the camera path, summed over the pairs of frames"),
    Metric("flicker_max", SHARE, LOWER, RECEIVERS, "whose visibility changed between consecutive frames of the camera path, at the pair that changed most"),
    Metric("path_frames", "frames", None, "the camera path", "frames of the camera path"),
    Metric("path_misclassified_mean", SHARE, LOWER, RECEIVERS, "misclassified, averaged over the camera path's frames"),
    Metric("split_boundaries", WORLD, None, "the view", "view depths where one cascade hands over to the next (split maps)"),
    # shadow_maps/dual_paraboloid.py
    Metric("near_paraboloid_rim", SHARE, None, RECEIVERS, "whose lookup lies within a texel of a paraboloid's rim"),
    Metric("misclassified_near_paraboloid_rim", SHARE, LOWER, "receivers within a texel of a paraboloid's rim", "that are misclassified"),
    Metric("misclassified_away_from_paraboloid_rim", SHARE, LOWER, "receivers farther from a paraboloid's rim", "that are misclassified"),
    # shadow_volumes/shadow_volume.py
    Metric("meshes", "meshes", None, "the scene", "meshes whose edge adjacency the volumes are built from"),
    Metric("meshes_not_closed", MESHES, None, "the scene", "meshes with open, non-manifold or misoriented edges, and how many"),
    Metric("per_triangle_meshes", MESHES, None, "the scene", "meshes that fell back to per-triangle volumes, not being closed"),
    Metric("mode_used", "zpass or zfail", None, "the light", "the stencil count the volume used: zfail where the camera may be in a shadow"),
    Metric("silhouette_edges", "edges", None, "the light", "silhouette edges extruded into the volume"),
    Metric("volume_triangles", "triangles", None, "the light", "triangles of the extruded volume, caps included"),
    # cone_tracing/scene_volume.py
    Metric("grid_cells", "cells per axis", None, "the scene's bounds", "the distance field's and voxel pyramid's grid"),
    Metric("cell_size", WORLD, None, "the scene's bounds", "a grid cell's edge"),
    Metric("memory_bytes", "bytes", LOWER, "the scene's bounds", "the distance field and the voxel pyramid with its mips"),
    Metric("meshes_not_watertight", MESHES, None, "the scene", "meshes whose distance-field sign comes from the winding number"),
)
