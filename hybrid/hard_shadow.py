"""The comparison every hard-shadow technique gets: its visibility against the ray-traced truth."""

from . import gbuffer
from .error_classes import DEFAULT_EDGE_WIDTH, class_fractions, classify
from .graph import METRICS, Pass
from .techniques import resource
from .truth import receivers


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
            gbuffer.POSITION,
            gbuffer.COVERAGE,
        )
        self.outputs = (resource(technique, light.name, "error_class"),)

    def options(self):
        return {"edge_width": self.edge_width}

    def execute(self, frame, inputs):
        raster, truth = inputs[self.inputs[0]], inputs[self.inputs[1]]
        mask = receivers(self.light, inputs[gbuffer.POSITION], inputs[gbuffer.COVERAGE])
        classes = classify(raster, truth, mask, edge_width=self.edge_width)
        return {self.outputs[0]: classes, METRICS: class_fractions(classes, raster, truth, mask)}
