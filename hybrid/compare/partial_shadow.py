"""A hard shadow judged as soft: the errors of a fractional visibility that the 0.5 threshold does not see.

A filtered shadow map (PCF, VSM, EVSM, MSM) or an engine's buffer holds
values between 0 and 1, where the truth of a point-like light is 0 or 1.
The error classes (:mod:`hybrid.compare.error_classes`) threshold at 0.5,
so a receiver the truth lights and the technique darkens to 0.6 counts as
correct, though the viewer sees a shadow there: variance shadow maps darken
a band of lit receivers beside every caster that way (Donnelly and
Lauritzen 2006, Chebyshev's bound is not tight), and a wide PCF kernel
lightens the inside of a shadow. Beside the thresholded classes, each
receiver of the comparison gets one of

- *within tolerance*: ``|Vr - Vt| <= tolerance`` (:data:`TOLERANCE`, an
  error a viewer sees as a wrong shade);
- *partial darkening*: the truth lights it, the technique darkens it by more
  than the tolerance but keeps it at 0.5 or above;
- *partial light*: the truth shadows it, the technique lights it by more
  than the tolerance but keeps it below 0.5;
- *misclassified*: on the wrong side of 0.5 (the error classes say how);

and the absolute error ``|Vr - Vt|`` is kept as a map. Shares are of the
receivers the error classes count.
"""

import numpy as np

from ..core import names
from ..core.graph import METRICS, Pass
from . import error_classes
from .transmittance import LARGE_ERROR as TOLERANCE

NOT_RECEIVER, WITHIN_TOLERANCE, PARTIAL_DARKENING, PARTIAL_LIGHT, MISCLASSIFIED = range(5)
CLASS_LABELS = {
    NOT_RECEIVER: ("not a receiver", "#303030"),
    WITHIN_TOLERANCE: (f"within {TOLERANCE} of the truth", "#d9d9d9"),
    PARTIAL_DARKENING: ("partial darkening (lit, >= 0.5)", "#ff7f0e"),
    PARTIAL_LIGHT: ("partial light (shadow, < 0.5)", "#17becf"),
    MISCLASSIFIED: ("misclassified (error classes)", "#7f7f7f"),
}
PARTIAL = (PARTIAL_DARKENING, PARTIAL_LIGHT)


def partial_classes(raster, truth, receivers, *, tolerance=TOLERANCE):
    """The class of every pixel, an int8 (H, W) image of the constants above."""
    raster, lit = np.asarray(raster, dtype=np.float64), np.asarray(truth) >= 0.5
    error = np.abs(raster - lit)
    classes = np.full(lit.shape, NOT_RECEIVER, dtype=np.int8)
    classes[receivers & (error <= tolerance)] = WITHIN_TOLERANCE
    off = receivers & (error > tolerance)
    classes[off & lit & (raster >= 0.5)] = PARTIAL_DARKENING
    classes[off & ~lit & (raster < 0.5)] = PARTIAL_LIGHT
    classes[receivers & ((raster >= 0.5) != lit)] = MISCLASSIFIED
    return classes


def partial_fractions(classes, raster, receivers, *, tolerance=TOLERANCE):
    """``partial_darkening``, ``partial_light`` and ``fractional`` (values strictly inside (tolerance, 1 - tolerance)) as shares of ``receivers``; None without one."""
    count = int(receivers.sum())
    if count == 0:
        return {"partial_darkening": None, "partial_light": None, "fractional": None}
    values = np.asarray(raster, dtype=np.float64)[receivers]
    return {
        "partial_darkening": float((classes == PARTIAL_DARKENING).sum()) / count,
        "partial_light": float((classes == PARTIAL_LIGHT).sum()) / count,
        "fractional": float(((values > tolerance) & (values < 1.0 - tolerance)).mean()),
    }


class PartialShadowPass(Pass):
    """``<p>:<light>.partial_class`` and ``<p>:<light>.abs_error`` of a hard-shadow result, over the error classes' receivers."""

    def __init__(self, result, receivers):
        """``receivers``: the resource of the error classes (their non-receiver code marks the pixels left out)."""
        self.name = result.resource("partial_class")
        self.result = result.key
        self.description = f"judge {result.producer}'s visibility of '{result.light}' as soft: partial darkening and light beyond {TOLERANCE}"
        self.inputs = (result.visibility, names.truth_visibility(result.light), receivers)
        self.outputs = (self.name, result.resource("abs_error"))

    def options(self):
        return {"tolerance": TOLERANCE}

    def execute(self, frame, inputs):
        raster, truth, classified = (inputs[name] for name in self.inputs)
        receivers = classified != error_classes.NOT_RECEIVER
        classes = partial_classes(raster, truth, receivers)
        error = np.where(receivers, np.abs(raster.astype(np.float64) - (truth >= 0.5)), 0.0).astype(np.float32)
        return {self.outputs[0]: classes, self.outputs[1]: error, METRICS: partial_fractions(classes, raster, receivers)}
