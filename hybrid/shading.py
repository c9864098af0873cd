"""Shading for previews: Lambert with the visibility of each light, the same for every technique.

Raster and truth images are shaded by this one function from the same
G-buffer, so the only difference between them is the visibility.
"""

import numpy as np

from . import gbuffer
from .graph import Pass

BACKGROUND = (0.05, 0.06, 0.08)


def shade(scene, positions, normals, coverage, visibilities):
    """Linear RGB (H, W, 3): albedo * (ambient + sum_l V_l * intensity_l * max(N.L, 0)).

    ``visibilities`` has one (H, W) array per scene light, or None for a
    light the source does not shadow (it then lights without shadow).
    """
    image = np.empty((*coverage.shape, 3), dtype=np.float32)
    image[:] = BACKGROUND
    points, point_normals = positions[coverage].astype(np.float64), normals[coverage]
    radiance = np.full(len(points), scene.ambient)
    for light, visibility in zip(scene.lights, visibilities):
        lit = light.illuminates(points)  # a spot's cone; N.L below clamps what faces away
        cos_theta = np.maximum(np.einsum("ij,ij->i", point_normals, light.to_light(points)), 0.0)
        v = 1.0 if visibility is None else visibility[coverage]
        radiance += lit * v * light.intensity * cos_theta
    image[coverage] = (scene.albedo * radiance)[:, None]
    return image


class ShadePass(Pass):
    """Shade the G-buffer with the visibility a source (a technique, or ``truth``) gives each light."""

    def __init__(self, source, scene, visibility_resources):
        """``visibility_resources``: per scene light, the resource with its visibility, or None."""
        self.scene = scene
        self.visibility_resources = tuple(visibility_resources)
        self.name = f"{source}.shade"
        self.description = f"shade the G-buffer with {source}'s visibility"
        needed = tuple(name for name in self.visibility_resources if name is not None)
        self.inputs = (gbuffer.POSITION, gbuffer.NORMAL, gbuffer.COVERAGE, *needed)
        self.outputs = (f"{source}.image",)

    def execute(self, frame, inputs):
        visibilities = [None if name is None else inputs[name] for name in self.visibility_resources]
        image = shade(self.scene, inputs[gbuffer.POSITION], inputs[gbuffer.NORMAL], inputs[gbuffer.COVERAGE], visibilities)
        return {self.outputs[0]: image}
