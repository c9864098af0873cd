"""Any producer of a result kind gets that kind's comparison: nothing about the comparison is a technique's."""

from dataclasses import replace

import numpy as np
from conftest import traced_ao_definitions

from hybrid.core import names
from hybrid.pipeline.analysis import analyze, build_graph
from hybrid.core.graph import Pass
from hybrid.core.results import AmbientOcclusion, Definition, HardShadow
from hybrid.scene.builtin import builtin_scene


class CopyPass(Pass):
    """Writes ``output`` from ``source`` through ``change``: a stand-in for another renderer's buffer."""

    def __init__(self, name, source, output, change):
        self.name, self.inputs, self.outputs, self.change = name, (source,), (output,), change

    def execute(self, frame, inputs):
        return {self.outputs[0]: self.change(inputs[self.inputs[0]])}


class Producer:
    """Not a registered technique: just passes and the results they write."""

    options_dict = dict  # no options
    effect = "hard_shadows"

    def __init__(self, passes, results):
        self._passes, self._results = passes, results

    def passes(self, scene, settings):
        return self._passes

    def results(self, scene):
        return self._results

    def outputs(self, scene):
        return ()


def _scene():
    return replace(builtin_scene("sphere-over-plane").with_resolution(64, 48), techniques=())


def test_a_producer_that_copies_the_truth_has_no_error_and_one_that_inverts_it_is_all_wrong(gl_ctx):
    truth = names.truth_visibility("sun")
    producers = {
        "oracle": Producer([CopyPass("oracle", truth, "oracle:sun.visibility", lambda v: v)], [HardShadow("oracle", "sun")]),
        "inverse": Producer([CopyPass("inverse", truth, "inverse:sun.visibility", lambda v: 1 - v)], [HardShadow("inverse", "sun")]),
    }
    results = analyze(_scene(), producers, repeats=0).document["results"]
    assert results["oracle:sun"]["metrics"]["misclassified"] == 0.0
    assert results["inverse:sun"]["metrics"]["misclassified"] == 1.0


def test_an_ao_producer_is_compared_with_the_truth_of_the_definition_it_declares(gl_ctx):
    coverage = names.COVERAGE
    white = Producer([CopyPass("white", coverage, "white.ao", lambda c: np.ones(c.shape, np.float32))], [AmbientOcclusion("white", Definition("cosine"))])
    graph = build_graph(_scene(), {"white": white})
    assert traced_ao_definitions(graph) == {"truth.ao.cosine", "truth.ao"}  # its own definition and the classic one
    assert "white.compare" in graph.passes and "white.error" in graph.requested


def test_a_light_called_ao_keeps_its_own_truth_beside_the_ao_truth():
    from hybrid.pipeline.analysis import select_techniques

    data = {"camera": {"eye": [0, 2, 5], "target": [0, 0, 0], "resolution": [16, 12]}, "mesh": [{"shape": "box"}],
            "light": [{"name": "ao", "type": "directional", "direction": [0, -1, 0]}], "effects": ["hard_shadows", "ambient_occlusion"], "ao_radius": 1.0}  # fmt: skip
    from hybrid.scene.scene_file import scene_from_dict

    scene = replace(scene_from_dict(data, source="test"), techniques=("ssao", "shadow_map"))
    graph = build_graph(scene, select_techniques(scene))
    assert "truth:ao" in graph.passes and "truth:ao.visibility" in graph.requested
    assert traced_ao_definitions(graph) >= {"truth.ao"}
