"""TOML scene files: a valid file loads as written; every error names the file and the key path."""

import re
import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh

from hybrid.scene.builtin import BUILTIN_SCENES, builtin_scene
from hybrid.scene.model import DirectionalLight, SpotLight
from hybrid.scene.scene_file import SceneError, load_scene_file, scene_from_dict

VALID = """\
name = "crate-and-ball"

[camera]
eye = [0, 4, 10]
target = [0, 0, 0]
fov = 50
resolution = [320, 200]
near = 0.5
far = 60

[[mesh]]
file = "meshes/crate.obj"
name = "crate"
translate = [1, 2, 3]
scale = 2.0

[[mesh]]
shape = "box"
size = [10, 0.2, 10]
translate = [0, -0.1, 0]

[[mesh]]
shape = "sphere"
radius = 0.5
subdivisions = 2
translate = [-2, 0.5, 0]

[[light]]
name = "sun"
type = "directional"
direction = [-0.3, -1, -0.2]

[[light]]
name = "spot"
type = "spot"
position = [0, 5, 0]
target = [0, 0, 0]
fov = 40
"""


@pytest.fixture
def crate_obj(tmp_path):
    """A unit cube centred on the origin, written as an OBJ by trimesh: (path, its vertices)."""
    mesh = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    path = tmp_path / "meshes" / "crate.obj"
    path.parent.mkdir()
    mesh.export(path)
    return path, np.asarray(trimesh.load(path, force="mesh", process=False).vertices)


def write_scene(folder, text, name="scene.toml"):
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def valid_dict():
    return {
        "camera": {"eye": [0, 4, 10], "target": [0, 0, 0]},
        "mesh": [{"shape": "box"}],
        "light": [{"name": "sun", "type": "directional", "direction": [0, -1, 0]}],
    }


def error_of(data):
    with pytest.raises(SceneError) as caught:
        scene_from_dict(data, source="s.toml")
    return str(caught.value)


# --- a valid file ---------------------------------------------------------


def test_valid_scene_file_loads_every_mesh_light_and_the_camera(tmp_path, crate_obj):
    scene = load_scene_file(write_scene(tmp_path, VALID)).in_world()  # the file's coordinates (hybrid works relative to the eye)
    assert scene.name == "crate-and-ball"
    assert [m.name for m in scene.meshes] == ["crate", "box1", "sphere2"]
    assert [light.name for light in scene.lights] == ["sun", "spot"]
    assert isinstance(scene.lights[0], DirectionalLight) and isinstance(scene.lights[1], SpotLight)
    camera = scene.camera
    assert (camera.width, camera.height, camera.fov_y, camera.near, camera.far) == (320, 200, 50, 0.5, 60)
    np.testing.assert_array_equal(camera.eye, [0, 4, 10])


def test_mesh_file_is_scaled_then_translated_as_the_scene_asks(tmp_path, crate_obj):
    path, original = crate_obj
    scene = load_scene_file(write_scene(tmp_path, VALID)).in_world()  # the file's coordinates (hybrid works relative to the eye)
    crate = scene.meshes[0]
    np.testing.assert_allclose(crate.vertices, original * 2.0 + [1, 2, 3])
    lo, hi = crate.vertices.min(axis=0), crate.vertices.max(axis=0)
    np.testing.assert_allclose(lo, [0, 1, 2])
    np.testing.assert_allclose(hi, [2, 3, 4])
    assert crate.vertices.dtype == np.float64 and crate.faces.dtype == np.int64
    assert crate.triangle_count == 12


def test_mesh_file_path_is_relative_to_the_scene_file_not_the_working_directory(tmp_path, crate_obj, monkeypatch):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert load_scene_file(write_scene(tmp_path, VALID)).meshes[0].triangle_count == 12


def test_primitive_shapes_have_the_requested_size_and_place(tmp_path, crate_obj):
    scene = load_scene_file(write_scene(tmp_path, VALID)).in_world()  # the file's coordinates (hybrid works relative to the eye)
    box, sphere = scene.meshes[1], scene.meshes[2]
    np.testing.assert_allclose(box.vertices.min(axis=0), [-5, -0.2, -5])
    np.testing.assert_allclose(box.vertices.max(axis=0), [5, 0.0, 5])
    np.testing.assert_allclose(np.linalg.norm(sphere.vertices - [-2, 0.5, 0], axis=1), 0.5)


def test_scene_name_defaults_to_the_file_stem(tmp_path, crate_obj):
    scene = load_scene_file(write_scene(tmp_path, VALID.replace('name = "crate-and-ball"\n', ""), name="my-room.toml"))
    assert scene.name == "my-room"


