"""The comparison of a transmittance result (:class:`hybrid.core.results.Transmittance`) with the ray-traced transmittance.

A producer's fraction of a point-like light that passes the translucent
casters, against the truth that walks every crossing
(:mod:`hybrid.truth.transmittance`), over the light's receivers that the
G-buffer check confirms. The truth is exact, so the errors are plain
numbers: MAE, RMSE, mean error and the largest error, over all and per
region of the truth, *blocked* (an opaque caster: 0), *translucent*
(strictly between 0 and 1) and *lit* (1); the share of receivers off by more
than :data:`LARGE_ERROR`; SSIM; and the per-pixel signed error.
"""

import numpy as np

from ..core import names
from ..core.graph import METRICS, Pass
from ..core.results import TRANSLUCENT_SHADOWS, Transmittance
from . import compares, truths_of
from .ambient_occlusion import fraction, masked_ssim
from .shading import request_preview, request_truth_preview

#: An error in transmittance a viewer sees as a wrong shade (about 13 of 255 grey levels).
LARGE_ERROR = 0.05


@compares(Transmittance)
def compare_transmittance(result, graph):
    truth = graph.truth_transmittance(graph.scene.light(result.light))
    request_truth_preview(graph)
    comparison = TransmittanceComparisonPass(result, truth)
    graph.add(comparison)
    graph.request(truth, result.visibility, *comparison.outputs)
    request_preview(result.producer, graph)


@truths_of(TRANSLUCENT_SHADOWS)
def transmittance_truths(graph):
    """Every point-like light's transmittance and the truth's preview, with no technique to compare."""
    graph.request(*(graph.truth_transmittance(light) for light in graph.scene.lights if light.kind != "area"))
    request_truth_preview(graph)


def transmittance_errors(test, truth, mask, suffix=""):
    """``mae``, ``rmse``, ``mean_error``, ``max_error`` and ``large_error`` (share above :data:`LARGE_ERROR`) of ``test - truth`` over ``mask``; None where it is empty."""
    keys = ("mae", "rmse", "mean_error", "max_error", "large_error")
    if not mask.any():
        return {key + suffix: None for key in keys}
    d = test[mask].astype(np.float64) - truth[mask]
    values = (np.abs(d).mean(), np.sqrt(np.mean(d**2)), d.mean(), np.abs(d).max(), np.mean(np.abs(d) > LARGE_ERROR))
    return {key + suffix: float(value) for key, value in zip(keys, values)}


class TransmittanceComparisonPass(Pass):
    """A producer's transmittance against the ray-traced one, per region of the truth."""

    def __init__(self, result, truth):
        light = result.light
        self.name = result.resource("compare")
        self.result = result.key
        self.description = f"{result.producer}'s transmittance of '{light}' against the ray-traced one"
        self.inputs = (result.visibility, truth, names.receivers(light), names.PRIMARY_AGREEMENT)
        self.outputs = (result.resource("error"),)

    def options(self):
        return {"large_error": LARGE_ERROR}

    def execute(self, frame, inputs):
        test, truth, receivers, agree = (inputs[name] for name in self.inputs)
        domain = receivers & agree
        regions = {"": domain, "_blocked": domain & (truth == 0.0), "_translucent": domain & (truth > 0.0) & (truth < 1.0), "_lit": domain & (truth == 1.0)}
        metrics = {}
        for suffix, mask in regions.items():
            metrics.update(transmittance_errors(test, truth, mask, suffix))
            metrics[f"fraction{suffix or '_all'}"] = fraction(mask, domain)
        metrics["ssim"] = masked_ssim(truth, test, domain)
        metrics["excluded_primary_disagreement"] = int((receivers & ~agree).sum())
        error = np.where(domain, test.astype(np.float64) - truth, 0.0).astype(np.float32)
        return {self.outputs[0]: error, METRICS: metrics}
