"""Checks made before any work starts, so a bad input fails in one line and leaves no partial report."""

import os

import numpy as np
import trimesh

from .errors import HybridError

# Peak host memory per screen pixel of one analysis (G-buffer read-backs,
# float64 copies in the truth and metric passes, report layers), measured with
# `benchmarks/memory_per_pixel.py`-style runs and rounded up generously.
BYTES_PER_PIXEL = 2048
# Host memory per shadow-map texel (the read-back-free R32F map plus its depth buffer).
BYTES_PER_TEXEL = 16


def available_memory():
    """Bytes of physical memory this process may use."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")


def check_memory(scene, map_sizes, *, available=None):
    """Refuse a run whose resolution or maps would not fit in memory."""
    camera = scene.camera
    need = camera.width * camera.height * BYTES_PER_PIXEL + sum(s * s * BYTES_PER_TEXEL for s in map_sizes)
    have = available_memory() if available is None else available
    if need > have:
        raise HybridError(
            f"resolution {camera.width}x{camera.height} with maps {list(map_sizes)} needs about "
            f"{need / 2**30:.1f} GiB but {have / 2**30:.1f} GiB is free; choose a smaller --resolution or map size"
        )


def check_camera_outside(scene):
    """Refuse a camera whose eye is inside a closed mesh: it would see only back faces."""
    for mesh in scene.meshes:
        tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        if tm.is_watertight and tm.contains(np.asarray([scene.camera.eye]))[0]:
            raise HybridError(f"{scene.name}: camera.eye {tuple(scene.camera.eye)} is inside the closed mesh '{mesh.name}'; move the camera")


def preflight(scene, map_sizes):
    check_memory(scene, map_sizes)
    check_camera_outside(scene)
