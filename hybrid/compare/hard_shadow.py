"""The comparison of a hard-shadow result (:class:`hybrid.core.results.HardShadow`) with the light's truth.

For every light a producer shadows: the light's ray-traced visibility (owned
by the analysis, one per light), the error classes of each receiver
(:mod:`hybrid.compare.error_classes`, whose caster seams read the truth's
first occluders and the same-plane neighbours, and whose bias displacement
the truth from displaced points, and whose distance-field causes, for a
result marched through a field, :mod:`hybrid.compare.field_errors`, with
the truth's occluders' thickness), the same receivers judged as soft
(:mod:`hybrid.compare.partial_shadow`: partial darkening and light, the
absolute error), and, where the producer wrote its
shadow-map texel coordinates, the sampling-error metric d
(:mod:`hybrid.compare.sampling_error`). Per producer, one preview shaded
with its visibility of every light, beside the truth's (:mod:`hybrid.compare.shading`).
"""

from ..core.results import HARD_SHADOWS, HardShadow
from . import compares, truths_of
from .error_classes import ErrorClassPass
from .field_errors import FieldErrorPass, march_layers
from .partial_shadow import PartialShadowPass
from .same_plane import SamePlanePass
from .sampling_error import ReceiverGeometryPass, SamplingErrorPass
from .shading import request_preview, request_truth_preview


@compares(HardShadow)
def compare_hard_shadow(result, graph):
    light = graph.scene.light(result.light)
    graph.request(graph.truth_visibility(light))
    request_truth_preview(graph)
    error_classes = ErrorClassPass(result, edge_width=graph.settings.edge_width)
    graph.once(SamePlanePass.name, lambda: [SamePlanePass()])
    graph.truth_occluder(light)
    graph.truth_displaced(light)
    if result.field_cell > 0:  # marched through a distance field: its own causes first
        graph.truth_occluder_thickness(light)
        graph.add(FieldErrorPass(result))
        graph.request(*march_layers(result))
    graph.add(error_classes)
    partial = PartialShadowPass(result, error_classes.name)
    graph.add(partial)
    graph.request(result.visibility, *error_classes.outputs, *partial.outputs)
    if result.texels:
        d = SamplingErrorPass(result, light)
        graph.once(d.geometry, lambda: [ReceiverGeometryPass(light)])
        graph.add(d)
        graph.request(*d.outputs)
    request_preview(result.producer, graph)


@truths_of(HARD_SHADOWS)
def hard_shadow_truths(graph):
    """Every point-like light's truth and the truth's preview, with no technique to compare."""
    graph.request(*(graph.truth_visibility(light) for light in graph.scene.lights if light.kind != "area"))
    request_truth_preview(graph)
