"""The cube shadow map of a point light: six 90-degree perspective faces around it.

A point light shines every way, which no single frustum holds; the cube
map's faces (+x, -x, +y, -y, +z, -z: :data:`hybrid.raster.light_space.CUBE_FACES`)
tile all directions, and the lookup takes a receiver's face from the largest
component of its direction from the light (as a GPU's cube-map sampler
does: Greene, "Environment mapping and other applications of world
projections", IEEE CG&A 6(11), 1986). Each face is a tile of the family's
atlas with its own frustum, so biases, filters and the sampling-error
metric d are the family's, with the face's own texel.

Filters do not cross faces: a tap beyond its face's edge reads "nothing
there" (lit). That is the cube map's seam, and the comparison reports the
errors within one texel of a map's edge apart (``misclassified_near_map_edge``).
Options: those of the family, :class:`.family.ShadowMapOptions`.
"""

import numpy as np

from ...raster.light_space import CUBE_FACES, fit_cube
from ..technique import register
from .family import ShadowMapFamily


@register
class CubeMapTechnique(ShadowMapFamily):
    name = "cube_map"
    description = "cube shadow map of a point light: six 90-degree faces, the family's biases and filters"
    order = 3
    light_kinds = ("point",)
    map_count = len(CUBE_FACES)
    cube = True

    def fit(self, frame, light, positions, coverage, depth):
        return fit_cube(light.position, frame.scene.bounds(), self.options.size), [np.inf] * len(CUBE_FACES)

    def fitted_to(self, light):
        return "six 90-degree faces about the light, each reaching the scene box's farthest corner"
