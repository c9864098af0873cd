"""Ray-traced soft shadows: the visible fraction of an area light and the shadowed irradiance, with error bars.

From a surface point p with normal n, an area light (a rectangle or disk of
area A emitting on the side of its normal n_l, or a sphere) of radiance L is

- visible in the fraction ``V(p)`` of its area (rectangle, disk) or of the
  solid angle it subtends (sphere) that an unoccluded segment reaches;
- the source of the shadowed irradiance, the seed's shade loop over the light::

      E(p) = integral over the light of  v(p, y) L cos(theta_p) cos(theta_y) / |y - p|^2 dA(y)

  (rectangle, disk: sampling y uniformly by area), or
  ``L * Omega * mean(v cos(theta_p))`` with solid-angle sampling (sphere).

Samples: ``REPLICATES`` independently shifted copies of one scrambled
Sobol' (the default), rank-1 lattice (``lattice``: the AO truth's default and
the truth passes') or stratified set in [0, 1)^2 per point (:mod:`reference.replicates`),
mapped to the light (a rectangle directly, a disk by the concentric map of
Shirley & Chiu 1997, a sphere's cone uniformly in solid angle); the standard
errors are the replicates' spread, and the adaptive mode takes its counts from
a discarded pilot, as the AO truth does; the pilot's visible fraction
(``selection``) picks the comparisons' umbra, penumbra and lit regions, and,
drawn from one stream whatever the seed, picks the same ones for every seed
(:func:`reference.replicates.pilot_stream`). Shadow rays start at Waechter &
Binder's offset origin and stop just short of the light (which is no
occluder itself). Everything is seeded.

References: P. Shirley, K. Chiu, "A low distortion map between disk and
square", JGT 2(3), 1997. J. Arvo, "Analytic methods for simulated light
transport" (polygon irradiance), PhD thesis, Yale 1995.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .embree_scene import TraceScene
from .ray_offset import offset_ray_origin
from .replicates import PILOT_SAMPLES, REPLICATES, check_choice, check_count, estimate_stream, per_replicate_counts, pilot_stream, point_set, rays_needed, summarise, surface, wrap

__all__ = ["AreaLightGeometry", "AreaLightEstimate", "area_light_visibility", "adaptive_area_light_visibility"]

SHAPES = ("rect", "disk", "sphere")
SEQUENCES = ("sobol", "stratified", "lattice")
RAYS_PER_CHUNK = 65536
# Shadow segments stop this fraction short of the light: geometry flush with
# the light (a ceiling around a panel) must not count as its occluder.
SHORT_OF_LIGHT = 1e-4


@dataclass(frozen=True)
class AreaLightGeometry:
    """An area light as arrays: ``shape``, centre, unit normal and tangent, ``size`` (w, h) or (radius,), radiance."""

    shape: str
    centre: np.ndarray
    normal: np.ndarray
    tangent: np.ndarray
    size: tuple
    radiance: float = 1.0

    @property
    def area(self):
        if self.shape == "rect":
            return self.size[0] * self.size[1]
        return math.pi * self.size[0] ** 2 if self.shape == "disk" else 4.0 * math.pi * self.size[0] ** 2


@dataclass(frozen=True)
class AreaLightEstimate:
    """Per point: visible fraction with standard error and spread (as the AO estimate), and irradiance with standard error."""

    visibility: np.ndarray
    visibility_stderr: np.ndarray
    visibility_spread: np.ndarray
    irradiance: np.ndarray
    irradiance_stderr: np.ndarray
    samples: np.ndarray
    pilot: int = 0
    selection: np.ndarray | None = None  # the pilot's visible fraction: independent of `visibility`

    @property
    def rays(self) -> int:
        return int(self.samples.sum()) + self.pilot


def area_light_visibility(scene: TraceScene, points, normals, light: AreaLightGeometry, *, samples=64, sequence="sobol", seed=0, threads=None, selection=False, replicates=REPLICATES):
    """Visible fraction and irradiance of ``light`` at ``points``, ``samples`` rays each (a multiple of ``replicates``).

    ``replicates=1`` gives an estimate of any ray count without error bars
    (stderr 0): what a technique that traces a few rays per pixel needs.
    """
    check_count("samples", samples)
    check_count("replicates", replicates)
    if samples % replicates:
        raise ValueError(f"samples must be a multiple of {replicates} (the replicates), got {samples}")
    sampler = _LightSampler(scene, points, normals, light, sequence, estimate_stream(seed), replicates)
    estimate = sampler.estimate(np.full(sampler.n_points, samples // replicates, dtype=np.int64), threads)
    if not selection:
        return estimate
    pilot = _LightSampler(scene, points, normals, light, sequence, pilot_stream())
    visible, _ = pilot.replicates(np.full(pilot.n_points, PILOT_SAMPLES // REPLICATES, dtype=np.int64), threads)
    return replace(estimate, pilot=PILOT_SAMPLES * pilot.n_points, selection=visible.mean(axis=1))


def adaptive_area_light_visibility(scene, points, normals, light, *, tolerance, max_samples, min_samples=PILOT_SAMPLES, sequence="sobol", seed=0, threads=None):
    """As :func:`area_light_visibility`, each point's count chosen by a discarded pilot for a visibility error of about ``tolerance``."""
    for name, value in (("min_samples", min_samples), ("max_samples", max_samples)):
        check_count(name, value)
    if not tolerance > 0.0 or min_samples > max_samples or max_samples < REPLICATES:
        raise ValueError(f"need tolerance > 0 and {REPLICATES} <= min_samples <= max_samples")
    pilot = _LightSampler(scene, points, normals, light, sequence, pilot_stream())
    pilot_per_replicate = PILOT_SAMPLES // REPLICATES
    visible, _ = pilot.replicates(np.full(pilot.n_points, pilot_per_replicate, dtype=np.int64), threads)
    mean, _, spread, rays = summarise(visible, np.full(pilot.n_points, pilot_per_replicate))
    counts = per_replicate_counts(rays_needed(mean, spread, rays, tolerance), min_samples, max_samples)
    estimate = _LightSampler(scene, points, normals, light, sequence, estimate_stream(seed)).estimate(counts, threads)
    return replace(estimate, pilot=PILOT_SAMPLES * pilot.n_points, selection=mean)


