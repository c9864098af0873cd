"""Primary visibility checked: does the raster G-buffer hold the surface Embree's primary ray hits?

Every comparison is made at the G-buffer's points; this pass says how far
those points can be trusted, pixel by pixel (``gbuffer.primary_agreement``).
"""

import numpy as np

from reference import primary_hits

from ..core import names
from ..core.graph import METRICS, Accounting, Pass

# A G-buffer pixel agrees with the primary ray when it holds the same triangle,
# or a point within this fraction of the eye distance of the ray's hit (the
# pixel centre lies on an edge shared by two triangles).
PRIMARY_TOLERANCE = 1e-3


class PrimaryVisibilityPass(Pass):
    """Share of covered pixels whose G-buffer point matches Embree's primary hit."""

    name = "validate.primary"
    result = names.GBUFFER
    accounting = Accounting.SCENE
    description = "check G-buffer points against Embree primary hits through the pixel centres"
    inputs = (names.POSITION, names.COVERAGE, names.TRIANGLE)
    outputs = (names.PRIMARY_AGREEMENT,)

    def execute(self, frame, inputs):
        agree, _ = primary_agreement(frame, inputs[names.POSITION], inputs[names.COVERAGE], inputs[names.TRIANGLE])
        covered = inputs[names.COVERAGE]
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
