"""The receivers of a light: the pixels whose surface it can reach, the domain of every shadow comparison."""

import numpy as np

from ..core import names
from ..core.graph import Accounting, Pass


def receivers(light, positions, coverage, normals):
    """Pixels whose surface the light can reach: inside its cone and facing it, (H, W) bool.

    A surface facing away from the light is in its own (attached) shadow and
    its shading term N.L is zero whatever a technique's visibility says, so
    such pixels are no receivers of that light: they are left out of the
    comparison and of the error fractions.
    """
    mask = coverage.copy()
    points = positions[coverage].astype(np.float64)
    facing = np.einsum("ij,ij->i", normals[coverage], light.to_light(points)) > 0.0
    mask[coverage] = light.illuminates(points) & facing
    return mask


class ReceiversPass(Pass):
    """The receivers of one light (:func:`receivers`), computed once for every pass that compares."""

    accounting = Accounting.SCENE

    def __init__(self, light):
        self.light = light
        self.name = names.receivers(light.name)
        self.description = f"the pixels '{light.name}' can light: in its reach and facing it"
        self.inputs = (names.POSITION, names.COVERAGE, names.NORMAL)
        self.outputs = (self.name,)

    def execute(self, frame, inputs):
        mask = receivers(self.light, inputs[names.POSITION], inputs[names.COVERAGE], inputs[names.NORMAL])
        return {self.outputs[0]: mask}
