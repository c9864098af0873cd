"""The first occluder of each shadowed receiver: which scene mesh blocks its shadow ray, and how far along it (Embree).

Traced only for the receivers the hard-shadow truth calls shadowed, from the
same offset origins (:func:`reference.occluder.first_occluder`). The error
classes read both to find the seams between two casters' shadows, where
filtered shadow maps bleed light (:mod:`hybrid.compare.error_classes`).
"""

import numpy as np

from reference.occluder import first_occluder

from ..core import names
from ..core.graph import METRICS, Accounting, Pass
from .hard_shadow import toward_light


class OccluderPass(Pass):
    """``truth:<light>.occluder_distance`` (``inf`` where none) and ``truth:<light>.occluder`` (mesh index, -1 where none)."""

    accounting = Accounting.TRUTH

    def __init__(self, light):
        self.light = light
        self.name = names.truth_occluder(light.name)
        self.result = names.result_key(names.TRUTH, light.name)
        self.description = f"trace closest hits along the shadow rays of the receivers '{light.name}' does not reach (Embree)"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name), names.truth_visibility(light.name))
        self.outputs = (names.truth_occluder_distance(light.name), names.truth_occluder(light.name))

    def execute(self, frame, inputs):
        positions, normals, receivers, truth = (inputs[name] for name in self.inputs)
        shadowed = receivers & (truth < 0.5)
        distance, triangle = first_occluder(frame.trace_scene, positions[shadowed], normals[shadowed], **toward_light(self.light))
        distances, meshes = np.full(shadowed.shape, np.inf), np.full(shadowed.shape, -1)
        distances[shadowed] = distance
        meshes[shadowed] = np.where(triangle >= 0, frame.scene.triangle_mesh()[triangle], -1)
        return {self.outputs[0]: distances, self.outputs[1]: meshes, METRICS: {"occluder_rays": int(shadowed.sum())}}
