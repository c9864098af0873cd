"""A scene file's box and icosphere without trimesh: trimesh's own vertices and faces, bit for bit, and no trimesh imported for them."""

import subprocess
import sys

import numpy as np
import pytest
import trimesh

from hybrid.scene.shapes import box, icosphere, rotation


def _same(ours, theirs):
    vertices, faces = ours
    np.testing.assert_array_equal(vertices, np.asarray(theirs.vertices))
    assert np.array_equal(np.signbit(vertices), np.signbit(np.asarray(theirs.vertices)))  # zeros keep their sign too
    np.testing.assert_array_equal(faces, np.asarray(theirs.faces))
    assert vertices.dtype == np.float64 and faces.dtype == np.int64


@pytest.mark.parametrize("subdivisions", range(7))  # a scene file allows 0 to 6
@pytest.mark.parametrize("radius", [1.0, 0.3, 0.6, 2.5, 1e-5, 1e4])
def test_an_icosphere_is_trimeshs(subdivisions, radius):
    _same(icosphere(subdivisions, radius), trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius))


@pytest.mark.parametrize("extents", [(1.0, 1.0, 1.0), (10.0, 0.2, 10.0), (0.3, 1.7, 1e-3), (1e4, 2e-5, 3.0)])
def test_a_box_is_trimeshs(extents):
    _same(box(extents), trimesh.creation.box(extents=extents))


@pytest.mark.parametrize("degrees", [(0.0, 0.0, 0.0), (0.0, 0.0, -0.0), (30.0, 0.0, 0.0), (10.0, -45.0, 120.0)])
def test_a_rotation_is_scipys(degrees):
    from scipy.spatial.transform import Rotation

    theirs = Rotation.from_euler("xyz", degrees, degrees=True).as_matrix()
    np.testing.assert_array_equal(rotation(degrees), theirs)
    assert np.array_equal(np.signbit(rotation(degrees)), np.signbit(theirs))


def test_a_scene_of_primitives_loads_without_trimesh_or_scipys_spatial_package():
    code = (
        "import sys\n"
        "from hybrid.scene.builtin import builtin_scene\n"
        "for name in ('pillars', 'spheres-under-area-light', 'corner-room'):\n    builtin_scene(name)\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'trimesh' or m.startswith('scipy.spatial')))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"
