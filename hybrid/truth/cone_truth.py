"""Cone truth: a voxel cone tracer's own cones, traced exactly against the mesh with Embree.

A voxel cone tracer (``voxel_ao``: C. Crassin, F. Neyret, M. Sainz, S.
Green, E. Eisemann, "Interactive indirect illumination using voxel cone
tracing", PG 2011) estimates the cosine-weighted AO within a radius by
``C`` cones about fixed axes turned per pixel. Its error against the AO
truth splits into what its voxels and march make of those cones and what
the cones themselves make of the AO. This module computes the cones
exactly, so the two parts can be measured apart:

- :func:`cone_ambient_occlusion` with the tracer's axes, half angle and
  radius: per point, ``rays`` rays per cone spread evenly over the cone's
  solid angle (a spherical Fibonacci set in the cap, turned about the axis
  by a seeded random angle per point), a ray occluded where Embree finds a
  hit within the radius; a cone's occlusion is the share of its rays
  above the surface's horizon that are blocked (the cosine AO counts the
  hemisphere only: rays below it are left out), AO = 1 - the mean over the
  cones. Against the AO truth of the same definition it is the cones'
  error (their count and aperture).
- :func:`lifted_cones` gives the cones the tracer's march actually traces:
  it lifts each sample off the surface by its footprint (2 t tan a at
  distance t), so a sample at ``p + t (d + 2 tan(a) n)``: a cone about
  ``d + 2 tan(a) n`` of half angle ``tan(a) / |d + 2 tan(a) n|`` reaching
  ``radius |d + 2 tan(a) n|`` (the extra finest cell of the lift, which
  vanishes as the cells shrink, left out). Cone truth of the lifted cones
  against cone truth of the cones is the lift's own error; the voxel result
  against the lifted cones' truth is the representation's (and the front-to-
  back accumulation's).

:func:`field_ambient_occlusion` does the same for ``df_ao``: its samples
along the normal read the exact signed distance instead of the field's
cells, so df_ao's error splits into its field's and its estimator's.

Float64 throughout on the CPU; the frames are built as shaders/voxel_ao.glsl
builds them (a helper axis, the turn about the normal), so a pixel's cones
are the tracer's.
"""

import math

import numpy as np

from reference import offset_ray_origin

#: Pixels traced per Embree call.
CHUNK = 2048


