"""The dual-paraboloid shadow map of a point light: two hemispheres, each a paraboloid's image.

After S. Brabec, T. Annen, H.-P. Seidel, "Shadow Mapping for Hemispherical
and Omnidirectional Light Sources", Computer Graphics International 2002.
Where a cube map (:mod:`.cube_map`) tiles the directions with six
perspective faces, a dual-paraboloid map takes two tiles: the front
hemisphere around the light's ``axis`` (option, a world axis; default +z)
and the back one around its opposite. A direction d from the light, s its
cosine to the hemisphere's axis, lands at (x, y) = (d_x, d_y) / (1 + s) in
the unit disk (the back: s against the opposite axis), what a ray reflected
by a paraboloid mirror would hit; the mapping is the stereographic
projection, rho = tan(theta / 2) (:func:`~hybrid.raster.light_space.paraboloid_coordinates`).

What it computes:

- *Rendering* (``shaders/light_view.glsl``, ``shaders/shadow_depth.glsl``
  with ``PARABOLOID``): every vertex is projected onto the paraboloid in
  the vertex stage, as the paper does, and the rasteriser joins vertices
  by straight edges, where a triangle's edges should be arcs. That is the
  known weakness of the method: a caster's shadow is wrong by as much as
  its triangles span from the light (a coarse box errs, a finely
  tessellated one does not; ``tests/test_dual_paraboloid.py`` measures it).
  Texels beyond the disk, and those a triangle of the other hemisphere
  covers (its chord across the disk), stay empty.
- *Depth*: the distance to the light, |p - light|, in world units (the
  cube map's faces store -z of their view; a paraboloid has no such axis
  depth), compared with the receiver's distance, so that the family's
  biases carry over. ``paraboloid_depth = "interpolated"`` (default) is the
  paper's: the vertices' distances, interpolated linearly over the
  paraboloid, exact at the vertices and off inside a triangle (an
  interpolation with no perspective correction: mostly too far, by a share
  that grows with the spread of its vertices' distances; 4% at the median
  of random triangles whose distances span 1 to 3, 95% of them too far;
  it vanishes as the caster is tessellated). ``"plane"`` stores where
  the ray through each texel's centre meets the plane of the triangle
  drawn there: exact on every texel a triangle covers, so only coverage
  errs; but where a triangle's chord overshoots its arc, its plane,
  extended, is exact where no surface is, and shadows the face beyond a
  box's edge: on point-room it errs more (0.73% against 0.58% at
  512x384), so it is the variant that isolates coverage, not the default.
- *Bias*: the family's, in texels of the receiver's texel size: a texel
  stores the distance at its centre's ray and a plane tilted by alpha from
  the light's ray is r tan(alpha) farther per radian, i.e. tan(alpha)
  farther per unit of world length perpendicular to the ray: the slope
  bias's rule holds exactly for distances (for a perspective map's depth
  along its axis it holds to first order), where the stored distance is
  exact (``"plane"``, and the paper's near the vertices); the paper's
  interpolation error inside large triangles is not biased away. The
  constant and the normal offset are the family's, scaled by the same
  texel size; the defaults are a point light's (:data:`.family.DEFAULT_BIAS`).
- *Lookup* (``shaders/shadow_lookup.glsl``): each receiver's hemisphere
  from the side of the front's axis it lies on (the ``split`` layer: 0
  front, 1 back), its paraboloid coordinates per pixel, its distance minus
  the bias compared with the stored one under the family's filters. Taps
  stay in their tile; those beyond the disk read "lit", as a cube map's
  beyond its face. That is the seam: receivers whose lookup texel lies
  within ``RIM_TEXELS`` of the disk's rim (the hemisphere's boundary) are
  reported apart, ``near_paraboloid_rim``, ``misclassified_near_paraboloid_rim``
  and ``misclassified_away_from_paraboloid_rim`` (:class:`ParaboloidRimPass`;
  the family's ``near_map_edge`` measures the tile's square, which the disk
  touches at four points only), with the layer ``<t>:<light>.rim_distance``.
- *Texel size, for d*: one texel spans 2/size of (x, y); the mapping is
  conformal with d(rho)/d(theta) = 1 / (1 + s), so a texel covers 2 (1 + s)
  / size radians, 4/size at the disk's centre and 2/size at the rim, and
  2 r (1 + s) / size world units at distance r, perpendicular to the ray
  (:meth:`~hybrid.raster.light_space.ParaboloidFrustum.texel_world_size`,
  the square root of the texel's area as for every map of the family). A
  cube face's texel covers 2/size radians at its centre and 0.88/size at
  its corners: at one size, the paraboloid's texels are the same as the
  cube's best at the rim and twice as wide at the axis.

Options: those of the family (:class:`.family.ShadowMapOptions`), ``axis``
and ``paraboloid_depth``.
"""