def test_every_builtin_scene_validates_and_has_closed_meshes():
    for name in BUILTIN_SCENES:
        scene = builtin_scene(name)
        assert scene.name == name
        for mesh in scene.meshes:
            if (name, mesh.name) == ("degenerate-triangles", "needles"):
                continue  # open on purpose: needles and zero-area triangles (hybrid.scene.hard_cases)
            assert trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).is_watertight, f"{name}: {mesh.name}"


# --- errors name the file and the key path ---------------------------------


def test_missing_mesh_file_error_names_the_scene_file_the_key_and_the_mesh_path(tmp_path):
    path = write_scene(tmp_path, VALID)  # meshes/crate.obj is not written
    with pytest.raises(SceneError, match=r"scene\.toml: mesh\[0\]\.file: .*crate\.obj"):
        load_scene_file(path)


def test_mesh_file_with_nan_vertex_error_names_the_key_and_nan(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "crate.obj").write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(SceneError, match=r"scene\.toml: mesh\[0\]\.file: .*crate\.obj.*NaN"):
        load_scene_file(write_scene(tmp_path, VALID))


def test_unreadable_mesh_file_error_names_the_key(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "crate.obj").write_text("this is not an obj file\n")
    with pytest.raises(SceneError, match=r"scene\.toml: mesh\[0\]\.file: "):
        load_scene_file(write_scene(tmp_path, VALID))


def test_missing_scene_file_error_names_it(tmp_path):
    with pytest.raises(SceneError, match=r"nowhere\.toml: no such scene file"):
        load_scene_file(tmp_path / "nowhere.toml")


def test_malformed_toml_error_names_the_file(tmp_path):
    with pytest.raises(SceneError, match=r"scene\.toml: not valid TOML"):
        load_scene_file(write_scene(tmp_path, "[camera\n"))


def test_unknown_key_error_names_its_key_path(tmp_path, crate_obj):
    path = write_scene(tmp_path, VALID.replace("fov = 50\n", "fov = 50\ncolour = 1\n"))
    with pytest.raises(SceneError, match=r"scene\.toml: camera\.colour: "):
        load_scene_file(path)


@pytest.mark.parametrize(
    "change, key",
    [
        (lambda d: d["light"][0].update(direction=[0, 0, 0]), r"light\[0\]\.direction: must be a non-zero vector"),
        (lambda d: d["light"][0].update(direction=[float("nan"), -1, 0]), r"light\[0\]\.direction"),
        (lambda d: d["light"][0].update(direction="down"), r"light\[0\]\.direction"),
        (lambda d: d["camera"].update(near=0.1, far=0.05), r"camera\.far: must be greater than camera\.near"),
        (lambda d: d["camera"].update(far=-1), r"camera\.far"),
        (lambda d: d["camera"].update(far=float("inf")), r"camera\.far"),
        (lambda d: d["camera"].update(resolution=[16385, 100]), r"camera\.resolution\[0\]"),
        (lambda d: d["camera"].update(fov=180), r"camera\.fov"),
        (lambda d: d["camera"].update(target=[0, 4, 10]), r"camera\.target: must differ"),
        (lambda d: d["camera"].update(eye=[0, 5, 0], target=[0, 0, 0]), r"camera\.up: must not be parallel"),
        (lambda d: d["mesh"][0].update(scale=float("inf")), r"mesh\[0\]\.scale"),
        (lambda d: d["mesh"][0].update(size=[0, 1, 1]), r"mesh\[0\]\.size"),
        (lambda d: d["mesh"][0].update(translate=[0, float("nan"), 0]), r"mesh\[0\]\.translate"),
        (lambda d: d["mesh"][0].update(file="a.obj"), r"mesh\[0\]: give exactly one of 'file' or 'shape'"),
        (lambda d: d["mesh"][0].update(shape="teapot"), r"mesh\[0\]\.shape"),
        (lambda d: d["mesh"][0].update(opacity=1.5), r"mesh\[0\]\.opacity"),
        (lambda d: d["mesh"][0].update(opacity=float("nan")), r"mesh\[0\]\.opacity"),
        (lambda d: d["light"][0].update(type="laser"), r"light\[0\]\.type"),
        (lambda d: d["light"][0].update(intensity=float("inf")), r"light\[0\]\.intensity"),
        (lambda d: d["light"][0].update(name="a/b"), r"light\[0\]\.name"),
        (lambda d: d["light"][0].pop("name"), r"light\[0\]\.name"),
        (lambda d: d.update(mesh=[]), r"s\.toml: mesh: "),
    ],
)
def test_invalid_value_error_names_the_source_and_the_key_path(change, key):
    data = valid_dict()
    change(data)
    message = error_of(data)
    assert message.startswith("s.toml: ")
    assert "\n" not in message
    assert re.search(key, message), message
    assert "Value error," not in message


