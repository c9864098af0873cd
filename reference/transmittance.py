"""Translucent-shadow truth: the fraction of a point-like light that reaches surface points through translucent casters.

Each triangle has an opacity ``alpha`` in [0, 1]: the fraction of light it
stops where a shadow ray crosses it. The transmittance of the path from a
point to the light is the product of ``1 - alpha`` over every surface the
path crosses (Lokovic & Veach's visibility function at the receiver's depth:
T. Lokovic and E. Veach, "Deep Shadow Maps", SIGGRAPH 2000), so an opaque
surface anywhere on it gives 0 and a path that crosses nothing gives 1.

Embree returns one hit per query, so the path is walked: trace the closest
hit, multiply by its triangle's ``1 - alpha``, restart just past it (the
Waechter & Binder offset of the hit point, on the side the ray leaves
toward: :func:`reference.ray_offset.offset_ray_origin`), until the ray
escapes, reaches the light, or meets an opaque surface. Rays start as the
hard-shadow truth's do (:mod:`reference.visibility`), so where every
triangle is opaque the transmittance is that truth's visibility.
"""

from __future__ import annotations

import numpy as np

from .embree_scene import TraceScene
from .ray_offset import broadcast_rows
from .visibility import _points, shadow_legs

__all__ = ["transmittance", "MAX_CROSSINGS"]

#: Surfaces one shadow ray may cross before the walk is called runaway (an error, never a silent cut).
MAX_CROSSINGS = 1024


def transmittance(scene: TraceScene, points, normals, opacity, *, to_light=None, light_position=None, max_crossings: int = MAX_CROSSINGS) -> np.ndarray:
    """Transmittance in [0, 1] of the path from each surface point to a light.

    Give exactly one of ``to_light`` (a directional light: the direction
    toward it; unbounded rays) or ``light_position`` (a point or spot light:
    segments that stop just short of it, as in
    :func:`reference.point_visibility`).

    Parameters
    ----------
    scene : TraceScene
    points : (N, 3) float
        Surface points (as the G-buffer holds them).
    normals : (N, 3) float
        Geometric normals at the points (any orientation, non-zero).
    opacity : (F,) float
        Each triangle's opacity in [0, 1], indexed as the scene's faces.
    max_crossings : int
        Surfaces a ray may cross; a ray still going after them raises.

    Returns
    -------
    (N,) float64
    """
    p = _points(points)
    n = broadcast_rows("normals", normals, len(p))
    alpha = _opacity(opacity, scene.n_triangles)
    step = shadow_legs(scene, to_light, light_position)
    origins, directions, reach = step(p, n)
    kept = np.ones(len(p))
    live = np.arange(len(p))
    for _ in range(max_crossings + 1):  # the last trace only confirms that the ray goes no further
        if not live.size:
            return kept
        t, prim, hit_normal = scene.first_hit(origins, directions)
        crossed = (prim >= 0) & (t <= reach)
        kept[live[crossed]] *= 1.0 - alpha[prim[crossed]]
        going = crossed & (kept[live] > 0.0)
        live, t, hit_normal = live[going], t[going], hit_normal[going]
        origins, directions = origins[going], directions[going]
        hits = origins.astype(np.float64) + t[:, None] * directions.astype(np.float64)
        origins, directions, reach = step(hits, hit_normal)
    if not live.size:
        return kept
    raise ValueError(f"{live.size} shadow rays crossed more than {max_crossings} surfaces; raise max_crossings if the scene is that deep")


def _opacity(opacity, count: int) -> np.ndarray:
    alpha = np.asarray(opacity, dtype=np.float64)
    if alpha.shape != (count,):
        raise ValueError(f"opacity must have one value per triangle, shape ({count},), got {alpha.shape}")
    if not np.all((alpha >= 0.0) & (alpha <= 1.0)):
        raise ValueError("opacity must lie in [0, 1] (NaN is not an opacity)")
    return alpha
