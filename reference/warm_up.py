"""Compile the truth's kernels into numba's cache once, where the install can write: ``python -m reference.warm_up``.

The kernels are compiled with ``@njit(cache=True)``: numba compiles each
on its first call, for the types of its arguments, and keeps the machine
code in its cache, so only the first run after an install pays for it
(tens of seconds over every kernel). This module makes that first call at
set-up instead of in a user's first analysis: it runs every public truth
(hard shadows from directional and point lights, the first occluder,
transmittance, soft shadows from each area-light shape with fixed and
adaptive sampling, ambient occlusion with fixed and adaptive sampling,
primary hits) on a scene of a few triangles, with float32 and float64
inputs, the two kinds of surface the kernels are compiled for
(:func:`reference.ray_offset.offset_ray_origin` brings every other input to
one of them). ``make`` runs it when it creates the virtual environment.

Where the cache goes is numba's choice (its documentation, "Notes on
Caching"): ``NUMBA_CACHE_DIR`` if set, else the ``__pycache__`` beside this
package if writable (a virtual environment, an editable checkout), else a
per-user cache (``~/.cache/numba``), so a read-only system-wide install
still caches once per user. Run it as the user, with the environment,
that will run ``hybrid``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

__all__ = ["warm_up"]


def _scene():
    """A floor of two triangles under a closed box: something to shadow, occlude and cross."""
    from .embree_scene import TraceScene

    floor = [[-2.0, 0.0, -2.0], [2.0, 0.0, -2.0], [2.0, 0.0, 2.0], [-2.0, 0.0, 2.0]]
    box = [[x, y, z] for x in (-0.5, 0.5) for y in (0.5, 1.5) for z in (-0.5, 0.5)]
    faces = [[0, 2, 1], [0, 3, 2]]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces += [[4 + q[0], 4 + q[1], 4 + q[2]] for q in quads] + [[4 + q[0], 4 + q[2], 4 + q[3]] for q in quads]
    return TraceScene(np.array(floor + box, np.float64), np.array(faces, np.int64))


def _surface_steps(scene, points, normals, opacity, lights, kind):
    """(name, call) of every truth on the surface ``points``, ``normals``."""
    from .ambient_occlusion import ambient_occlusion_set
    from .area_light import adaptive_area_light_visibility, area_light_visibility
    from .occluder import first_occluder
    from .transmittance import transmittance
    from .visibility import directional_visibility, point_visibility

    sun, lamp = [0.3, 1.0, 0.2], [0.2, 3.0, 0.1]
    steps = [
        ("directional visibility", lambda: directional_visibility(scene, points, normals, sun)),
        ("point visibility", lambda: point_visibility(scene, points, normals, lamp)),
        ("first occluder", lambda: first_occluder(scene, points, normals, to_light=sun)),
        ("first occluder, point", lambda: first_occluder(scene, points, normals, light_position=lamp)),
        ("transmittance", lambda: transmittance(scene, points, normals, opacity, to_light=sun)),
        ("transmittance, point", lambda: transmittance(scene, points, normals, opacity, light_position=lamp)),
        ("ambient occlusion", lambda: ambient_occlusion_set(scene, points, normals, [("cosine", "none", 1.0)], samples=64)),
        ("ambient occlusion, distances", lambda: ambient_occlusion_set(
            scene, points, normals, [("uniform", "quadratic", 1.0), ("cosine", "linear", 0.5)], samples=64)),  # fmt: skip
        ("ambient occlusion, adaptive", lambda: ambient_occlusion_set(
            scene, points, normals, [("cosine", "none", 1.0)], tolerance=0.1, min_samples=32, max_samples=128, selection=True)),  # fmt: skip
    ]
    for shape, light in lights.items():
        steps += [
            (f"area light, {shape}", lambda light=light: area_light_visibility(scene, points, normals, light, samples=32, selection=True)),
            (f"area light, {shape}, adaptive", lambda light=light: adaptive_area_light_visibility(
                scene, points, normals, light, tolerance=0.1, min_samples=32, max_samples=128)),  # fmt: skip
        ]
    return [(f"{name} ({kind})", step) for name, step in steps]


def warm_up(*, verbose: bool = False) -> float:
    """Call every truth kernel once for each kind of input it is compiled for (numba compiles and caches what is missing); the seconds it took."""
    from .area_light import AreaLightGeometry
    from .primary import primary_hits

    start = time.perf_counter()
    scene = _scene()
    grid = np.linspace(-1.5, 1.5, 6)
    floor = np.array([[x, 0.0, z] for x in grid for z in grid])
    up = np.tile([0.0, 1.0, 0.0], (len(floor), 1))
    opacity = np.full(len(scene.faces), 0.5)
    lights = {
        "rect": AreaLightGeometry("rect", np.array([0.0, 3.0, 0.0]), np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]), (1.0, 1.0)),
        "disk": AreaLightGeometry("disk", np.array([0.0, 3.0, 0.0]), np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]), (0.5,)),
        "sphere": AreaLightGeometry("sphere", np.array([0.0, 3.0, 0.0]), np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]), (0.5,)),
    }
    steps = []
    for dtype in (np.float32, np.float64):  # a G-buffer's surface, and one computed in float64
        steps += _surface_steps(scene, floor.astype(dtype), up.astype(dtype), opacity, lights, np.dtype(dtype).name)
    steps.append(("primary hits", lambda: primary_hits(scene, np.tile([0.0, 5.0, 0.1], (len(floor), 1)), floor - [0.0, 5.0, 0.1])))
    for name, step in steps:
        began = time.perf_counter()
        step()
        if verbose:
            print(f"  {time.perf_counter() - began:6.2f} s  {name}", file=sys.stderr)
    return time.perf_counter() - start


def main() -> None:
    import numba

    verbose = "-q" not in sys.argv[1:]
    seconds = warm_up(verbose=verbose)
    where = numba.config.CACHE_DIR or "numba's default (the package's __pycache__, else the per-user cache)"
    print(f"reference.warm_up: the truth's kernels are in numba's cache ({where}), {seconds:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
