"""A renderer outside hybrid as a producer: its buffers enter the pass graph and declare their result kinds.

The comparison cannot tell them from a built-in technique's: the same error
classes for a visibility, the same AO errors, intervals and halo split for
an AO buffer (:mod:`hybrid.compare`).
"""

from dataclasses import asdict, dataclass

import numpy as np

from ..core import names
from ..core.graph import Accounting, Pass
from ..core.results import AmbientOcclusion, HardShadow


class BufferPass(Pass):
    """One user buffer, as the resource its result kind names (no cost: it was rendered elsewhere)."""

    accounting = Accounting.ANALYSIS

    def __init__(self, output, values, spec):
        self.name, self.outputs, self.values = f"{output}.load", (output,), values
        self.description = f"the buffer {spec}"

    def execute(self, frame, inputs):
        return {self.outputs[0]: self.values.astype(np.float32)}


@dataclass(frozen=True)
class ExternalMap:
    """A user's shadow map as the comparison's d needs it: its frusta (one, :class:`~hybrid.raster.light_space.LightFrustum`)."""

    frusta: tuple


class MapPass(Pass):
    """The user's shadow-map frustum, as the resource d reads."""

    accounting = Accounting.ANALYSIS

    def __init__(self, output, maps):
        self.name, self.outputs, self.maps = f"{output}.load", (output,), maps
        self.description = "the shadow map's frustum the user gave"

    def execute(self, frame, inputs):
        return {self.outputs[0]: self.maps}


class ExternalProducer:
    """Buffers of one external renderer called ``name``: visibility per light and/or AO under a definition.

    ``visibility``: {light name: (spec, (H, W) values)}; ``ao``: (spec,
    values, :class:`~hybrid.core.results.Definition`) or None; ``texels``:
    {light name: (spec, (H, W, 2) texel coordinates, frustum)} where the
    user also gives the shadow map's texel coordinates and frustum, for the
    sampling-error metric d.
    """

    effect = "external"

    def __init__(self, name, visibility=None, ao=None, texels=None):
        self.name, self.visibility, self.ao, self.texels = name, dict(visibility or {}), ao, dict(texels or {})

    def options_dict(self):
        options = {"visibility": {light: spec for light, (spec, _) in self.visibility.items()}}
        if self.texels:
            options["texels"] = {light: spec for light, (spec, _, _) in self.texels.items()}
        if self.ao is not None:
            options.update(ao=self.ao[0], ao_definition=asdict(self.ao[2]))
        return options

    def passes(self, scene, settings):
        passes = [BufferPass(names.resource(self.name, "visibility", light), values, spec) for light, (spec, values) in self.visibility.items()]
        for light, (spec, texels, frustum) in self.texels.items():
            passes.append(BufferPass(names.resource(self.name, "texel", light), texels, spec))
            passes.append(BufferPass(names.resource(self.name, "split", light), np.zeros(texels.shape[:2]), "one map"))
            passes.append(MapPass(names.resource(self.name, "map", light), ExternalMap((frustum,))))
        if self.ao is not None:
            passes.append(BufferPass(names.resource(self.name, "ao"), self.ao[1], self.ao[0]))
        return passes

    def results(self, scene):
        results = [HardShadow(self.name, light, texels=light in self.texels) for light in self.visibility]
        if self.ao is not None:
            results.append(AmbientOcclusion(self.name, self.ao[2]))
        return results

    def outputs(self, scene):
        return ()
