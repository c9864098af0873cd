"""Distance-field error classes: why a hard shadow marched through a signed distance field is wrong where it is.

A producer that declares a field (:class:`hybrid.core.results.HardShadow`
with ``field_cell`` c > 0) sphere-traces each receiver's shadow ray through
a signed distance field sampled at the centres of cells of width c
(J. C. Hart, "Sphere tracing: a geometric method for the antialiased ray
tracing of implicit surfaces", The Visual Computer 12(10), 1996), and
shadows it where the cone estimate of distance-field shadows,
min h / (t tan theta) over the march (I. Quilez, "penumbra shadows in
raymarched SDFs", 2010; D. Wright, "Dynamic occlusion with signed distance
fields", SIGGRAPH 2015, *Advances in Real-Time Rendering*), falls below 0:
a receiver is lit where the field's clearance h it sampled never went
negative. Of the receivers it misclassifies (its visibility and the truth's on
either side of 0.5), four causes of a field are told apart from what the
march recorded (the ``march_*`` layers) and the scene's meshes, each
receiver taking the first that holds:

1. *step limit*: false light whose march ran out of its steps short of the
   truth's first occluder (how far it got along the ray, ``march_reach``,
   less than the occluder's distance): it never reached the caster;
2. *field sign*: where the field's sign, the winding number's side
   (inside above 1/2), contradicts the surfaces the march's own ray (from
   ``march_origin``, Embree) crosses: false light whose ray, within how
   far it went, crossed a mesh whose inside, midway through the crossing,
   the winding number puts outside (a mesh turned inside out, or one not
   watertight), or false shadow whose ray meets no surface on its way to
   the light, from an origin the winding number puts outside, yet went
   darkest at a sample it puts inside (an inside no surface bounds);
3. *caster thinner than a cell*: false light whose truth occluder is
   thinner than a cell where the shadow ray crosses it (the lesser of its
   thickness across the face the ray enters and the face it leaves, each
   along the face's inward normal: :mod:`hybrid.truth.thickness`), so that
   a field sampled every cell need hold no negative value inside it;
4. *start offset*: where the march's own ray, from its origin off the
   surface (1.5 cells along the normal, half a cell along the light, to
   leave the surface the field blurs), is right: false light whose own ray
   meets no surface on its way to the light, false shadow whose own ray
   meets one (the truth from the march's origin agrees with the march).

All four are subsets of the misclassified receivers, exclusive by that
order; the error classes (:mod:`hybrid.compare.error_classes`) give them
codes of their own, ahead of the hard-shadow classes, and the rest keep
those (the field's rounding of a caster's edges is edge aliasing). The
start offset moves a shadow as a shadow map's normal offset does, which the
bias displacement would otherwise fit (:mod:`hybrid.compare.bias_displacement`). Checked on synthetic scenes
(tests/test_field_errors.py): a fin narrower than a cell, a slab out of a
two-step march's reach, a box open below (its errors are the closed box's,
so none is the sign's) and a box turned inside out (the field's inside is
its outside). Measured at 256x192: pillars' 1.78% misclassified at its
default grid (120 cells, cell 0.2) is 1.44% start offset, 0.31% edge
aliasing and 0.03% bias (at 96 cells, the former default: 1.96%, of it
1.81% start offset); thin-walls' 19.2% is 19.17% caster thinner than a
cell (its roof and walls 0.0125 thick, the cell 0.057 at the budget's
209 cells).
"""

import numpy as np

from ..core import names
from ..core.graph import METRICS, Pass
from ..core.results import HardShadow

NONE, STEP_LIMIT, FIELD_SIGN, THIN_CASTER, START_OFFSET = range(5)
#: What ``march_end`` holds: the march reached the light (or the scene's end), entered a surface, or ran out of steps.
REACHED, ENTERED, OUT_OF_STEPS = 0, 1, 2


def causes(raster, truth, receivers, *, cell, march_end, march_reach, occluder_distance, thickness, sign_wrong, own_blocked):
    """(H, W) int8: each receiver's field cause (:data:`STEP_LIMIT`, :data:`FIELD_SIGN`, :data:`THIN_CASTER`, :data:`START_OFFSET`; :data:`NONE` where none holds or it is right).

    ``march_end`` and ``march_reach`` are the march's layers;
    ``occluder_distance`` and ``thickness`` the truth's first occluder of
    each shadowed receiver and its local thickness (``inf`` where none);
    ``sign_wrong`` (H, W) bool where the winding number contradicts the
    surfaces the march's own ray crosses and ``own_blocked`` where that ray
    meets a surface on its way to the light (:func:`own_rays`). The module
    docstring gives the rule.
    """
    lit_r, lit_t = np.asarray(raster) >= 0.5, np.asarray(truth) >= 0.5
    false_light, false_shadow = receivers & lit_r & ~lit_t, receivers & ~lit_r & lit_t
    short = (np.asarray(march_end) == OUT_OF_STEPS) & (np.asarray(march_reach) < occluder_distance)
    out = np.full(np.shape(truth), NONE, dtype=np.int8)
    out[(false_light & ~own_blocked) | (false_shadow & own_blocked)] = START_OFFSET
    out[false_light & (np.asarray(thickness) < cell)] = THIN_CASTER
    out[(false_light | false_shadow) & sign_wrong] = FIELD_SIGN
    out[false_light & short] = STEP_LIMIT
    return out