def tangent_frames(normals, turns):
    """(t, b): the tracer's tangent frames, (N, 3) float64 each: shaders/voxel_ao.glsl's helper axis, then a turn of ``turns`` (fractions of a circle) about the normal."""
    n = np.asarray(normals, np.float64)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    helper = np.where((np.abs(n[:, 1]) < 0.99)[:, None], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    t0 = np.cross(helper, n)
    t0 /= np.linalg.norm(t0, axis=1, keepdims=True)
    b0 = np.cross(n, t0)
    angle = 2.0 * math.pi * np.asarray(turns, np.float64)[:, None]
    t = np.cos(angle) * t0 + np.sin(angle) * b0
    return t, np.cross(n, t)


def cap_directions(count, cos_half):
    """(count, 3) unit directions spread evenly over the spherical cap about +z of half angle acos(``cos_half``): a spherical Fibonacci set (equal solid angle each)."""
    k = np.arange(count) + 0.5
    z = 1.0 - (1.0 - cos_half) * k / count
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def lifted_cones(axes, tan_half, radius, lift=1.0):
    """(axes (C, 3), tan of half angles (C,), reaches (C,)): the cones the march traces when it lifts each sample by ``lift`` footprints (the module docstring)."""
    axes = np.asarray(axes, np.float64)
    bent = axes + 2.0 * lift * tan_half * np.array([0.0, 0.0, 1.0])
    length = np.linalg.norm(bent, axis=1)
    return bent / length[:, None], tan_half / length, radius * length


def _basis(axis):
    """An orthonormal (u, v, axis) with axis as the third row."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(helper, axis)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(axis, u), axis])


def cone_ambient_occlusion(trace_scene, points, normals, turns, axes, tan_half, reach, *, rays=64, seed=0, apex=0.0, start=0.0):
    """(N,) float64 AO of the cones traced exactly: the module docstring's estimate.

    ``points``, ``normals`` (N, 3); ``turns`` (N,) the tracer's per-point
    turn; ``axes`` (C, 3) the cone axes in tangent space (z the normal);
    ``tan_half`` the tan of the half angle, a number or (C,); ``reach`` the
    distance a ray counts hits within, a number or (C,). ``apex``: the
    cones' apex lifted that far along the normal; ``start``: each ray counts
    hits from that far along it (within ``reach`` of the apex still), as a
    march that lifts its samples by a cell and starts a cell out.
    """
    points, normals = np.asarray(points, np.float64), np.asarray(normals, np.float64)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    axes = np.asarray(axes, np.float64)
    cones = len(axes)
    tan_half = np.broadcast_to(np.asarray(tan_half, np.float64), (cones,))
    reach = np.broadcast_to(np.asarray(reach, np.float64), (cones,))
    caps = [cap_directions(rays, 1.0 / math.sqrt(1.0 + tan * tan)) for tan in tan_half]
    bases = [_basis(a / np.linalg.norm(a)) for a in axes]
    rng = np.random.default_rng(seed)
    spins = 2.0 * math.pi * rng.random(len(points))
    t, b = tangent_frames(normals, turns)
    ao = np.empty(len(points))
    skip = np.broadcast_to(np.asarray(start, np.float64), (cones,))
    for first in range(0, len(points), CHUNK):
        s = slice(first, min(first + CHUNK, len(points)))
        m = s.stop - s.start
        c, si = np.cos(spins[s])[:, None], np.sin(spins[s])[:, None]
        hidden = np.zeros(m)
        for cone in range(cones):
            local = caps[cone]  # (R, 3) about +z; turned about the axis by the point's spin, then into the cone's basis
            x = c * local[None, :, 0] - si * local[None, :, 1]
            y = si * local[None, :, 0] + c * local[None, :, 1]
            tangent_dirs = x[..., None] * bases[cone][0] + y[..., None] * bases[cone][1] + local[None, :, 2, None] * bases[cone][2]  # (m, R, 3) tangent space
            world = tangent_dirs[..., 0:1] * t[s, None, :] + tangent_dirs[..., 1:2] * b[s, None, :] + tangent_dirs[..., 2:3] * normals[s, None, :]
            above = np.einsum("mrk,mk->mr", world, normals[s]) > 0.0
            directions = world.reshape(-1, 3)
            origins = np.repeat(points[s] + apex * normals[s], rays, axis=0) + skip[cone] * directions
            if apex == 0.0 and skip[cone] == 0.0:
                origins = offset_ray_origin(origins, np.repeat(normals[s], rays, axis=0), directions, scale=trace_scene.offset_scale)
            blocked = trace_scene.occluded(origins, directions, np.full(m * rays, max(reach[cone] - skip[cone], 0.0))).reshape(m, rays)
            count = np.maximum(above.sum(axis=1), 1)
            hidden += (blocked & above).sum(axis=1) / count
        ao[s] = 1.0 - hidden / cones
    return ao


def field_ambient_occlusion(vertices, faces, points, normals, radius, steps):
    """(N,) float64: ``df_ao``'s estimate (shaders/df_ao.glsl) with the exact signed distance in place of the field's trilinear samples.

    ``1 - mean_i clamp((d_i - s(p + n d_i)) / d_i, 0, 1)``, ``d_i = radius *
    i / steps``, ``s`` libigl's exact distance to the triangles, signed by
    the fast winding number (as hybrid/techniques/cone_tracing/scene_volume.py
    signs its field). df_ao against it is its field's error (the cells);
    it against the AO truth the estimator's own (samples along the normal).
    """
    import igl

    v, f = np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    p, n = np.asarray(points, np.float64), np.asarray(normals, np.float64)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    occlusion = np.zeros(len(p))
    for i in range(1, steps + 1):
        d = radius * i / steps
        q = p + n * d
        distance, *_ = igl.signed_distance(q, v, f, sign_type=igl.SIGNED_DISTANCE_TYPE_UNSIGNED)
        signed = np.where(igl.fast_winding_number(v, f, q) > 0.5, -distance, distance)
        occlusion += np.clip((d - signed) / d, 0.0, 1.0)
    return 1.0 - occlusion / steps
