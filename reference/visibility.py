"""Hard-shadow ground truth: binary visibility of a light from surface points.

For a surface point ``p`` with geometric normal ``n`` and a light, the truth
is one Embree occlusion query (see ``docs/design.md``, "Truth conventions", *Hard-shadow truth*):

- directional light: the ray from ``p`` toward the light, unbounded;
- point (or spot) light: the segment from ``p`` to the light position,
  stopping just short of the light, so geometry *beyond* the light casts no
  shadow.

The ray starts at the Waechter & Binder offset origin of ``p``
(:func:`reference.ray_offset.offset_ray_origin`), moved to the side of the
surface the ray leaves toward, so the point's own triangle never shadows it
at any world scale.

Visibility is purely geometric: there is no ``dot(n, l)`` term. A point
whose normal faces away from the light is shadowed only if geometry blocks
the path -- on a closed mesh its own body does; on a lone open polygon
nothing does. Shading (``max(dot(n, l), 0)``) is the caller's business.

Both queries build their rays chunk by chunk on the scene's worker threads
(:meth:`TraceScene.occluded_chunked`, :meth:`TraceScene.map_chunks`): each
chunk is offset and then traced, so the offset, a compiled loop that
releases the GIL, runs in parallel with Embree. The visibilities equal those
of offsetting every point first and tracing all rays in one call, bit for
bit. The directional query's chunks skip the second validation pass (the
offset checks every origin it writes, and the shared direction and unbounded
``tfar`` are valid by construction) and write their visibilities straight
into the result, on the workers; with :mod:`reference.embree_calls` each
chunk is one compiled call that offsets its origins block by block and
traces them in packets (:meth:`TraceScene.escaped_offset`).
"""

from __future__ import annotations

import numpy as np

from .embree_scene import TraceScene
from .ray_offset import broadcast_rows, offset_ray_origin, vector_lengths

__all__ = ["directional_visibility", "point_visibility", "shadow_legs", "SEGMENT_SHORTEN"]

#: Relative shortening of a segment to a point light, so the light's own
#: position (e.g. a light placed on a surface) is not counted as a blocker.
SEGMENT_SHORTEN = 1e-6


def _light_vector(name: str, value) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a finite 3-vector, got {value!r}")
    return v


def _unit_to_light(to_light) -> np.ndarray:
    """The direction toward a directional light as a float32 unit vector (normalised in float64)."""
    l = _light_vector("to_light", to_light)
    norm = np.linalg.norm(l)
    if norm == 0.0:
        raise ValueError("to_light must be a non-zero vector")
    return (l / norm).astype(np.float32)


def shadow_legs(scene: TraceScene, to_light=None, light_position=None):
    """``step(points, normals) -> (origins, unit directions, reach)``: the shadow ray toward a light from each surface point.

    Give exactly one of ``to_light`` (a directional light: unbounded rays)
    or ``light_position`` (a point or spot light: segments that stop just
    short of it). The rays are those of :func:`directional_visibility` and
    :func:`point_visibility`; a caller that walks past hits (the
    transmittance truth) or finds the first one (the first occluder) calls
    ``step`` again from each hit.
    """
    if (to_light is None) == (light_position is None):
        raise ValueError("give exactly one of to_light (directional) or light_position (point, spot)")
    if light_position is not None:
        light = _light_vector("light_position", light_position)
        return lambda p, n: _segments_to_light(p, n, light, scene.offset_scale)
    l = _unit_to_light(to_light)

    def step(p, n):
        origins = offset_ray_origin(p, n, l, scale=scene.offset_scale)
        return origins, np.broadcast_to(l, origins.shape), np.inf

    return step


def _points(points) -> np.ndarray:
    p = np.asarray(points)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    return p


def directional_visibility(scene: TraceScene, points, normals, to_light) -> np.ndarray:
    """Visibility of a directional light (1 = lit, 0 = shadowed) at surface points.

    For each point, one occlusion ray leaves the offset origin
    ``offset_ray_origin(p, n, l)`` along the unit vector ``l = to_light /
    |to_light|`` with ``tfar = inf``; the point is lit iff nothing is hit.

    Parameters
    ----------
    scene : TraceScene
    points : (N, 3) float32 or float64
        Surface points (as the G-buffer holds them).
    normals : (N, 3) float
        Geometric normals at the points (any orientation, non-zero).
    to_light : (3,) float
        Direction *toward* the light (the negated light direction), non-zero.

    Returns
    -------
    (N,) float32 in {0, 1}
    """
    p = _points(points)
    l = _unit_to_light(to_light)
    n = broadcast_rows("normals", normals, len(p))

    lit = np.empty(len(p), np.float32)

    def trace(s: slice) -> None:  # the offset checks what it writes; l and tfar are valid by construction
        scene.escaped_offset(p[s], n[s], l, lit[s])  # offset, traced, 1.0 lit, 0.0 shadowed, on the worker: nothing to gather or convert after

    scene.map_chunks(trace, len(p))
    return lit


def point_visibility(scene: TraceScene, points, normals, light_position) -> np.ndarray:
    """Visibility of a point light (1 = lit, 0 = shadowed) at surface points.

    For each point, ``o = offset_ray_origin(p, n, light - p)``; one occlusion
    ray runs from ``o`` along the unit vector toward the light with ``tfar =
    |light - o| * (1 - 1e-6)`` (distances in float64), so only geometry
    strictly between the point and the light shadows it.

    Parameters
    ----------
    scene : TraceScene
    points : (N, 3) float32 or float64
        Surface points (as the G-buffer holds them).
    normals : (N, 3) float
        Geometric normals at the points (any orientation, non-zero).
    light_position : (3,) float
        World position of the light.

    Returns
    -------
    (N,) float32 in {0, 1}

    Raises
    ------
    ValueError
        On malformed input, or if a point coincides with the light.
    """
    p = _points(points)
    light = _light_vector("light_position", light_position)
    n = broadcast_rows("normals", normals, len(p))

    def rays(s: slice):
        return _segments_to_light(p[s], n[s], light, scene.offset_scale)

    blocked = scene.occluded_chunked(len(p), rays)
    return (~blocked).astype(np.float32)


def _segments_to_light(points: np.ndarray, normals: np.ndarray, light: np.ndarray, scale: float):
    """Origins, unit directions and ``tfar`` of the shadow segments from ``points`` to ``light``."""
    _require_apart(light - points.astype(np.float32).astype(np.float64))
    origins = offset_ray_origin(points, normals, light - points.astype(np.float64), scale=scale)
    to_light = light - origins.astype(np.float64)
    distance = _require_apart(to_light)
    directions = (to_light / distance[:, None]).astype(np.float32)
    return origins, directions, distance * (1.0 - SEGMENT_SHORTEN)


def _require_apart(to_light: np.ndarray) -> np.ndarray:
    """Lengths of the vectors to a point light; a zero one has no direction."""
    distance = vector_lengths(*to_light.T)
    if np.any(distance == 0.0):
        raise ValueError("a query point coincides with the point light; move the light off the surface")
    return distance