def own_rays(trace_scene, scene, light, origins, travel, samples, lit):
    """(sign_wrong, blocked), each (N,) bool, of marches from ``origins`` toward ``light`` that went ``travel`` along their ray and went darkest at ``samples``: where the winding number contradicts the surfaces the ray crosses, and where it meets one on its way to the light.

    ``lit`` (N,) says which marches lit their receiver (false light: the
    crossing's midpoint is asked; false shadow: the ray, the origin and the sample).
    The module docstring's rule, with the field's own sign (:func:`inside`).
    """
    from ..truth.thickness import crossing

    origins, samples = np.asarray(origins, np.float64), np.asarray(samples, np.float64)
    if light.kind == "directional":
        directions = np.broadcast_to(-np.asarray(light.direction, np.float64) / np.linalg.norm(light.direction), origins.shape)
        to_light = np.full(len(origins), np.inf)
    else:
        toward = np.asarray(light.position, np.float64) - origins
        to_light = np.linalg.norm(toward, axis=1)
        directions = toward / np.maximum(to_light[:, None], np.finfo(np.float64).tiny)
    distance, _, _, chord = crossing(trace_scene, origins, directions, to_light)
    crossed = lit & (distance <= travel) & np.isfinite(chord)
    midway = origins + np.where(crossed, distance + 0.5 * chord, 0.0)[:, None] * directions
    no_inside = crossed & ~inside(scene, np.where(crossed[:, None], midway, origins))
    clear = ~lit & ~np.isfinite(distance)  # the march's own ray is unblocked all the way to the light
    phantom = clear & inside(scene, np.where(clear[:, None], samples, origins)) & ~inside(scene, origins)
    return no_inside | phantom, np.isfinite(distance)


def inside(scene, points):
    """(N,) bool: inside by the field's sign rule, the fast winding number above 1/2 (:func:`hybrid.techniques.cone_tracing.scene_volume.signed_distance_grid`)."""
    import igl

    vertices, faces = scene.triangles()
    if len(points) == 0:
        return np.zeros(0, bool)
    return igl.fast_winding_number(np.asarray(vertices, np.float64), np.asarray(faces, np.int64), np.asarray(points, np.float64)) > 0.5


class FieldErrorPass(Pass):
    """The field cause of each misclassified receiver of a :class:`~hybrid.core.results.HardShadow` with a field (``field_cell > 0``).

    Writes ``<p>:<light>.field_cause`` (the module's codes), which the
    error classes turn into classes, and two measures of the march:
    ``march_step_limited``, the share of receivers whose march ran out of
    steps (wrong or not), and ``thin_caster_shadowed``, the share the truth
    shadows by a caster thinner than a cell (the shadow at risk).
    """

    def __init__(self, result):
        if not result.field_cell > 0:
            raise ValueError(f"{result.key}: a field cause needs a march through a field (field_cell > 0)")
        self.cell, self.light = result.field_cell, result.light
        self.name = result.resource("field_cause")
        self.result = result.key
        self.description = f"the distance-field cause of each misclassified receiver: step limit, sign, caster thinner than a cell ({self.cell:.3g}), start offset"
        light = result.light
        self.inputs = (
            result.visibility, names.truth_visibility(light), names.receivers(light), names.PRIMARY_AGREEMENT,
            *(result.resource(what) for what in ("march_end", "march_reach", "march_point", "march_origin", "march_travel")),
            names.truth_occluder_distance(light), names.truth_occluder_thickness(light),
        )  # fmt: skip
        self.outputs = (self.name,)

    def options(self):
        return {"field_cell": self.cell}

    def execute(self, frame, inputs):
        raster, truth, receivers, agree, end, reach, point, origin, travel, occluder_distance, thickness = (inputs[name] for name in self.inputs)
        mask = receivers & agree
        wrong = mask & ((np.asarray(raster) >= 0.5) != (np.asarray(truth) >= 0.5))
        sign_wrong, own_blocked = np.zeros(mask.shape, bool), np.zeros(mask.shape, bool)
        if wrong.any():  # the march's own rays: the truth from its origin, and the field's sign rule along them
            light = frame.scene.light(self.light)
            sign_wrong[wrong], own_blocked[wrong] = own_rays(
                frame.trace_scene, frame.scene, light, np.asarray(origin)[wrong], np.asarray(travel)[wrong], np.asarray(point)[wrong], np.asarray(raster)[wrong] >= 0.5
            )  # fmt: skip
        field = causes(
            raster, truth, mask, cell=self.cell, march_end=end, march_reach=reach, occluder_distance=occluder_distance,
            thickness=thickness, sign_wrong=sign_wrong, own_blocked=own_blocked,
        )  # fmt: skip
        count = int(mask.sum())
        metrics = {
            "march_step_limited": float((mask & (np.asarray(end) == OUT_OF_STEPS)).sum()) / count if count else "no receivers",
            "thin_caster_shadowed": float((mask & (np.asarray(thickness) < self.cell)).sum()) / count if count else "no receivers",
        }
        return {self.outputs[0]: field, METRICS: metrics}


def march_layers(result):
    """The march layers of a result with a field that a report shows (:data:`hybrid.core.results.HardShadow.MARCH` but its points and travel)."""
    return tuple(result.resource(what) for what in HardShadow.MARCH if what not in ("march_point", "march_origin", "march_travel"))
