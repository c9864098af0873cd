"""The hard-shadow family: every technique that writes a binary visibility per light.

:class:`HardShadowTechnique` gives each such technique the same comparison:
the light's ray-traced truth, the error classes of DESIGN.md, and images
shaded with the technique's and the truth's visibility.
"""

from .error_classes import DEFAULT_EDGE_WIDTH, class_fractions, classify
from .graph import METRICS, Pass
from .shading import ShadePass
from .technique import Technique, resource
from .truth import HardShadowTruthPass, ReceiversPass, receivers_resource


class HardShadowTechnique(Technique):
    """Base of techniques that write ``<technique>:<light>.visibility``.

    Subclasses implement :meth:`light_passes` (their own work for one light)
    and may list extra report outputs in :meth:`light_outputs`.
    """

    def light_passes(self, light):
        raise NotImplementedError

    def light_outputs(self, light):
        return ()

    def graph(self, scene, settings):
        passes = [ReceiversPass(light) for light in scene.lights]
        passes += [HardShadowTruthPass(light) for light in scene.lights]
        passes.append(ShadePass("truth", scene, [f"truth:{light.name}.visibility" for light in scene.lights]))
        requested = ["truth.image"]
        shaded = []
        for light in scene.lights:
            if not self.supports(light):
                shaded.append(None)
                continue
            visibility = resource(self.name, light.name, "visibility")
            passes += self.light_passes(light)
            passes.append(ErrorClassPass(self.name, light, edge_width=settings.edge_width))
            shaded.append(visibility)
            requested += [f"truth:{light.name}.visibility", visibility, resource(self.name, light.name, "error_class")]
            requested += self.light_outputs(light)
        passes.append(ShadePass(self.name, scene, shaded))
        requested.append(f"{self.name}.image")
        return passes, requested


class ErrorClassPass(Pass):
    """Error classes of ``<technique>:<light>.visibility`` against ``truth:<light>.visibility``."""

    def __init__(self, technique, light, *, edge_width=DEFAULT_EDGE_WIDTH):
        self.light, self.edge_width = light, edge_width
        self.name = f"{technique}:{light.name}.error_class"
        self.result = f"{technique}:{light.name}"
        self.description = f"classify each receiver's error against the truth (edge width {edge_width} px)"
        self.inputs = (
            resource(technique, light.name, "visibility"),
            f"truth:{light.name}.visibility",
            receivers_resource(light),
        )
        self.outputs = (resource(technique, light.name, "error_class"),)

    def options(self):
        return {"edge_width": self.edge_width}

    def execute(self, frame, inputs):
        raster, truth, mask = (inputs[name] for name in self.inputs)
        classes = classify(raster, truth, mask, edge_width=self.edge_width)
        return {self.outputs[0]: classes, METRICS: class_fractions(classes, raster, truth, mask)}
