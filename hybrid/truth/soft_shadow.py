"""Soft-shadow truth: an area light's visible fraction and shadowed irradiance at every receiver (Embree).

Sampled as the AO truth is (:class:`hybrid.truth.ambient_occlusion.TruthSampling`,
the analysis's one truth sampling): replicates for the error bars, a
discarded pilot for the counts, which also selects regions (umbra,
penumbra) independently of the estimate's noise and, its seed being fixed,
of the truth's seed.
"""

from dataclasses import replace

import numpy as np

from reference import AreaLightGeometry, adaptive_area_light_visibility, area_light_visibility

from ..core import names
from ..core.graph import METRICS, Accounting, Pass
from .pooled_error import pooled_stderr

WHAT = ("visibility", "stderr", "spread", "selection", "irradiance", "irradiance_stderr", "samples")


class SoftShadowTruthPass(Pass):
    """The area light's visible fraction (``truth:<light>.visibility``) and irradiance, with their error bars."""

    accounting = Accounting.TRUTH

    def __init__(self, light, sampling, seed):
        self.light, self.sampling, self.seed = light, sampling, seed
        self.name = self.result = names.result_key(names.TRUTH, light.name)
        self.description = f"trace shadow rays from every receiver to points of area light '{light.name}' (Embree)"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name))
        self.outputs = tuple(names.resource(names.TRUTH, what, light.name) for what in WHAT)

    def options(self):
        from dataclasses import asdict

        return {**asdict(self.sampling), "seed": self.seed, "light": self.light.shape, "light_extent": self.light.extent}

    def execute(self, frame, inputs):
        positions, normals, mask = (inputs[name] for name in self.inputs)
        light, sampling = AreaLightGeometry(**self.light.geometry), self.sampling
        points, point_normals = positions[mask], normals[mask]
        if sampling.samples:
            estimate = area_light_visibility(frame.trace_scene, points, point_normals, light, samples=sampling.samples, sequence=sampling.sequence, seed=self.seed, selection=True)
        else:
            estimate = adaptive_area_light_visibility(
                frame.trace_scene, points, point_normals, light, tolerance=sampling.tolerance,
                min_samples=sampling.min_samples, max_samples=sampling.max_samples, sequence=sampling.sequence, seed=self.seed,
            )  # fmt: skip
        errors = ("visibility_stderr", "irradiance_stderr")
        pooled = pooled_stderr(np.array([getattr(estimate, e) for e in errors]), estimate.samples, mask, positions, normals, frame.scene.camera.eye)
        estimate = replace(estimate, **dict(zip(errors, pooled)))  # error bars with a normal's tails (hybrid.truth.pooled_error)
        values = (estimate.visibility, estimate.visibility_stderr, estimate.visibility_spread, estimate.selection,
                  estimate.irradiance, estimate.irradiance_stderr, estimate.samples)  # fmt: skip
        layers = {}
        for name, value in zip(self.outputs, values):
            layer = np.zeros(mask.shape, dtype=np.float32)
            layer[mask] = value
            layers[name] = layer
        metrics = {"rays": estimate.rays, "pilot_rays": estimate.pilot}
        if estimate.samples.size:
            metrics.update(samples_mean=float(estimate.samples.mean()), stderr_rms=float(np.sqrt(np.mean(estimate.visibility_stderr**2))))
        return {**layers, METRICS: metrics}
