"""Translucent-shadow truth: the fraction of a point-like light reaching each receiver through translucent casters (Embree).

The product of ``1 - opacity`` over every surface the shadow ray crosses
(:func:`reference.transmittance`), walked hit by hit from the same offset
origins as the hard-shadow truth. Exact, up to float32 geometry: it has no
error bar.
"""

import numpy as np

from reference import transmittance

from ..core import names
from ..core.graph import METRICS, Accounting, Pass
from .hard_shadow import toward_light


class TransmittanceTruthPass(Pass):
    """``truth.transmittance:<light>.visibility``: each receiver's transmittance to a point-like light."""

    accounting = Accounting.TRUTH

    def __init__(self, light):
        self.light = light
        self.name = self.result = names.result_key(names.TRANSMITTANCE_TRUTH, light.name)
        self.description = f"walk shadow rays from every receiver to '{light.name}' through every translucent surface (Embree)"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name))
        self.outputs = (names.truth_transmittance(light.name),)

    def options(self):
        return {"ray_offset": "Waechter & Binder 2019 (integer ULPs)", "crossing": "each surface keeps 1 - opacity"}

    def execute(self, frame, inputs):
        positions, normals, mask = (inputs[name] for name in self.inputs)
        kept = transmittance(frame.trace_scene, positions[mask], normals[mask], frame.scene.triangle_opacity(), **toward_light(self.light))
        layer = np.zeros(mask.shape, dtype=np.float32)
        layer[mask] = kept
        metrics = {"receivers": int(mask.sum()), "translucent_share": float(np.mean((kept > 0.0) & (kept < 1.0))) if kept.size else None}
        return {self.outputs[0]: layer, METRICS: metrics}
