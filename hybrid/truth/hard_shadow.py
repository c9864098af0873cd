"""Hard-shadow truth: binary visibility of each receiver to a point or directional light, traced by Embree.

Rays start at the G-buffer's own float32 points, offset by Waechter & Binder's
method (:mod:`reference.ray_offset`), and stop at the light.
"""

import numpy as np

from reference import directional_visibility, point_visibility

from ..core import names
from ..core.graph import METRICS, Accounting, Pass


def toward_light(light):
    """Where ``light``'s shadow rays go, as :mod:`reference`'s shadow queries take it: ``to_light`` for a directional light, else ``light_position``."""
    return {"to_light": -light.direction} if light.kind == "directional" else {"light_position": light.position}


class HardShadowTruthPass(Pass):
    """Binary visibility of each receiver to a light: an Embree occlusion query from the offset point."""

    accounting = Accounting.TRUTH

    def __init__(self, light):
        self.light = light
        self.name = self.result = names.result_key(names.TRUTH, light.name)
        self.description = f"trace shadow rays from every receiver to '{light.name}' (Embree)"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name))
        self.outputs = (names.truth_visibility(light.name),)

    def options(self):
        return {"ray_offset": "Waechter & Binder 2019 (integer ULPs)", "segment_end": "stops at the light"}

    def execute(self, frame, inputs):
        positions, normals, mask = (inputs[name] for name in self.inputs)
        points, point_normals = positions[mask], normals[mask]
        if self.light.kind == "directional":
            lit = directional_visibility(frame.trace_scene, points, point_normals, -self.light.direction)
        else:
            lit = point_visibility(frame.trace_scene, points, point_normals, self.light.position)
        visibility = np.zeros(mask.shape, dtype=np.float32)
        visibility[mask] = lit
        return {self.outputs[0]: visibility, METRICS: {"rays": int(mask.sum())}}
