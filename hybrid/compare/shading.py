"""Shading for previews: the same for every producer and its truth, so only visibility or AO differs.

:class:`ShadePass` lights the G-buffer with Lambert and each light's
visibility; :class:`AOShadePass` lights it with a uniform sky attenuated by
an AO image.
"""

import numpy as np

from ..core import names
from ..core.graph import Accounting, Pass

BACKGROUND = (0.05, 0.06, 0.08)
# The ambient light AO-shaded images are lit by: a uniform white sky.
SKY = 1.0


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


def _scene_only(source):
    """The truth's preview depends on the scene alone: a sweep shades it once (``Accounting.SCENE``), a technique's every time."""
    return Accounting.SCENE if names.is_truth(source) else Accounting.ANALYSIS


class ShadePass(Pass):
    """Shade the G-buffer with the visibility a source (a technique, or ``truth``) gives each light."""

    def __init__(self, source, scene, visibility_resources):
        """``visibility_resources``: per scene light, the resource with its visibility, or None."""
        self.scene = scene
        self.accounting = _scene_only(source)
        self.visibility_resources = tuple(visibility_resources)
        self.name = names.resource(source, "shade")
        self.description = f"shade the G-buffer with {source}'s visibility"
        needed = tuple(name for name in self.visibility_resources if name is not None)
        self.inputs = (names.POSITION, names.NORMAL, names.COVERAGE, *needed)
        self.outputs = (names.image(source),)

    def execute(self, frame, inputs):
        visibilities = [None if name is None else inputs[name] for name in self.visibility_resources]
        image = shade(self.scene, inputs[names.POSITION], inputs[names.NORMAL], inputs[names.COVERAGE], visibilities)
        return {self.outputs[0]: image}


class AOShadePass(Pass):
    """``<source>.image``: the G-buffer lit by a uniform sky, attenuated by an AO image.

    Linear RGB ``albedo * SKY * AO``, the background in the report's colour:
    the image AO is made for, and what FLIP compares.
    """

    def __init__(self, source, ao_resource):
        self.accounting = _scene_only(source)
        self.name = names.resource(source, "shade")
        self.description = f"shade the G-buffer with {ao_resource} under a uniform sky"
        self.inputs = (ao_resource, names.COVERAGE)
        self.outputs = (names.image(source),)

    def execute(self, frame, inputs):
        ao, coverage = inputs[self.inputs[0]], inputs[names.COVERAGE]
        image = np.empty((*coverage.shape, 3), dtype=np.float32)
        image[:] = BACKGROUND
        image[coverage] = (frame.scene.albedo * SKY * ao[coverage])[:, None]
        return {self.outputs[0]: image}


def request_preview(producer, graph):
    """Once per producer: its preview, every light it shadows with its visibility, the others unshadowed."""

    def make():
        shadowed = {r.light for r in graph.results if r.producer == producer and hasattr(r, "light")}
        visibilities = [names.resource(producer, "visibility", l.name) if l.name in shadowed else None for l in graph.scene.lights]
        shade = ShadePass(producer, graph.scene, visibilities)
        graph.request(*shade.outputs)
        return [shade]

    graph.once(("shade", producer), make)


def request_truth_preview(graph):
    """Once: the truth's preview, every light with its ray-traced visibility (a point-like light's transmittance where casters are translucent)."""

    def truth(light):
        translucent = graph.scene.translucent and light.kind != "area"
        return graph.truth_transmittance(light) if translucent else graph.truth_visibility(light)

    def make():
        shade = ShadePass(names.TRUTH, graph.scene, [truth(light) for light in graph.scene.lights])
        graph.request(*shade.outputs)
        return [shade]

    graph.once(("shade", names.TRUTH), make)
