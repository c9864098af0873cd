"""Hard-shadow error classes: where a technique's shadow is wrong, and in which way.

With raster visibility ``Vr`` and truth ``Vt`` (docs/design.md, "Hard shadows: error classes"):

- *false shadow*: ``Vr < 0.5 <= Vt`` (acne, over-shadowing);
- *false light*: ``Vr >= 0.5 > Vt`` (light leaking, peter-panning);

each split into *edge aliasing* (within ``edge_width`` pixels of a truth
shadow boundary) and *bias error* (elsewhere), except the errors a bias's
displacement explains (:mod:`hybrid.compare.bias_displacement`), which are
*bias displacement* wherever they lie.

False light away from the edges is *light bleeding* instead where it lies
beside a *caster seam*: the line inside a shadow where the shadow of one
caster (a scene mesh) meets that of another lying farther from the receiver
(W. Donnelly and A. Lauritzen, "Variance Shadow Maps", I3D 2006, section 4).
A filter whose footprint holds both casters' depths mixes them; with a
share f of the far caster's depth in it, Chebyshev's bound of a variance
map gives about 1 - f on the near caster's side, so a band of receivers
there is lit. The call is made per 8-connected cluster of false light:
bleeding where most of its pixels lie on a seam's near side (shadowed by
the near caster) and nearer to the seam than to the shadow's boundary. A
leak from a bias hugs the boundary; a thin caster the map loses errs along
its whole shadow, so its cluster lies mostly at the boundary too.

A result marched through a distance field (``HardShadow.field_cell > 0``)
has four causes of its own (:mod:`hybrid.compare.field_errors`): the step
limit, the field's sign, a caster thinner than a cell and the march's
start offset. Where one holds it is the receiver's class, before every
class above.
Fractions are of receiver pixels.
"""

import numpy as np

from ..core import names
from ..core.graph import METRICS, Pass
from ..truth.displaced import FAMILIES
from . import bias_displacement, field_errors
from .same_plane import NEIGHBOURS

DEFAULT_EDGE_WIDTH = 2
#: Two same-plane neighbours sit on a caster seam when their occluders' distances differ by more than this share of the farther.
SEAM_STEP = 0.25

# New classes come last, so that the older codes of EXR error-class layers keep their meaning.
NOT_RECEIVER, LIT, SHADOWED, FALSE_SHADOW_BIAS, FALSE_SHADOW_EDGE, FALSE_LIGHT_BIAS, FALSE_LIGHT_EDGE, LIGHT_BLEEDING, BIAS_DISPLACEMENT = range(9)
THIN_CASTER, STEP_LIMIT, FIELD_SIGN, START_OFFSET = range(9, 13)  # a distance field's own causes (hybrid.compare.field_errors)
#: The class of each field cause.
FIELD_CLASSES = {field_errors.THIN_CASTER: THIN_CASTER, field_errors.STEP_LIMIT: STEP_LIMIT, field_errors.FIELD_SIGN: FIELD_SIGN, field_errors.START_OFFSET: START_OFFSET}

CLASS_LABELS = {
    NOT_RECEIVER: ("not a receiver", "#303030"),
    LIT: ("correct: lit", "#d9d9d9"),
    SHADOWED: ("correct: shadow", "#7f7f7f"),
    FALSE_SHADOW_BIAS: ("false shadow, bias (acne)", "#d62728"),
    FALSE_SHADOW_EDGE: ("false shadow, edge aliasing", "#ff9896"),
    FALSE_LIGHT_BIAS: ("false light, bias (leak)", "#1f77b4"),
    FALSE_LIGHT_EDGE: ("false light, edge aliasing", "#9edae5"),
    LIGHT_BLEEDING: ("false light, bleeding at a seam", "#9467bd"),
    BIAS_DISPLACEMENT: ("shadow moved by a bias (normal or depth offset)", "#2ca02c"),
    THIN_CASTER: ("false light, caster thinner than a field cell", "#e377c2"),
    STEP_LIMIT: ("false light, march out of steps", "#bcbd22"),
    FIELD_SIGN: ("field sign contradicts the surfaces crossed", "#8c564b"),
    START_OFFSET: ("march's start offset (its own ray is right)", "#98df8a"),
}


def shadow_boundary_distance(truth, receivers):
    """Distance in pixels from each pixel to the nearest truth shadow boundary, (H, W).

    A boundary pixel is a receiver whose truth differs from a 4-neighbour
    receiver's. Without any boundary every distance is +inf.
    """
    lit = truth >= 0.5
    boundary = np.zeros_like(receivers)
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis], b[axis] = slice(1, None), slice(None, -1)
        a, b = tuple(a), tuple(b)
        differs = (lit[a] != lit[b]) & receivers[a] & receivers[b]
        boundary[a] |= differs
        boundary[b] |= differs
    return _distance_to(boundary)