def test_a_mesh_is_scaled_then_rotated_then_translated_or_placed_by_one_matrix():
    data = valid_dict()
    data["mesh"] = [{"shape": "box", "size": [2, 1, 1], "scale": 2.0, "rotate": [0, 90, 0], "translate": [0, 1, 0]}]
    vertices = scene_from_dict(data, source="s.toml").meshes[0].vertices
    np.testing.assert_allclose(vertices.min(axis=0), [-1.0, 0.0, -2.0], atol=1e-12)  # x and z swap places
    data["mesh"] = [{"shape": "box", "size": [2, 1, 1], "matrix": [[-1, 0, 0, 5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}]
    mesh = scene_from_dict(data, source="s.toml").meshes[0]
    np.testing.assert_allclose(mesh.vertices.min(axis=0), [4.0, -0.5, -0.5], atol=1e-12)
    corners = mesh.vertices[mesh.faces]
    outward = np.einsum("ij,ij->i", np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), corners.mean(axis=1) - [5.0, 0.0, 0.0])
    assert np.all(outward > 0)  # the mirror kept every face's front outward


@pytest.mark.parametrize(
    ("mesh", "message"),
    [
        ({"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}, r"mesh\[0\]\.matrix: .*4 rows"),
        ({"matrix": [[0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}, r"mesh\[0\]\.matrix: .*invertible"),
        ({"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], "translate": [1, 0, 0]}, r"either matrix or"),
        ({"rotate": [0, float("nan"), 0]}, r"mesh\[0\]\.rotate"),
    ],
)
def test_a_bad_placement_is_one_line_naming_the_key(mesh, message):
    data = valid_dict()
    data["mesh"] = [{"shape": "box", **mesh}]
    assert re.search(message, error_of(data)), error_of(data)


def test_a_translucent_mesh_keeps_its_opacity_per_triangle_and_calls_for_translucent_shadows():
    data = valid_dict()
    data["mesh"][0]["opacity"] = 0.25
    scene = scene_from_dict(data, source="s.toml")
    assert scene.translucent and "translucent_shadows" in scene.effects
    opacity = scene.triangle_opacity()
    assert opacity.shape == (len(scene.triangles()[1]),) and 0.25 in opacity
    assert not scene_from_dict(valid_dict(), source="s.toml").translucent


def test_spot_light_without_target_is_an_error_naming_light_target():
    data = valid_dict()
    data["light"] = [{"name": "spot", "type": "spot", "position": [0, 3, 0]}]
    with pytest.raises(SceneError, match=r"s\.toml: light\[0\]\.target: required for a spot light"):
        scene_from_dict(data, source="s.toml")


def test_spot_light_target_at_its_position_is_an_error_naming_light_target():
    data = valid_dict()
    data["light"] = [{"name": "spot", "type": "spot", "position": [0, 3, 0], "target": [0, 3, 0]}]
    with pytest.raises(SceneError, match=r"light\[0\]\.target"):
        scene_from_dict(data, source="s.toml")


def test_point_light_without_position_is_an_error_naming_light_position():
    data = valid_dict()
    data["light"] = [{"name": "bulb", "type": "point"}]
    with pytest.raises(SceneError, match=r"light\[0\]\.position: required"):
        scene_from_dict(data, source="s.toml")


def test_duplicate_light_names_are_rejected_naming_the_second_light():
    data = valid_dict()
    data["light"].append({"name": "sun", "type": "point", "position": [0, 3, 0]})
    with pytest.raises(SceneError, match=r"s\.toml: light\[1\]\.name: 'sun'.*unique"):
        scene_from_dict(data, source="s.toml")


def test_a_scene_far_from_the_origin_is_made_relative_to_its_camera_and_remembers_where_that_is(tmp_path, crate_obj):
    near = load_scene_file(write_scene(tmp_path, VALID))
    assert not near.origin.any()  # within FAR_FROM_ORIGIN of its size: kept as its file has it
    far = near.transformed(offset=(3e6, 0.0, -2e6))
    np.testing.assert_array_equal(far.camera.eye, [0, 0, 0])
    np.testing.assert_allclose(far.origin, near.camera.eye + [3e6, 0.0, -2e6])
    for local, placed in zip(far.meshes, near.meshes):
        np.testing.assert_allclose(local.vertices + far.origin - [3e6, 0.0, -2e6], placed.vertices, rtol=0, atol=1e-9)


def test_the_readme_scene_example_is_the_example_file_and_it_loads():
    root = Path(__file__).parents[1]
    readme = (root / "README.md").read_text()
    section = readme[readme.index("### Scene files") :]
    block = section[section.index("```toml\n") + len("```toml\n") : section.index("```", section.index("```toml") + 7)]
    example = root / "examples" / "scenes" / "two-boxes.toml"
    assert block == example.read_text()
    scene = load_scene_file(example)
    assert scene.translucent and scene.options == {"shadow_map": {"size": 1024}}
