"""Primary visibility truth: what a camera ray sees first.

The raster side validates its G-buffer (float32 world position and normal
per pixel) against these hits, traced through the same pixel centres (see
``docs/design.md``, "Truth conventions", *Primary visibility*). Building the
camera rays is the caller's job; this module only traces them.
"""

from __future__ import annotations

import numpy as np

from .embree_scene import TraceScene, embree_rays

__all__ = ["primary_hits"]


def primary_hits(scene: TraceScene, origins, directions) -> dict[str, np.ndarray]:
    """Closest hit of each ray ``o + t d`` (``d`` normalised), with its surface point.

    Parameters
    ----------
    scene : TraceScene
    origins : (N, 3) float
        Ray origins (e.g. the camera position, repeated).
    directions : (N, 3) or (3,) float
        Ray directions, any non-zero length.

    Returns
    -------
    dict with
        ``hit`` : (N,) bool, True where the ray hits a triangle;
        ``t`` : (N,) float64 distance to the hit, ``inf`` on a miss;
        ``prim_id`` : (N,) int64 face index, -1 on a miss;
        ``position`` : (N, 3) float64 ``o + t d`` evaluated in float64 from
        the float32 origin and unit direction Embree traced, NaN on a miss;
        ``normal`` : (N, 3) float64 unit geometric normal of the hit face,
        oriented by its winding (not flipped toward the camera), NaN on a miss.
    """
    t, prim_id, normal = scene.first_hit(origins, directions)
    hit = prim_id >= 0
    # The very rays Embree traced, so the position lies on the traced ray.
    o, d = (a.astype(np.float64) for a in embree_rays(origins, directions, normalise=True))
    position = o + np.where(hit, t, 0.0)[:, None] * d
    position[~hit] = np.nan
    normal = normal.copy()
    normal[~hit] = np.nan
    return {"hit": hit, "t": t, "prim_id": prim_id, "position": position, "normal": normal}
