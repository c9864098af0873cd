"""The thickness of each shadowed receiver's first occluder where its shadow ray crosses it (Embree).

For the receivers the hard-shadow truth calls shadowed, the truth's own
shadow ray (from the same Waechter & Binder offset origins:
:func:`reference.visibility.shadow_legs`) is traced to its first hit, as
for the first occluder (:mod:`hybrid.truth.occluder`), and on to the next,
where it leaves the caster. At each of the two a ray goes along the hit
face's normal turned into the caster, and the distance to the next surface
it meets is the caster's thickness across that face: a box's side, a
sphere's diameter, 0 for a sheet with nothing behind it. The *local
thickness* is the lesser of the two, so a ray that enters a thin fin
through its top or its end and leaves through its side finds the fin thin.
The distance-field error classes compare it with a field's cell
(:mod:`hybrid.compare.field_errors`): a caster thinner than a cell may have
no sample inside it, and vanish from a sampled field.
"""

import numpy as np

from reference import offset_ray_origin
from reference.visibility import shadow_legs

from ..core import names
from ..core.graph import METRICS, Accounting, Pass
from .hard_shadow import toward_light


def crossing_thickness(trace_scene, points, normals, *, to_light=None, light_position=None):
    """(N,) the local thickness of each point's first occluder where its shadow ray crosses it (the module docstring); ``inf`` where nothing blocks the ray.

    ``points`` and ``normals`` (N, 3) are surface points and their normals;
    give exactly one of ``to_light`` (a directional light) or
    ``light_position`` (a point or spot light), as to the truth.
    """
    origins, directions, reach = shadow_legs(trace_scene, to_light, light_position)(np.asarray(points), np.asarray(normals))
    return crossing(trace_scene, origins, directions, reach)[2]


def crossing(trace_scene, origins, directions, reach=np.inf):
    """(distance, triangle, thickness, chord), each (N,): each ray's first hit within ``reach``, its face (-1 where none), the local thickness of what it crosses there and how far the ray goes on to the next surface, where it leaves (``inf`` where none)."""
    origins = np.asarray(origins)
    directions = np.asarray(np.broadcast_to(directions, origins.shape), np.float64)
    directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)  # Embree's t is a distance along unit directions
    t, prim, entry_normal = trace_scene.first_hit(origins, directions)
    blocked = (prim >= 0) & (t <= reach)
    thickness, chord = np.full(len(t), np.inf), np.full(len(t), np.inf)
    if not blocked.any():
        return np.where(blocked, t, np.inf), np.where(blocked, prim, -1), thickness, chord
    d = directions[blocked]
    entry = origins[blocked].astype(np.float64) + t[blocked, None] * d
    across_entry = _across(trace_scene, entry, entry_normal[blocked], d)
    start = offset_ray_origin(entry, entry_normal[blocked], d, scale=trace_scene.offset_scale)
    out, out_prim, exit_normal = trace_scene.first_hit(start, d)
    left = out_prim >= 0
    across_exit = np.full(len(d), np.inf)
    if left.any():
        exit_point = start[left].astype(np.float64) + out[left, None] * d[left]
        across_exit[left] = _across(trace_scene, exit_point, exit_normal[left], -d[left])  # into the caster, back along the ray's side
    thickness[blocked] = np.minimum(across_entry, across_exit)
    chord[blocked] = np.where(left, out, np.inf)
    return np.where(blocked, t, np.inf), np.where(blocked, prim, -1), thickness, chord


def _across(trace_scene, points, face_normals, into):
    """(N,) the distance from each surface point along its face's normal turned toward ``into`` to the next surface; 0 where there is none."""
    inward = face_normals * np.where(np.sum(face_normals * into, axis=1) >= 0.0, 1.0, -1.0)[:, None]
    start = offset_ray_origin(points, face_normals, inward, scale=trace_scene.offset_scale)
    distance, hit, _ = trace_scene.first_hit(start, inward)
    return np.where(hit >= 0, distance, 0.0)


class OccluderThicknessPass(Pass):
    """``truth:<light>.occluder_thickness``: the first occluder's local thickness where the shadow ray crosses it (``inf`` where none)."""

    accounting = Accounting.TRUTH

    def __init__(self, light):
        self.light = light
        self.name = names.truth_occluder_thickness(light.name)
        self.result = names.result_key(names.TRUTH, light.name)
        self.description = f"trace across the first occluder of each shadow ray toward '{light.name}', from where it enters and where it leaves (Embree)"
        self.inputs = (names.POSITION, names.NORMAL, names.receivers(light.name), names.truth_visibility(light.name))
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        positions, normals, receivers, truth = (inputs[name] for name in self.inputs)
        shadowed = receivers & (truth < 0.5)
        thickness = np.full(shadowed.shape, np.inf)
        if shadowed.any():
            thickness[shadowed] = crossing_thickness(frame.trace_scene, positions[shadowed], normals[shadowed], **toward_light(self.light))
        return {self.outputs[0]: thickness, METRICS: {"thickness_rays": 4 * int(shadowed.sum())}}
