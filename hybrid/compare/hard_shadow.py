"""The comparison of a hard-shadow result (:class:`hybrid.results.HardShadow`) with the light's truth.

For every light a producer shadows: the light's ray-traced visibility (owned
by the analysis, one per light), the error classes of each receiver
(:mod:`hybrid.compare.error_classes`), and, where the producer wrote its
shadow-map texel coordinates, the sampling-error metric d
(:mod:`hybrid.compare.sampling_error`). Per producer, one preview shaded
with its visibility of every light, beside the truth's (:mod:`hybrid.compare.shading`).
"""

from .. import names
from ..results import HARD_SHADOWS, HardShadow
from . import compares, truths_of
from .error_classes import ErrorClassPass
from .sampling_error import SamplingErrorPass
from .shading import ShadePass


@compares(HardShadow)
def compare_hard_shadow(result, graph):
    light = graph.scene.light(result.light)
    graph.request(graph.truth_visibility(light), names.image(names.TRUTH))
    graph.once(("shade", names.TRUTH), lambda: [_shade_truth(graph)])
    error_classes = ErrorClassPass(result, edge_width=graph.settings.edge_width)
    graph.add(error_classes)
    graph.request(result.visibility, *error_classes.outputs)
    if result.texels:
        d = SamplingErrorPass(result, light)
        graph.add(d)
        graph.request(*d.outputs)
    graph.once(("shade", result.producer), lambda: _shade(result.producer, graph))


@truths_of(HARD_SHADOWS)
def hard_shadow_truths(graph):
    """Every light's truth and the truth's preview, with no technique to compare."""
    graph.request(*(graph.truth_visibility(light) for light in graph.scene.lights), names.image(names.TRUTH))
    graph.once(("shade", names.TRUTH), lambda: [_shade_truth(graph)])


def _shade(producer, graph):
    """The producer's preview: every light it shadows with its visibility, the others unshadowed."""
    shadowed = {r.light for r in graph.results if isinstance(r, HardShadow) and r.producer == producer}
    visibilities = [names.resource(producer, "visibility", light.name) if light.name in shadowed else None for light in graph.scene.lights]
    shade = ShadePass(producer, graph.scene, visibilities)
    graph.request(*shade.outputs)
    return [shade]


def _shade_truth(graph):
    """The truth's preview: every light with its ray-traced visibility."""
    lights = graph.scene.lights
    return ShadePass(names.TRUTH, graph.scene, [graph.truth_visibility(light) for light in lights])