class _LightSampler:
    """Rows ``point * REPLICATES + replicate``, each with its own shift of the shared 2D point set on the light."""

    def __init__(self, scene, points, normals, light, sequence, seed, replicates=REPLICATES):
        check_choice("shape", light.shape, SHAPES)
        self.replicates_per_point = replicates
        check_choice("sequence", sequence, SEQUENCES)
        p, n = surface(points, normals)
        self.scene, self.light, self.sequence = scene, light, sequence
        self.points, self.normals, self.n_points = p.astype(np.float64), n, len(p)
        self.sequence_seed, shift_seed = seed.spawn(2)
        self.shifts = np.random.default_rng(shift_seed).random((len(p) * replicates, 2))
        self._bases = {}

    def estimate(self, per_replicate, threads):
        visible, irradiance = self.replicates(per_replicate, threads)
        if self.replicates_per_point == 1:  # no spread to measure: no error bars
            zero = np.zeros(self.n_points)
            return AreaLightEstimate(visible[:, 0], zero, zero, irradiance[:, 0], zero, per_replicate.copy())
        v, v_se, v_spread, n = summarise(visible, per_replicate)
        e, e_se, _, _ = summarise(irradiance, per_replicate)
        return AreaLightEstimate(v, v_se, v_spread, e, e_se, n)

    def replicates(self, per_replicate, threads):
        """(N, R) visible fractions and (N, R) irradiance estimates of each replicate."""
        r = self.replicates_per_point
        visible = np.zeros(self.n_points * r)
        irradiance = np.zeros(self.n_points * r)
        for count in np.unique(per_replicate):
            points = np.flatnonzero(per_replicate == count)
            rows = (points[:, None] * r + np.arange(r)).reshape(-1)
            base = self._base(int(count))
            per_chunk = max(1, RAYS_PER_CHUNK // int(count))
            chunks = [rows[i : i + per_chunk] for i in range(0, len(rows), per_chunk)]
            for chunk, (v, e) in zip(chunks, self.scene.map(lambda c: self._trace(c, base), chunks, threads=threads)):
                visible[chunk], irradiance[chunk] = v, e
        shape = (self.n_points, r)
        return visible.reshape(shape), irradiance.reshape(shape)

    def _base(self, count):
        if count not in self._bases:
            self._bases[count] = point_set(self.sequence, count, self.sequence_seed, dimensions=2)
        return self._bases[count]

    def _trace(self, rows, base):
        """Visible fraction and irradiance estimate of each row over its ``len(base)`` samples."""
        count = len(base)
        u = wrap(base[None, :, :] + self.shifts[rows][:, None, :])  # (P, S, 2)
        point = rows // self.replicates_per_point
        p = self.points[point][:, None, :]
        n = self.normals[point][:, None, :]
        direction, distance, weight = self._samples(p, u)
        cos_p = np.maximum(np.einsum("psk,psk->ps", direction, n), 0.0)
        origins = offset_ray_origin(np.repeat(self.points[point], count, axis=0), np.repeat(self.normals[point], count, axis=0), direction.reshape(-1, 3), scale=self.scene.offset_scale)
        tfar = (distance * (1.0 - SHORT_OF_LIGHT)).reshape(-1).astype(np.float32)
        blocked = self.scene.occluded_prepared(origins, np.ascontiguousarray(direction.reshape(-1, 3), dtype=np.float32), tfar)
        open_ = ~blocked.reshape(len(rows), count)
        return open_.mean(axis=1), self.light.radiance * (open_ * cos_p * weight).mean(axis=1)

    def _samples(self, p, u):
        """Unit directions from p toward the samples, their distances, and each sample's irradiance weight."""
        light = self.light
        if light.shape == "sphere":
            return _sphere_samples(p, u, light)
        bitangent = np.cross(light.normal, light.tangent)
        if light.shape == "rect":
            x, y = (u[..., 0] - 0.5) * light.size[0], (u[..., 1] - 0.5) * light.size[1]
        else:
            x, y = _concentric_disk(u, light.size[0])
        y_world = light.centre + x[..., None] * light.tangent + y[..., None] * bitangent
        offset = y_world - p
        distance = np.linalg.norm(offset, axis=-1)
        direction = offset / distance[..., None]
        cos_light = np.maximum(-direction @ light.normal, 0.0)
        return direction, distance, light.area * cos_light / distance**2  # area sampling: A cos_y / r^2


def _concentric_disk(u, radius):
    """Shirley & Chiu's concentric map of the unit square onto a disk of ``radius``: (x, y)."""
    a, b = 2.0 * u[..., 0] - 1.0, 2.0 * u[..., 1] - 1.0
    first = np.abs(a) > np.abs(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(first, a, b)
        phi = np.where(first, (math.pi / 4) * (b / a), (math.pi / 2) - (math.pi / 4) * (a / b))
    phi = np.nan_to_num(phi)
    return radius * r * np.cos(phi), radius * r * np.sin(phi)


def _sphere_samples(p, u, light):
    """Directions uniform in the cone the sphere subtends from p, the distance to its near surface, weight Omega."""
    axis = light.centre - p
    d = np.linalg.norm(axis, axis=-1, keepdims=True)
    axis = axis / d
    radius = light.size[0]
    cos_max = np.sqrt(np.maximum(1.0 - (radius / d[..., 0]) ** 2, 0.0))
    cos_t = 1.0 - u[..., 0] * (1.0 - cos_max)
    sin_t = np.sqrt(np.maximum(1.0 - cos_t**2, 0.0))
    phi = 2.0 * math.pi * u[..., 1]
    helper = np.where(np.abs(axis[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    t1 = np.cross(axis, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(axis, t1)
    direction = cos_t[..., None] * axis + (sin_t * np.cos(phi))[..., None] * t1 + (sin_t * np.sin(phi))[..., None] * t2
    distance = d[..., 0] * cos_t - np.sqrt(np.maximum(radius**2 - (d[..., 0] * sin_t) ** 2, 0.0))
    solid_angle = 2.0 * math.pi * (1.0 - cos_max)
    return direction, distance, solid_angle