from dataclasses import dataclass

import numpy as np

from ...core import names
from ...core.names import resource
from ...core.graph import METRICS, Accounting, Pass
from ...raster.light_space import PARABOLOID_AXES, fit_dual_paraboloid
from ..technique import check_one_of, option, register
from .family import ShadowMapFamily, ShadowMapOptions

#: The PARABOLOID define of the shaders, by ``paraboloid_depth``.
PARABOLOID_DEPTHS = {"plane": 1, "interpolated": 2}
#: Receivers whose lookup texel lies within this many texels of the disk's rim are "near the rim" (as MAP_EDGE_TEXELS for a map's edge).
RIM_TEXELS = 1.0
NO_RECEIVERS = "no receivers"  # a share over no receiver, as the comparison writes it


@dataclass(frozen=True)
class DualParaboloidOptions(ShadowMapOptions):
    axis: str = option("z", "world axis (x | y | z) the front paraboloid looks along; the seam is the plane through the light across it")
    paraboloid_depth: str = option("interpolated", "interpolated (the paper's: per-vertex distances, linear over the paraboloid) | plane (where the texel's ray meets its triangle's plane: exact where covered)")

    def __post_init__(self):
        super().__post_init__()
        check_one_of("axis", self.axis, PARABOLOID_AXES)
        check_one_of("paraboloid_depth", self.paraboloid_depth, PARABOLOID_DEPTHS)


@register
class DualParaboloidTechnique(ShadowMapFamily):
    name = "dual_paraboloid"
    description = "dual-paraboloid shadow map of a point light: two hemispheres projected per vertex, the family's biases and filters"
    order = 4
    light_kinds = ("point",)
    Options = DualParaboloidOptions
    map_count = 2

    @property
    def paraboloid(self):
        return PARABOLOID_DEPTHS[self.options.paraboloid_depth]

    def fit(self, frame, light, positions, coverage, depth):
        frusta = fit_dual_paraboloid(light.position, PARABOLOID_AXES[self.options.axis], frame.scene.bounds(), self.options.size)
        return frusta, [np.inf] * len(frusta)

    def fitted_to(self, light):
        return f"two hemispheres about the light, split across the {self.options.axis} axis, each reaching the scene box's farthest corner"

    def light_passes(self, light):
        return super().light_passes(light) + [ParaboloidRimPass(self, light)]

    def light_outputs(self, light):
        return super().light_outputs(light) + (resource(self.name, "rim_distance", light.name),)


class ParaboloidRimPass(Pass):
    """The misclassified shares near the paraboloids' rim (the seam between the hemispheres) and away from it: analysis, not cost.

    Over the receivers the comparison classifies (the light's, confirmed by
    the primary ray), a receiver is wrong where its visibility and the
    truth's fall on either side of 0.5, as the error classes count it.
    Writes ``<t>:<light>.rim_distance``, each receiver's lookup texel's
    distance from the rim in texels (0 off the receivers, as the ``split``
    and ``texel`` layers; a layer holds no inf but a depth or a d).
    """

    accounting = Accounting.ANALYSIS

    def __init__(self, technique, light):
        self.technique, self.light = technique, light
        name = technique.name
        self.name = resource(name, "rim", light.name)
        self.result = names.result_key(name, light.name)
        self.description = f"the errors of {name} within {RIM_TEXELS:g} texel of its paraboloids' rim, apart"
        what = (resource(name, "visibility", light.name), resource(name, "texel", light.name), resource(name, "map", light.name))
        self.inputs = (*what, names.truth_visibility(light.name), names.receivers(light.name), names.PRIMARY_AGREEMENT)
        self.outputs = (resource(name, "rim_distance", light.name),)

    def execute(self, frame, inputs):
        visibility, texel, maps, truth, receivers, agreement = (inputs[name] for name in self.inputs)
        mask = receivers & agreement
        rim = maps.frusta[0].rim_distance(np.asarray(texel)[mask])  # both hemispheres have one size
        near = rim < RIM_TEXELS
        wrong = (np.asarray(visibility)[mask] >= 0.5) != (np.asarray(truth)[mask] >= 0.5)

        def share(where):
            return float(wrong[where].mean()) if where.any() else NO_RECEIVERS

        layer = np.zeros(mask.shape, dtype=np.float32)
        layer[mask] = rim
        metrics = {
            "near_paraboloid_rim": float(near.mean()) if near.size else 0.0,
            "misclassified_near_paraboloid_rim": share(near),
            "misclassified_away_from_paraboloid_rim": share(~near),
        }
        return {self.outputs[0]: layer, METRICS: metrics}