def caster_seams(occluder_distance, occluder, same_plane):
    """(H, W) bool: the near side of every caster seam.

    A seam pixel is a shadowed pixel with a same-plane 4-neighbour shadowed
    by another caster (scene mesh) lying more than :data:`SEAM_STEP` farther
    away. ``occluder_distance`` and ``occluder`` (H, W) are the truth's
    distance from each receiver to its first occluder (``inf`` where none)
    and that occluder's mesh (-1); ``same_plane`` is
    :func:`~hybrid.compare.same_plane.same_plane_neighbours`. Only neighbours
    on one plane are compared: across a crease the distance jumps with the
    receiver, not the caster. The near side is where a filter that mixes the
    two casters' depths lights the receiver (the module's note).
    """
    seams = np.zeros(occluder.shape, dtype=bool)
    for neighbour, (axis, step) in zip(same_plane, NEIGHBOURS):
        other, other_distance = (np.roll(a, -step, axis=axis) for a in (occluder, occluder_distance))
        two_casters = neighbour & (occluder >= 0) & (other >= 0) & (other != occluder)
        seams |= two_casters & (np.where(two_casters, other_distance, 0.0) * (1.0 - SEAM_STEP) > occluder_distance)
    return seams


def _distance_to(pixels, *, return_indices=False):
    """Distance in pixels from every pixel to the nearest of ``pixels`` (+inf without one), and with ``return_indices`` that pixel's (row, column)."""
    if not pixels.any():
        far = np.full(pixels.shape, np.inf)
        return (far, np.indices(pixels.shape)) if return_indices else far
    from scipy import ndimage  # on use: the CLI's help, which reads this module's labels, stays free of scipy

    return ndimage.distance_transform_edt(~pixels, return_indices=return_indices)


def bleeding(false_light, boundary_distance, occluder, seams):
    """(H, W) bool: the pixels of ``false_light`` in 8-connected clusters that lie mostly beside a caster seam, on its near side."""
    from scipy import ndimage

    clusters, count = ndimage.label(false_light, structure=np.ones((3, 3)))
    if count == 0:
        return np.zeros(false_light.shape, dtype=bool)
    seam_distance, (row, column) = _distance_to(seams, return_indices=True)
    beside_seam = (seam_distance < boundary_distance) & (occluder == occluder[row, column])
    mostly = ndimage.mean(beside_seam, clusters, np.arange(1, count + 1)) > 0.5
    return np.concatenate([[False], mostly])[clusters]


def classify(raster, truth, receivers, *, edge_width=DEFAULT_EDGE_WIDTH, occluder=None, seams=None, displaced=None, field=None):
    """The error class of every pixel, an int8 (H, W) image of the constants above.

    With the truth's ``occluder`` meshes and their :func:`caster_seams`,
    off-edge false light may be called light bleeding; without them, all of
    it is a bias error. With ``displaced``, the (H, W) receivers a fitted
    :class:`~hybrid.compare.bias_displacement.Displacement` explains, those
    not bleeding are bias displacement. With ``field``, the (H, W) causes of
    :func:`hybrid.compare.field_errors.causes`, each misclassified receiver
    with a cause takes its class, whatever the others said.
    """
    lit_r, lit_t = raster >= 0.5, truth >= 0.5
    boundary_distance = shadow_boundary_distance(truth, receivers)
    near_edge = boundary_distance <= edge_width
    classes = np.full(truth.shape, NOT_RECEIVER, dtype=np.int8)
    classes[receivers & lit_r & lit_t] = LIT
    classes[receivers & ~lit_r & ~lit_t] = SHADOWED
    false_shadow = receivers & ~lit_r & lit_t
    false_light = receivers & lit_r & ~lit_t
    classes[false_shadow & ~near_edge] = FALSE_SHADOW_BIAS
    classes[false_shadow & near_edge] = FALSE_SHADOW_EDGE
    classes[false_light & ~near_edge] = FALSE_LIGHT_BIAS
    classes[false_light & near_edge] = FALSE_LIGHT_EDGE
    if seams is not None:
        classes[bleeding(false_light, boundary_distance, occluder, seams) & ~near_edge] = LIGHT_BLEEDING
    if displaced is not None:
        classes[displaced & (false_shadow | false_light) & (classes != LIGHT_BLEEDING)] = BIAS_DISPLACEMENT
    if field is not None:
        for cause, code in FIELD_CLASSES.items():
            classes[(field == cause) & (false_shadow | false_light)] = code
    return classes


NO_RECEIVERS = "no receivers"
#: The classes of a receiver the technique got wrong.
MISCLASSIFIED = (FALSE_SHADOW_BIAS, FALSE_SHADOW_EDGE, FALSE_LIGHT_BIAS, FALSE_LIGHT_EDGE, LIGHT_BLEEDING, BIAS_DISPLACEMENT, THIN_CASTER, STEP_LIMIT, FIELD_SIGN, START_OFFSET)
#: The metric of each field class: written for a result marched through a field alone.
FIELD_METRICS = {THIN_CASTER: "field_thin_caster", STEP_LIMIT: "field_step_limit", FIELD_SIGN: "field_sign", START_OFFSET: "field_start_offset"}


