"""A renderer outside hybrid as a producer: its buffers enter the pass graph and declare their result kinds.

The comparison cannot tell them from a built-in technique's: the same error
classes for a visibility, the same AO errors, intervals and halo split for
an AO buffer (:mod:`hybrid.compare`).
"""

from dataclasses import asdict

import numpy as np

from .. import names
from ..pipeline.graph import Accounting, Pass
from ..results import AmbientOcclusion, HardShadow


class BufferPass(Pass):
    """One user buffer, as the resource its result kind names (no cost: it was rendered elsewhere)."""

    accounting = Accounting.ANALYSIS

    def __init__(self, output, values, spec):
        self.name, self.outputs, self.values = f"{output}.load", (output,), values
        self.description = f"the buffer {spec}"

    def execute(self, frame, inputs):
        return {self.outputs[0]: self.values.astype(np.float32)}


class ExternalProducer:
    """Buffers of one external renderer called ``name``: visibility per light and/or AO under a definition.

    ``visibility``: {light name: (spec, (H, W) values)}; ``ao``: (spec,
    values, :class:`~hybrid.results.Definition`) or None.
    """

    effect = "external"

    def __init__(self, name, visibility=None, ao=None):
        self.name, self.visibility, self.ao = name, dict(visibility or {}), ao

    def options_dict(self):
        options = {"visibility": {light: spec for light, (spec, _) in self.visibility.items()}}
        if self.ao is not None:
            options.update(ao=self.ao[0], ao_definition=asdict(self.ao[2]))
        return options

    def passes(self, scene, settings):
        passes = [BufferPass(names.resource(self.name, "visibility", light), values, spec) for light, (spec, values) in self.visibility.items()]
        if self.ao is not None:
            passes.append(BufferPass(names.resource(self.name, "ao"), self.ao[1], self.ao[0]))
        return passes

    def results(self, scene):
        results = [HardShadow(self.name, light) for light in self.visibility]
        if self.ao is not None:
            results.append(AmbientOcclusion(self.name, self.ao[2]))
        return results

    def outputs(self, scene):
        return ()
