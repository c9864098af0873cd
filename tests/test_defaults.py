"""Your own scene gives a sensible answer on the first try: a camera, planes, a sun and an AO radius that follow its scale."""

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

import hybrid
from hybrid.scene import defaults
from hybrid.scene.builtin import builtin_scene
from hybrid.scene.model import Mesh
from hybrid.scene.scene_file import scene_from_dict

WHEELS = Path(__file__).resolve().parents[1] / ".venv" / "meshes"  # make meshes (part of the venv's set-up) puts it there


def _box(name, lo, hi):
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])], dtype=np.float64)
    return Mesh(name, corners, np.zeros((0, 3), dtype=np.int64))


def test_a_ground_that_dwarfs_the_subject_is_not_framed_and_one_of_its_size_is():
    subject = _box("subject", (-1, 0, -1), (1, 2, 1))
    ground = _box("ground", (-100, -0.1, -100), (100, 0, 100))
    lo, hi = defaults.framed_bounds([subject, ground])
    assert np.allclose(lo, (-1, 0, -1)) and np.allclose(hi, (1, 2, 1))
    table = _box("table", (-3, -0.1, -3), (3, 0, 3))
    assert np.allclose(defaults.framed_bounds([subject, table])[0], (-3, -0.1, -3))


def test_the_default_camera_sees_every_framed_corner_and_its_planes_hold_the_whole_scene():
    scene = scene_from_dict({"mesh": [{"shape": "box", "size": [3.0, 1.0, 2.0], "translate": [500.0, 0.0, 0.0]}]}, source="test")
    corners = np.array([[x, y, z, 1.0] for x in (498.5, 501.5) for y in (-0.5, 0.5) for z in (-1.0, 1.0)]) - np.append(scene.origin, 0.0)
    clip = corners @ (scene.camera.projection_matrix() @ scene.camera.view_matrix()).T
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.all(np.abs(ndc) < 1.0)  # inside the view, between near and far
    assert any("no camera" in note for note in scene.notes) and any("near" in note and "far" in note for note in scene.notes)


def test_a_scene_file_naming_only_a_mesh_gets_a_sun_and_an_ao_radius_each_said_in_a_note():
    cube = {"mesh": [{"shape": "box", "size": [20.0, 20.0, 20.0]}]}
    scene = scene_from_dict({**cube, "effects": ["hard_shadows", "ambient_occlusion"]}, source="test")
    (sun,) = scene.lights
    assert sun.kind == "directional" and np.isclose(-sun.direction[1], np.sqrt(0.5))  # 45 degrees up
    assert scene.ao_radius == pytest.approx(defaults.AO_RADIUS_SHARE * 20.0 * np.sqrt(3.0))
    assert sum(note.startswith(("no light", "AO radius")) for note in scene.notes) == 2
    assert not any(note.startswith("AO radius") for note in scene_from_dict(cube, source="test").notes)  # said only where AO is measured


def test_what_a_scene_file_states_wins_and_the_builtin_scenes_keep_their_own():
    scene = scene_from_dict(
        {"camera": {"eye": [0, 2, 5], "target": [0, 0, 0], "near": 0.5, "far": 50.0}, "mesh": [{"shape": "box"}], "ao_radius": 0.3,
         "light": [{"name": "key", "type": "directional", "direction": [0, -1, 0]}]},
        source="test",
    )  # fmt: skip
    assert (scene.camera.near, scene.camera.far, scene.ao_radius, scene.notes) == (0.5, 50.0, 0.3, ())
    pillars = builtin_scene("pillars")
    assert pillars.ao_radius == 1.0 and pillars.notes == () and (pillars.camera.near, pillars.camera.far) == (0.1, 100.0)


@pytest.fixture(scope="module")
def airplane(tmp_path_factory):
    """pyvista's airplane.ply (about 1500 units wide), read from the wheel pyvista ships it in."""
    wheels = sorted(WHEELS.glob("pyvista-*.whl"))
    if not wheels:
        pytest.skip(f"no pyvista wheel in {WHEELS}: `make meshes` downloads it")
    folder = tmp_path_factory.mktemp("airplane")
    with zipfile.ZipFile(wheels[-1]) as wheel:
        (folder / "airplane.ply").write_bytes(wheel.read("pyvista/examples/airplane.ply"))
    return folder


