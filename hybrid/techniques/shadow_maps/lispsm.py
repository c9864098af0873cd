"""Light-space perspective shadow maps (Wimmer et al. 2004) for a directional light.

One map, warped by :func:`hybrid.techniques.shadow_maps.perspective_warp.fit_lispsm`
so that its texels concentrate near the eye. Because the texel size varies over
the map, d is computed with each pixel's *local* texel size from the warp's
Jacobian (docs/design.md, "The sampling-error metric d"); the first contract's
formula with a single texel size applies to uniform maps only,
and the measured d (``d_measured``) is the check that the local size is right.
Options: the family's (:class:`.family.ShadowMapOptions`).
"""

import numpy as np

from .perspective_warp import fit_lispsm
from .family import ShadowMapFamily
from ..technique import register


@register
class LiSPSMTechnique(ShadowMapFamily):
    name = "lispsm"
    description = "light-space perspective shadow map: one map warped along the view direction"
    order = 2
    light_kinds = ("directional",)

    def fit(self, frame, light, positions, coverage, depth):
        scene = frame.scene
        frustum = fit_lispsm(light.direction, scene.camera, positions[coverage].astype(np.float64), scene.bounds(), self.options.size)
        return [frustum], [np.inf]

    def fitted_to(self, light):
        return "a perspective warp of the light's view fitted each run to the camera and the receivers it sees (Wimmer et al. 2004)"
