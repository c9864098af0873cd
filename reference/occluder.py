"""The first occluder on a shadow ray: which triangle blocks a surface point's path to a light, and how far along it.

The hard-shadow truth (:mod:`reference.visibility`) asks only *whether* a
shadow ray is blocked. Where it is, the first surface it meets is the
caster of that point's shadow, and its distance is the caster's depth as
the light sees it, less the receiver's: two receivers side by side whose
shadows two casters at very different distances cast sit on a *seam*, where
a filtered shadow map mixes both casters' depths and can leak light
(W. Donnelly and A. Lauritzen, "Variance Shadow Maps", I3D 2006, section 4:
light bleeding).

The rays are those of the hard-shadow truth, from the same Waechter & Binder
offset origins (:func:`reference.ray_offset.offset_ray_origin`), traced with
Embree's closest-hit query and cut where a segment to a point light ends.
"""

from __future__ import annotations

import numpy as np

from .embree_scene import TraceScene
from .ray_offset import broadcast_rows
from .visibility import _points, shadow_legs

__all__ = ["first_occluder"]


def first_occluder(scene: TraceScene, points, normals, *, to_light=None, light_position=None) -> tuple[np.ndarray, np.ndarray]:
    """The first surface each point's shadow ray meets: its distance from the ray's origin and its triangle.

    Give exactly one of ``to_light`` (a directional light: the direction
    toward it; unbounded rays) or ``light_position`` (a point or spot light:
    the segment stops just short of it, so a surface beyond the light is no
    occluder).

    Parameters
    ----------
    scene : TraceScene
    points : (N, 3) float
        Surface points (as the G-buffer holds them).
    normals : (N, 3) float
        Geometric normals at the points (any orientation, non-zero).

    Returns
    -------
    distance : (N,) float64
        ``inf`` where nothing blocks the ray. Finite where the hard-shadow
        truth calls the point shadowed, but for a ray that grazes an edge,
        which the closest-hit and the occlusion queries may decide apart.
    triangle : (N,) int64
        The index of the blocking face in the scene's faces, -1 where none.
    """
    p = _points(points)
    n = broadcast_rows("normals", normals, len(p))
    origins, directions, reach = shadow_legs(scene, to_light, light_position)(p, n)
    t, prim, _ = scene.first_hit(origins, directions)
    blocked = (prim >= 0) & (t <= reach)
    return np.where(blocked, t, np.inf), np.where(blocked, prim, -1)