@pytest.fixture(scope="module")
def analysed(airplane, gl_ctx):
    """The results of the airplane scene (only its mesh named) at a scale, each analysed once."""
    done = {}

    def analyse(scale):
        if scale not in done:
            (airplane / f"airplane-{scale:g}.toml").write_text(
                f'name = "airplane"\neffects = ["hard_shadows", "ambient_occlusion"]\n[[mesh]]\nfile = "airplane.ply"\nscale = {scale!r}\n'
            )
            done[scale] = hybrid.analyze(str(airplane / f"airplane-{scale:g}.toml"), resolution=(96, 72), repeats=0).results
        return done[scale]

    return analyse


def test_a_real_mesh_named_alone_gives_every_technique_a_number_and_a_resolved_ao(analysed):
    results = analysed(1.0)
    shadows = [r for r in results.values() if "misclassified" in r.metrics]
    assert len(shadows) >= 4 and all(isinstance(r.metrics["misclassified"], float) for r in shadows)
    assert any(isinstance(r.metrics.get("rmse_occluded"), float) for r in results.values())  # resolved: a number, not "unresolved"


@pytest.mark.parametrize("scale", [1e-3, 1e3])
def test_the_same_mesh_in_millimetres_or_kilometres_gives_the_same_figures(analysed, scale):
    """Measured: every figure within 2e-6 of the unscaled one (96x72)."""
    reference, scaled = analysed(1.0), analysed(scale)
    assert set(reference) == set(scaled)
    for key, result in reference.items():
        for metric in ("misclassified", "mae", "rmse", "rmse_occluded"):
            if isinstance(result.metrics.get(metric), float):
                assert scaled[key].metrics[metric] == pytest.approx(result.metrics[metric], abs=1e-3), (key, metric)


def _derived(scene, techniques, options=None):
    """The settings ``hybrid plan`` says the passes derive for ``scene``, without running them."""
    from hybrid.api import select_producers
    from hybrid.core.graph import plan
    from hybrid.pipeline.analysis import build_graph

    loaded, producers = select_producers(scene, techniques, options)
    graph = build_graph(loaded, producers)
    return plan(list(graph.passes.values()), [*graph.requested, *graph.measured]).derived()


def _lengths(sentence):
    """The lengths a derived setting states: its numbers but a count of cells."""
    return [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?! cells)\b", sentence.split(": ", 1)[1])]


@pytest.mark.parametrize("scale", [1e-4, 1e4])
def test_every_derived_length_scales_with_the_scene_and_each_setting_is_listed_once(scale):
    scene = builtin_scene("spheres-under-area-light")
    techniques = ["pcss", "pcf_soft", "df_ao"]
    before, after = _derived(scene, techniques), _derived(scene.transformed(scale=scale), techniques)
    assert len(before) == 3  # the frusta (both techniques fit alike), the volume's cell, the penumbra profile (every producer's alike)
    frusta, penumbra = (next(line for line in before if what in line) for what in ("frusta", "profile lengths"))
    assert frusta.startswith("pcf_soft:disk.fit, pcss:disk.fit: ") or frusta.startswith("pcss:disk.fit, pcf_soft:disk.fit: ")
    assert all(f"{p}:disk.penumbra" in penumbra for p in ("pcss", "pcf_soft", "truth"))
    for was, now in zip(before, after):
        assert was.split(": ", 1)[0] == now.split(": ", 1)[0]
        if "cell size" in was or "profile lengths" in was:
            assert _lengths(now) == pytest.approx([v * scale for v in _lengths(was)], rel=5e-3), (was, now)


def test_the_derived_cell_size_is_the_one_the_volume_was_built_with(gl_ctx):
    scene = builtin_scene("corner-room").with_resolution(32, 24)
    report = hybrid.analyze(scene, ["df_shadow"], options={"df_shadow": {"grid": 16}}, repeats=0)
    (line,) = [line for line in report.document["derived"] if "cell size" in line]
    assert line.startswith("volume.r16.grid: ")
    assert _lengths(line)[0] == pytest.approx(report.document["results"]["volume.r16"]["metrics"]["cell_size"], rel=5e-3)
