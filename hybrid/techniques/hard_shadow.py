"""Base of the techniques that write a binary visibility per light (result kind :class:`hybrid.core.results.HardShadow`)."""

from ..core.results import HARD_SHADOWS, HardShadow
from .technique import Technique


class HardShadowTechnique(Technique):
    """A technique that writes ``<technique>:<light>.visibility`` for every light it supports.

    Subclasses implement :meth:`light_passes` (their own work for one light)
    and may list extra layers of their own in :meth:`light_outputs`;
    ``texels = True`` says they also write what the sampling-error metric d
    needs (see :mod:`hybrid.core.results`).
    """

    effect = HARD_SHADOWS
    texels = False

    def light_passes(self, light):
        raise NotImplementedError

    def light_outputs(self, light):
        return ()

    def lights(self, scene):
        return [light for light in scene.lights if self.supports(light)]

    def passes(self, scene, settings):
        return [pass_ for light in self.lights(scene) for pass_ in self.light_passes(light)]

    def results(self, scene):
        return [HardShadow(self.name, light.name, texels=self.texels) for light in self.lights(scene)]

    def outputs(self, scene):
        return [name for light in self.lights(scene) for name in self.light_outputs(light)]
