"""The hard-shadow truth at displaced points: what a light sees from each receiver moved as a shadow bias moves it (Embree).

A shadow map's bias does not blur the shadow: it moves the point the map is
asked about. A *normal bias* (normal offset, Holbert 2011) looks up
``p + s n`` instead of ``p``: on a plane that is the plane raised by ``s``,
whose shadow is the true one translated toward its caster, so one side of it
is falsely lit and the other falsely shadowed. A *depth bias* ``b`` passes a
receiver whose occluder lies within ``b`` of it along the light: that is the
point ``p + b l`` (``l`` toward the light) looking past those occluders, so
contact shadows go missing (peter-panning; Williams 1978, Dietrich 2001).

For each family this pass traces the binary truth from ``p + s n`` and from
``p + s l`` for a ladder of offsets :data:`LADDER` times the receivers'
median pixel footprint (the world size of one pixel at its receiver, so the
ladder follows the scene's scale and the image's size). The error classes
fit the rung that best explains a technique's errors
(:mod:`hybrid.compare.error_classes`). ``n`` is the G-buffer normal turned
toward the eye: the side of the surface the camera sees, the side an engine
offsets to. For a point or spot light ``l`` is the direction toward it, so
``p + s l`` is a depth bias measured in world units along the ray (an
engine's perspective depth bias grows with distance; the fit reports the
offset at the receivers it explains).
"""

from dataclasses import dataclass

import numpy as np

from reference import directional_visibility, point_visibility

from ..core import names
from ..core.graph import METRICS, Accounting, Pass

#: Offsets tried, in receivers' median pixel footprints: a factor sqrt(2) apart, from half a pixel to 64.
LADDER = tuple(float(2.0 ** (k / 2)) for k in range(-2, 13))
#: The two ways a bias moves the point looked up, in the order of the traced stack.
FAMILIES = ("normal", "depth")


@dataclass(frozen=True)
class DisplacedTruth:
    """The truth from displaced receivers: ``visibility[f, k]`` (H, W) from each point moved by ``LADDER[k] * unit`` in family ``FAMILIES[f]``."""

    visibility: np.ndarray  # (len(FAMILIES), len(LADDER), H, W) float32 in {0, 1}
    unit: float  # the receivers' median pixel footprint, world units

    def offset(self, rung):
        """The offset of ladder rung ``rung`` in world units."""
        return LADDER[rung] * self.unit


def pixel_footprints(points, camera):
    """World size of one pixel at each of ``points`` (N, 3): its distance from the eye times a pixel's angle at the image's centre."""
    angle = 2.0 * np.tan(np.radians(camera.fov_y) / 2.0) / camera.height
    return np.linalg.norm(np.asarray(points, dtype=np.float64) - camera.eye, axis=-1) * angle


def toward_eye(points, normals, eye):
    """``normals`` (N, 3) at ``points``, each flipped where it faces away from ``eye``."""
    normals = np.asarray(normals, dtype=np.float64)
    away = np.einsum("ij,ij->i", normals, np.asarray(eye, dtype=np.float64) - points) < 0.0
    return np.where(away[:, None], -normals, normals)


class DisplacedTruthPass(Pass):
    """``truth:<light>.displaced``: a :class:`DisplacedTruth` of the light's receivers."""

    accounting = Accounting.TRUTH

    def __init__(self, light):
        self.light = light
        self.name = names.truth_displaced(light.name)
        self.result = names.result_key(names.TRUTH, light.name)
        self.description = f"trace shadow rays to '{light.name}' from every receiver moved by a ladder of normal and depth offsets (Embree)"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name))
        self.outputs = (self.name,)

    def options(self):
        return {"ladder_footprints": list(LADDER), "families": list(FAMILIES)}

    def execute(self, frame, inputs):
        positions, normals, mask = (inputs[name] for name in self.inputs)
        points = positions[mask].astype(np.float64)
        stack = np.zeros((len(FAMILIES), len(LADDER), *mask.shape), dtype=np.float32)
        if len(points) == 0:
            return {self.outputs[0]: DisplacedTruth(stack, 0.0), METRICS: {"displaced_rays": 0}}
        normal = toward_eye(points, normals[mask], frame.scene.camera.eye)
        unit = float(np.median(pixel_footprints(points, frame.scene.camera)))
        for f, family in enumerate(FAMILIES):
            for k, rung in enumerate(LADDER):
                moved = points + (normal * rung * unit if family == "normal" else self._toward_light(points, rung * unit))
                stack[f, k][mask] = self._visibility(frame.trace_scene, moved, normal)
        return {self.outputs[0]: DisplacedTruth(stack, unit), METRICS: {"displaced_rays": int(stack[..., 0, 0].size * len(points))}}

    def _toward_light(self, points, step):
        """Offsets of ``step`` toward the light; for a point light never past half the way to it (the ray must still point at it)."""
        if self.light.kind == "directional":
            l = -np.asarray(self.light.direction, dtype=np.float64)
            return np.broadcast_to(l * (step / np.linalg.norm(l)), points.shape)
        toward = np.asarray(self.light.position, dtype=np.float64) - points
        distance = np.linalg.norm(toward, axis=1, keepdims=True)
        return toward * (np.minimum(step, 0.5 * distance) / distance)

    def _visibility(self, trace_scene, points, normals):
        if self.light.kind == "directional":
            return directional_visibility(trace_scene, points, normals, -self.light.direction)
        return point_visibility(trace_scene, points, normals, self.light.position)
