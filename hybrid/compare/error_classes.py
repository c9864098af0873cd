"""Hard-shadow error classes: where a technique's shadow is wrong, and in which way.

With raster visibility ``Vr`` and truth ``Vt`` (DESIGN.md):

- *false shadow*: ``Vr < 0.5 <= Vt`` (acne, over-shadowing);
- *false light*: ``Vr >= 0.5 > Vt`` (light leaking, peter-panning);

each split into *edge aliasing* (within ``edge_width`` pixels of a truth
shadow boundary) and *bias error* (elsewhere). Fractions are of receiver
pixels.
"""

import numpy as np

from .. import names
from ..pipeline.graph import METRICS, Pass

DEFAULT_EDGE_WIDTH = 2

NOT_RECEIVER, LIT, SHADOWED, FALSE_SHADOW_BIAS, FALSE_SHADOW_EDGE, FALSE_LIGHT_BIAS, FALSE_LIGHT_EDGE = range(7)

CLASS_LABELS = {
    NOT_RECEIVER: ("not a receiver", "#303030"),
    LIT: ("correct: lit", "#d9d9d9"),
    SHADOWED: ("correct: shadow", "#7f7f7f"),
    FALSE_SHADOW_BIAS: ("false shadow, bias (acne)", "#d62728"),
    FALSE_SHADOW_EDGE: ("false shadow, edge aliasing", "#ff9896"),
    FALSE_LIGHT_BIAS: ("false light, bias (leak)", "#1f77b4"),
    FALSE_LIGHT_EDGE: ("false light, edge aliasing", "#9edae5"),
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
    if not boundary.any():
        return np.full(truth.shape, np.inf)
    from scipy import ndimage

    return ndimage.distance_transform_edt(~boundary)


def classify(raster, truth, receivers, *, edge_width=DEFAULT_EDGE_WIDTH):
    """The error class of every pixel, an int8 (H, W) image of the constants above."""
    lit_r, lit_t = raster >= 0.5, truth >= 0.5
    near_edge = shadow_boundary_distance(truth, receivers) <= edge_width
    classes = np.full(truth.shape, NOT_RECEIVER, dtype=np.int8)
    classes[receivers & lit_r & lit_t] = LIT
    classes[receivers & ~lit_r & ~lit_t] = SHADOWED
    false_shadow = receivers & ~lit_r & lit_t
    false_light = receivers & lit_r & ~lit_t
    classes[false_shadow & ~near_edge] = FALSE_SHADOW_BIAS
    classes[false_shadow & near_edge] = FALSE_SHADOW_EDGE
    classes[false_light & ~near_edge] = FALSE_LIGHT_BIAS
    classes[false_light & near_edge] = FALSE_LIGHT_EDGE
    return classes


NO_RECEIVERS = "no receivers"
#: The classes of a receiver the technique got wrong.
MISCLASSIFIED = (FALSE_SHADOW_BIAS, FALSE_SHADOW_EDGE, FALSE_LIGHT_BIAS, FALSE_LIGHT_EDGE)


def class_fractions(classes, raster, truth, receivers):
    """Summary metrics as fractions of receiver pixels, plus MAE and RMSE of the visibility.

    With no receiver at all (a light below the ground, an empty view) every
    fraction is ``"no receivers"``: 0.0 would read as a perfect technique.
    """
    count = int(receivers.sum())
    if count == 0:
        keys = ("false_shadow", "false_light", "edge_aliasing", "bias_error", "light_bleeding", "misclassified", "mae", "rmse")
        return {"receivers": 0, "misclassified_pixels": 0, **{key: NO_RECEIVERS for key in keys}}

    def share(*members):
        return float(np.isin(classes, members).sum()) / count

    error = (np.asarray(raster, dtype=np.float64) - truth)[receivers]
    return {
        "receivers": int(receivers.sum()),
        "false_shadow": share(FALSE_SHADOW_BIAS, FALSE_SHADOW_EDGE),
        "false_light": share(FALSE_LIGHT_BIAS, FALSE_LIGHT_EDGE),
        "edge_aliasing": share(FALSE_SHADOW_EDGE, FALSE_LIGHT_EDGE),
        "bias_error": share(FALSE_SHADOW_BIAS, FALSE_LIGHT_BIAS),
        # False light inside a shadow, away from its edges: a filterable map's bleeding between casters at two depths
        # (a depth map puts light there only with a bias so large that shadows detach).
        "light_bleeding": share(FALSE_LIGHT_BIAS),
        "misclassified": share(FALSE_SHADOW_BIAS, FALSE_SHADOW_EDGE, FALSE_LIGHT_BIAS, FALSE_LIGHT_EDGE),
        "misclassified_pixels": int(np.isin(classes, MISCLASSIFIED).sum()),
        "mae": float(np.abs(error).mean()) if error.size else 0.0,
        "rmse": float(np.sqrt((error**2).mean())) if error.size else 0.0,
    }


class ErrorClassPass(Pass):
    """Error classes of a :class:`~hybrid.results.HardShadow` result against ``truth:<light>.visibility``.

    Classified are the light's receivers whose G-buffer point Embree's
    primary ray confirms; the others (a silhouette pixel, a back face the
    rasteriser kept) are left out and counted in ``excluded_primary_disagreement``.
    """

    def __init__(self, result, *, edge_width=DEFAULT_EDGE_WIDTH):
        self.edge_width = edge_width
        self.name = result.resource("error_class")
        self.result = result.key
        self.description = f"classify each receiver's error against the truth (edge width {edge_width} px)"
        self.inputs = (result.visibility, names.truth_visibility(result.light), names.receivers(result.light), names.PRIMARY_AGREEMENT)
        self.outputs = (self.name,)

    def options(self):
        return {"edge_width": self.edge_width}

    def execute(self, frame, inputs):
        raster, truth, receivers, agree = (inputs[name] for name in self.inputs)
        mask = receivers & agree
        classes = classify(raster, truth, mask, edge_width=self.edge_width)
        metrics = {**class_fractions(classes, raster, truth, mask), "excluded_primary_disagreement": int((receivers & ~agree).sum())}
        return {self.outputs[0]: classes, METRICS: metrics}
