"""Truth passes: Embree ray tracing (package :mod:`reference`) at the G-buffer's own points.

:class:`HardShadowTruthPass` traces binary visibility from every receiver to
a light; :class:`PrimaryVisibilityPass` checks the G-buffer itself against
Embree's primary hits through the same pixel centres, so that primary
visibility is validated apart from the shadow techniques.
"""

import numpy as np

from reference import directional_visibility, point_visibility, primary_hits

from . import gbuffer
from .graph import METRICS, Pass

# A G-buffer pixel agrees with the primary ray when it holds the same triangle,
# or a point within this fraction of the eye distance of the ray's hit (the
# pixel centre lies on an edge shared by two triangles).
PRIMARY_TOLERANCE = 1e-3


def receivers(light, positions, coverage, normals):
    """Pixels whose surface the light can reach: inside its cone and facing it, (H, W) bool.

    A surface facing away from the light is in its own (attached) shadow and
    its shading term N.L is zero whatever a technique's visibility says, so
    such pixels are no receivers of that light: they are left out of the
    comparison and of the error fractions.
    """
    mask = coverage.copy()
    points = positions[coverage].astype(np.float64)
    facing = np.einsum("ij,ij->i", normals[coverage], light.to_light(points)) > 0.0
    mask[coverage] = light.illuminates(points) & facing
    return mask


def receivers_resource(light):
    """The resource holding ``light``'s receivers: ``light:<name>.receivers``."""
    return f"light:{light.name}.receivers"


class ReceiversPass(Pass):
    """The receivers of one light (:func:`receivers`), computed once for every pass that compares."""

    reusable = True

    def __init__(self, light):
        self.light = light
        self.name = receivers_resource(light)
        self.description = f"the pixels '{light.name}' can light: in its reach and facing it"
        self.inputs = (gbuffer.POSITION, gbuffer.COVERAGE, gbuffer.NORMAL)
        self.outputs = (receivers_resource(light),)

    def execute(self, frame, inputs):
        mask = receivers(self.light, inputs[gbuffer.POSITION], inputs[gbuffer.COVERAGE], inputs[gbuffer.NORMAL])
        return {self.outputs[0]: mask}


class HardShadowTruthPass(Pass):
    """Binary visibility of each receiver to a light: an Embree occlusion query from the offset point."""

    counts_as_cost = True
    reusable = True

    def __init__(self, light):
        self.light = light
        self.name = f"truth:{light.name}"
        self.result = self.name
        self.description = f"trace shadow rays from every receiver to '{light.name}' (Embree)"
        self.inputs = (gbuffer.POSITION, gbuffer.NORMAL, receivers_resource(light))
        self.outputs = (f"truth:{light.name}.visibility",)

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


class PrimaryVisibilityPass(Pass):
    """Share of covered pixels whose G-buffer point matches Embree's primary hit."""

    name = "validate.primary"
    result = "gbuffer"
    reusable = True
    description = "check G-buffer points against Embree primary hits through the pixel centres"
    inputs = (gbuffer.POSITION, gbuffer.COVERAGE, gbuffer.TRIANGLE)
    outputs = ("gbuffer.primary_agreement",)

    def execute(self, frame, inputs):
        agree, _ = primary_agreement(frame, inputs[gbuffer.POSITION], inputs[gbuffer.COVERAGE], inputs[gbuffer.TRIANGLE])
        covered = inputs[gbuffer.COVERAGE]
        share = float(agree[covered].mean()) if covered.any() else 1.0
        return {self.outputs[0]: agree, METRICS: {"primary_agreement": share}}


def primary_agreement(frame, positions, coverage, triangle):
    """(H, W) bool: the G-buffer agrees with Embree's primary ray; and the hit dict."""
    eye, directions = frame.scene.camera.pixel_rays()
    shape = coverage.shape
    origins = np.broadcast_to(eye, directions.shape).reshape(-1, 3)
    hits = primary_hits(frame.trace_scene, origins, directions.reshape(-1, 3))
    hit = np.isfinite(hits["t"]).reshape(shape)
    same_triangle = hits["prim_id"].reshape(shape) == triangle
    with np.errstate(invalid="ignore"):  # misses hold NaN positions and compare False
        distance = np.linalg.norm(hits["position"].reshape(*shape, 3) - positions, axis=-1)
        close = distance <= PRIMARY_TOLERANCE * hits["t"].reshape(shape)
    agree = np.where(coverage, hit & (same_triangle | close), ~hit)
    return agree, hits