def class_fractions(classes, raster, truth, receivers, *, field=False):
    """Summary metrics as fractions of receiver pixels, plus MAE and RMSE of the visibility.

    With no receiver at all (a light below the ground, an empty view) every
    fraction is ``"no receivers"``: 0.0 would read as a perfect technique.
    With ``field`` (a result marched through a distance field) the shares of
    the field's classes too (:data:`FIELD_METRICS`).
    """
    count = int(receivers.sum())
    fields = tuple(FIELD_METRICS.values()) if field else ()
    if count == 0:
        keys = ("false_shadow", "false_light", "edge_aliasing", "bias_error", "light_bleeding", "bias_displacement", *fields, "misclassified", "mae", "rmse")
        return {"receivers": 0, "misclassified_pixels": 0, **{key: NO_RECEIVERS for key in keys}}

    def share(*members):
        return float(np.isin(classes, members).sum()) / count

    lit_r, lit_t = np.asarray(raster) >= 0.5, np.asarray(truth) >= 0.5  # a displaced pixel's class does not say its side
    error = (np.asarray(raster, dtype=np.float64) - truth)[receivers]
    return {
        "receivers": int(receivers.sum()),
        "false_shadow": float((receivers & ~lit_r & lit_t).sum()) / count,
        "false_light": float((receivers & lit_r & ~lit_t).sum()) / count,
        "edge_aliasing": share(FALSE_SHADOW_EDGE, FALSE_LIGHT_EDGE),
        "bias_error": share(FALSE_SHADOW_BIAS, FALSE_LIGHT_BIAS),
        "light_bleeding": share(LIGHT_BLEEDING),
        "bias_displacement": share(BIAS_DISPLACEMENT),
        **({name: share(code) for code, name in FIELD_METRICS.items()} if field else {}),
        "misclassified": share(*MISCLASSIFIED),
        "misclassified_pixels": int(np.isin(classes, MISCLASSIFIED).sum()),
        "mae": float(np.abs(error).mean()) if error.size else 0.0,
        "rmse": float(np.sqrt((error**2).mean())) if error.size else 0.0,
    }


class ErrorClassPass(Pass):
    """Error classes of a :class:`~hybrid.core.results.HardShadow` result against ``truth:<light>.visibility``.

    Classified are the light's receivers whose G-buffer point Embree's
    primary ray confirms; the others (a silhouette pixel, a back face the
    rasteriser kept) are left out and counted in ``excluded_primary_disagreement``.
    The caster seams come from the truth's first occluders
    (:class:`~hybrid.truth.occluder.OccluderPass`), the bias's displacement
    from the truth at displaced points (:class:`~hybrid.truth.displaced.DisplacedTruthPass`),
    and, for a result marched through a distance field, the field's causes
    from :class:`~hybrid.compare.field_errors.FieldErrorPass` (the bias's
    displacement is fitted to the errors they leave).
    """

    def __init__(self, result, *, edge_width=DEFAULT_EDGE_WIDTH):
        self.edge_width = edge_width
        self.field = result.field_cell > 0
        self.name = result.resource("error_class")
        self.result = result.key
        self.description = f"classify each receiver's error against the truth (edge width {edge_width} px)"
        self.inputs = (
            result.visibility, names.truth_visibility(result.light), names.receivers(result.light), names.PRIMARY_AGREEMENT,
            names.truth_occluder_distance(result.light), names.truth_occluder(result.light), names.SAME_PLANE,
            names.truth_displaced(result.light), *((result.resource("field_cause"),) if self.field else ()),
        )  # fmt: skip
        self.outputs = (self.name,)

    def options(self):
        return {"edge_width": self.edge_width, "seam_step": SEAM_STEP, "displacement_gain": bias_displacement.EXPLAINED_GAIN}

    def execute(self, frame, inputs):
        raster, truth, receivers, agree, occluder_distance, occluder, same_plane, displaced = (inputs[name] for name in self.inputs[:8])
        field = inputs[self.inputs[8]] if self.field else None
        mask = receivers & agree
        occluder = np.where(mask, occluder, -1)
        seams = caster_seams(occluder_distance, occluder, same_plane)
        unexplained = mask if field is None else mask & (field == field_errors.NONE)  # what a bias may still explain
        bias = bias_displacement.fit(raster, truth, displaced, unexplained, occluder)
        explained = None if bias is None else bias.explained
        classes = classify(raster, truth, mask, edge_width=self.edge_width, occluder=occluder, seams=seams, displaced=explained, field=field)
        offsets = {f"{family}_bias_offset": bias.offset if bias is not None and bias.family == family else 0.0 for family in FAMILIES}
        metrics = {
            **class_fractions(classes, raster, truth, mask, field=self.field),
            **offsets,
            "caster_seam_pixels": int(seams.sum()),
            "excluded_primary_disagreement": int((receivers & ~agree).sum()),
        }
        return {self.outputs[0]: classes, METRICS: metrics}
