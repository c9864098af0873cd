"""Checks made before any work starts, so a bad input fails in one line and leaves no partial report."""

import os
from pathlib import Path

import numpy as np

from ..core.errors import HybridError

# Peak host memory per screen pixel of one analysis (G-buffer read-backs,
# float64 copies in the truth and metric passes, report layers). Measured:
# peak RSS of `hybrid analyze pillars` grew by ~435 bytes per pixel from
# 320x240 to 1280x960 (/usr/bin/time -v); kept ~4x above that as headroom for
# the techniques still to come.
BYTES_PER_PIXEL = 2048
# Host memory per shadow-map texel (the read-back-free R32F map plus its depth buffer).
BYTES_PER_TEXEL = 16
# The largest coordinate a scene may hold (after it is made camera-relative). GL and Embree
# compute in float32 (largest 3.4e38), and a ray-triangle test forms products of three
# coordinates (Embree's T = dot(cross(e1, e2), v0)): 1e12 cubed stays finite, 1e13 cubed does not.
MAX_COORDINATE = 1e12
# A view direction within this sine of the up vector leaves the camera's roll undefined.
PARALLEL_SINE = 1e-9


def available_memory():
    """Bytes of physical memory this process may use.

    Linux's MemAvailable (free memory plus reclaimable page cache) where there
    is one, else the free pages; capped by a cgroup (container) memory limit.
    """
    have = _meminfo_available()
    if have is None:
        have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")
    limit = _cgroup_headroom()
    return have if limit is None else min(have, limit)


def _meminfo_available():
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _cgroup_headroom():
    """Bytes left under a cgroup v2 memory limit, or None where there is none."""
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit == "max":
            return None
        used = int(Path("/sys/fs/cgroup/memory.current").read_text().strip())
        return max(int(limit) - used, 0)
    except (OSError, ValueError):
        return None


def map_shapes(map_sizes):
    """Map sizes as (width, height): an int N is an N x N map, a pair an atlas of several."""
    return [(s, s) if isinstance(s, int) else tuple(s) for s in map_sizes]


def check_memory(scene, map_sizes, *, available=None, source=None):
    """Refuse a run whose resolution or maps would not fit in memory."""
    camera = scene.camera
    shapes = map_shapes(map_sizes)
    need = camera.width * camera.height * BYTES_PER_PIXEL + sum(w * h * BYTES_PER_TEXEL for w, h in shapes)
    have = available_memory() if available is None else available
    if need > have:
        maps = f" with shadow maps {', '.join(f'{w}x{h}' for w, h in shapes)}" if shapes else ""
        raise HybridError(
            f"{source or scene.name}: resolution {camera.width}x{camera.height}{maps} needs about "
            f"{need / 2**30:.1f} GiB of memory but {have / 2**30:.1f} GiB is available; "
            "choose a smaller resolution or shadow-map size",
            fields=("resolution", "shadow_map_size"),
        )


def check_camera_outside(scene, *, source=None):
    """Refuse a camera whose eye is inside a closed mesh: it would see only back faces."""
    eye = np.asarray(scene.camera.eye, dtype=np.float64)
    for mesh in scene.meshes:
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        if np.any(eye < lo) or np.any(eye > hi):
            continue  # outside the bounding box: cannot be inside
        import trimesh

        tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        if tm.is_watertight and tm.contains(eye[None])[0]:
            where = ", ".join(f"{v:g}" for v in eye)
            raise HybridError(
                f"{source or scene.name}: camera.eye ({where}) is inside the closed mesh '{mesh.name}'; "
                "move the camera outside it"
            )


def check_scene(scene, *, source=None):
    """Refuse a scene whose numbers float32 cannot carry or whose cameras or probes point at nothing; every loaded scene comes through here."""
    where = source or scene.name
    for what, points in _positions(scene):
        check_coordinates(points, f"{where}: {what}")
    for index, camera in _cameras(scene):
        fault = view_fault(camera.eye, camera.target, camera.up)
        if fault:
            raise HybridError(f"{where}: {'camera' if index is None else f'camera_path, frame {index}'}: {fault}")
    for index, probe in enumerate(scene.penumbra_probes):
        if not any(np.all(mesh.vertices.min(axis=0) <= probe.blocker) and np.all(probe.blocker <= mesh.vertices.max(axis=0)) for mesh in scene.meshes):
            where_blocker = ", ".join(f"{v:g}" for v in probe.blocker + scene.origin)
            raise HybridError(f"{where}: penumbra_probe[{index}].blocker: no mesh is at ({where_blocker}); put a blocker there or move the probe to one")


def check_coordinates(points, what):
    """Refuse ``points`` (..., 3) with a NaN, an inf or a coordinate past :data:`MAX_COORDINATE`; ``what`` names them."""
    points = np.asarray(points, dtype=np.float64)
    if not np.isfinite(points).all():
        raise HybridError(f"{what}: a coordinate is NaN or infinite")
    largest = float(np.abs(points).max(initial=0.0))
    if largest > MAX_COORDINATE:
        raise HybridError(f"{what}: a coordinate of {largest:.3g} is past {MAX_COORDINATE:g}, where float32 (GL's, Embree's) overflows; scale the scene down")


def view_fault(eye, target, up):
    """Why a look-at from ``eye`` to ``target`` with ``up`` has no orientation, or None if it has one."""
    forward = np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    if not forward.any():
        return "the eye equals the target"
    if np.linalg.norm(np.cross(forward, up)) <= PARALLEL_SINE * np.linalg.norm(forward) * np.linalg.norm(up):
        return "the up vector is parallel to the viewing direction"
    return None


def _positions(scene):
    """(what, points) of every position and length a scene gives GL and Embree."""
    for mesh in scene.meshes:
        yield f"mesh '{mesh.name}'", mesh.vertices
    camera = scene.camera
    yield "camera", [camera.eye, camera.target]
    for light in scene.lights:
        yield f"light '{light.name}'", [getattr(light, key) for key in ("position", "target") if hasattr(light, key)]
    for index, probe in enumerate(scene.penumbra_probes):
        yield f"penumbra_probe[{index}]", [probe.blocker, [0.0, probe.plane, 0.0]]
    if scene.camera_path is not None:
        yield "camera_path", [point for pose in scene.camera_path.keyframes for point in pose]


def _cameras(scene):
    """(None, the scene's camera), then (frame, camera) along its camera path."""
    yield None, scene.camera
    if scene.camera_path is not None:
        yield from enumerate(scene.camera_path.cameras(scene.camera))


def preflight(scene, map_sizes, *, source=None):
    """The checks made before a run opens GL; ``source`` names the input in messages (the GL limits: :func:`hybrid.raster.gl.check_gl_limits`)."""
    check_memory(scene, map_sizes, source=source)
    check_camera_outside(scene, source=source)
