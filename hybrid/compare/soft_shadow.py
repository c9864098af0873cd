"""The comparison of a soft-shadow result (:class:`hybrid.core.results.SoftShadow`) with the area light's truth.

The visible fraction a producer writes against the ray-traced one, over the
light's receivers that the G-buffer check confirms: MAE, RMSE and mean
error with the truth's noise taken out and 95% intervals
(:mod:`hybrid.compare.noisy_truth`), over all and per region, *umbra*
(truth's pilot below ``UMBRA``), *penumbra* and *lit* (above ``LIT``);
SSIM of the visibility; FLIP of the visibility and of the shaded images
(the producer's preview against the truth's, overall and per region); the
per-pixel signed error. One truth per area
light, owned by the analysis (:meth:`~hybrid.pipeline.analysis.GraphBuilder.truth_visibility`);
previews shaded like the hard shadows'.
"""

import numpy as np

from reference import REPLICATES

from ..core import names
from ..core.graph import METRICS, Pass
from ..core.results import SOFT_SHADOWS, SoftShadow
from ..truth.soft_shadow import WHAT as TRUTH_LAYERS
from . import compares, truths_of
from .ambient_occlusion import fraction, masked_flip, masked_ssim
from .noisy_truth import SampledTruth, error_estimates
from .penumbra import request_penumbrae
from .shading import request_preview, request_truth_preview

UMBRA, LIT = 0.05, 0.95  # regions by the truth's pilot (independent of the estimate's noise)


@compares(SoftShadow)
def compare_soft_shadow(result, graph):
    truth = graph.truth_visibility(graph.scene.light(result.light))
    graph.request(*truth_layers(result.light))
    request_truth_preview(graph)
    request_penumbrae(result.key, result.visibility, result.light, graph)
    request_penumbrae(names.result_key(names.TRUTH, result.light), truth, result.light, graph)
    comparison = SoftShadowComparisonPass(result)
    graph.add(comparison)
    graph.request(result.visibility, *comparison.outputs)
    request_preview(result.producer, graph)


@truths_of(SOFT_SHADOWS)
def soft_shadow_truths(graph):
    """Every area light's truth and the truth's preview, with no technique to compare."""
    for light in graph.scene.lights:
        if light.kind == "area":
            truth = graph.truth_visibility(light)
            graph.request(*truth_layers(light.name))
            request_penumbrae(names.result_key(names.TRUTH, light.name), truth, light.name, graph)
    request_truth_preview(graph)


def truth_layers(light):
    """Every layer of an area light's truth, its error bars with it (``truth:<l>.stderr``, ``.spread``, ``.samples``, ...), as the AO truth writes its own."""
    return tuple(names.resource(names.TRUTH, what, light) for what in TRUTH_LAYERS)


class SoftShadowComparisonPass(Pass):
    """A producer's visible fraction against the area light's truth, per region, with intervals."""

    def __init__(self, result):
        light = result.light
        self.name = result.resource("compare")
        self.result = result.key
        self.description = f"{result.producer}'s visible fraction of '{light}' against the ray-traced one"
        truth = [names.resource(names.TRUTH, what, light) for what in ("visibility", "stderr", "spread", "samples", "selection")]
        images = (names.image(names.TRUTH), names.image(result.producer))  # the previews, shaded alike
        self.inputs = (result.visibility, *truth, names.receivers(light), names.PRIMARY_AGREEMENT, *images)
        self.outputs = (result.resource("error"),)

    def options(self):
        return {"umbra_below": UMBRA, "lit_above": LIT}

    def execute(self, frame, inputs):
        test, truth, stderr, spread, samples, selection, receivers, agree, truth_image, image = (inputs[name] for name in self.inputs)
        domain = receivers & agree
        sampled = SampledTruth.from_layers(truth, stderr, spread, samples)  # a ray's share of the light weighs at most 1
        regions = {"": domain, "_umbra": domain & (selection < UMBRA), "_penumbra": domain & (selection >= UMBRA) & (selection <= LIT), "_lit": domain & (selection > LIT)}
        metrics = error_estimates(test, sampled, regions, replicates=REPLICATES)
        for suffix, mask in regions.items():
            metrics[f"fraction{suffix or '_all'}"] = fraction(mask, domain)
            metrics[f"flip{suffix}"] = masked_flip(truth_image, image, mask)
        metrics["ssim"] = masked_ssim(truth, test, domain)
        grey = [np.repeat(np.clip(v, 0.0, 1.0)[..., None], 3, axis=-1) for v in (truth, test)]
        metrics["flip_visibility"] = masked_flip(*grey, domain)
        metrics["excluded_primary_disagreement"] = int((receivers & ~agree).sum())
        error = np.where(domain, test.astype(np.float64) - truth, 0.0).astype(np.float32)
        return {self.outputs[0]: error, METRICS: metrics}
