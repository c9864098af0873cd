"""The command line end to end: the default run's report, reproducible reruns, one-line errors for bad input."""

import json
import math
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hybrid.cli import app, cli_message
from hybrid.report.exr import read_exr

# The layers the default `hybrid analyze` (pillars, one directional light
# "sun", the shadow_map technique) writes into report.exr. The README
# documents this same list.
REPORT_LAYERS = (
    "gbuffer.position",
    "gbuffer.normal",
    "gbuffer.depth",
    "gbuffer.coverage",
    "truth:sun.visibility",
    "shadow_map:sun.visibility",
    "shadow_map:sun.error_class",
    "shadow_map:sun.d",
    "shadow_map:sun.d_perspective",
    "shadow_map:sun.d_projective",
    "shadow_map:sun.d_measured",
    "shadow_map.image",
    "truth.image",
)
PREVIEWS = ("truth.png", "shadow_map.png", "shadow_map-sun.error_class.png", "shadow_map-sun.d.png")
VERSION_KEYS = ("hybrid", "moderngl", "embreex", "gl_renderer")
HARD_SHADOW_METRICS = ("false_light", "false_shadow", "edge_aliasing", "bias_error", "mae", "rmse", "d_median", "d_p95")
# Measured times, and what is derived from them, may differ between reruns.
TIMING_METRICS = ("rays_per_s",)

TINY = ["--resolution", "64x48", "--shadow-map-size", "256"]
HYBRID = Path(sys.executable).with_name("hybrid")
runner = CliRunner()


def run_hybrid(*args, cwd):
    """Run the installed `hybrid` script (its main(), which turns errors into one line and exit 2)."""
    env = {**os.environ, "COLUMNS": "200"}
    return subprocess.run([str(HYBRID), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


def invoke(*args):
    """Run the typer app in this process; a HybridError comes back as result.exception."""
    return runner.invoke(app, [str(a) for a in args])


# --- the default run -------------------------------------------------------


@pytest.fixture(scope="module")
def default_report(tmp_path_factory, gl_ctx):
    """`hybrid analyze` with no argument, run from an empty folder: (folder, completed process)."""
    cwd = tmp_path_factory.mktemp("default-run")
    done = run_hybrid("analyze", cwd=cwd)
    assert done.returncode == 0, done.stderr
    return cwd / "reports" / "pillars", done


@pytest.fixture(scope="module")
def default_layers(default_report):
    layers, _ = read_exr(default_report[0] / "report.exr")
    return layers


@pytest.fixture(scope="module")
def default_metrics(default_report):
    return json.loads((default_report[0] / "metrics.json").read_text())


@pytest.mark.gl
def test_analyze_without_arguments_writes_exr_metrics_and_previews_to_reports_pillars(default_report):
    folder, _ = default_report
    names = {p.name for p in folder.iterdir()}
    assert {"report.exr", "metrics.json", *PREVIEWS} <= names
    assert not [n for n in names if n.startswith(".")], "temporary files left behind"


@pytest.mark.gl
def test_default_report_exr_holds_every_documented_layer(default_layers):
    missing = [name for name in REPORT_LAYERS if name not in default_layers]
    assert not missing, f"missing layers {missing}; the EXR has {sorted(default_layers)}"


@pytest.mark.gl
def test_default_report_layers_are_float32_at_the_scene_resolution(default_layers):
    for name in REPORT_LAYERS:
        layer = default_layers[name]
        assert layer.dtype == np.float32, name
        assert layer.shape[:2] == (480, 640), name
    for name in ("gbuffer.position", "gbuffer.normal", "shadow_map.image", "truth.image"):
        assert default_layers[name].shape == (480, 640, 3), name


@pytest.mark.gl
def test_default_report_exr_header_holds_every_results_effective_options_and_no_null(default_report, default_metrics):
    _, metadata = read_exr(default_report[0] / "report.exr")
    options = json.loads(metadata["options"])
    assert options == {key: result["options"] for key, result in default_metrics["results"].items()}
    assert "null" not in metadata["options"] and options["shadow_map:sun"]["constant_bias"] == 0.5
    assert json.loads(metadata["error_classes"])["0"] == "not a receiver"


@pytest.mark.gl
def test_the_error_class_png_shows_exactly_the_misclassified_pixels_metrics_json_counts(default_report, default_metrics):
    from matplotlib.colors import to_rgb
    from PIL import Image

    from hybrid.compare.error_classes import CLASS_LABELS, MISCLASSIFIED

    png = Image.open(default_report[0] / "shadow_map-sun.error_class.png")
    zoom = int(png.text["Zoom"])
    pixels = np.asarray(png.convert("RGB"))[: 480 * zoom, : 640 * zoom]  # the map: the PNG's top-left corner
    wrong = np.zeros(pixels.shape[:2], bool)
    for code in MISCLASSIFIED:
        wrong |= np.all(pixels == np.round(np.array(to_rgb(CLASS_LABELS[code][1])) * 255).astype(np.uint8), axis=-1)
    metrics = default_metrics["results"]["shadow_map:sun"]["metrics"]
    assert wrong.sum() // zoom**2 == metrics["misclassified_pixels"] > 0
    assert metrics["misclassified_pixels"] == round(metrics["misclassified"] * metrics["receivers"])


@pytest.mark.gl
def test_default_report_exr_has_no_nan(default_layers):
    with_nan = [name for name, layer in default_layers.items() if np.isnan(layer).any()]
    assert not with_nan


@pytest.mark.gl
def test_default_metrics_json_has_the_design_keys(default_metrics):
    assert default_metrics["scene"] == "pillars"
    assert default_metrics["resolution"] == [640, 480]
    assert default_metrics["seed"] == 0
    for key in VERSION_KEYS:
        assert isinstance(default_metrics["versions"].get(key), str) and default_metrics["versions"][key], key
    result = default_metrics["results"]["shadow_map:sun"]
    assert isinstance(result["options"], dict) and result["options"]
    for name in HARD_SHADOW_METRICS:
        assert isinstance(result["metrics"].get(name), (int, float)), name
    assert isinstance(result["time_ms"]["wall"], (int, float)) and result["time_ms"]["wall"] >= 0
    assert "gpu" in result["time_ms"]
    assert result["time_ms"]["gpu"] is None or isinstance(result["time_ms"]["gpu"], (int, float))


@pytest.mark.gl
def test_default_metrics_are_finite_fractions_where_they_are_fractions(default_metrics):
    metrics = default_metrics["results"]["shadow_map:sun"]["metrics"]
    for name in ("false_light", "false_shadow", "edge_aliasing", "bias_error", "mae"):
        assert 0.0 <= metrics[name] <= 1.0, name
    assert metrics["edge_aliasing"] + metrics["bias_error"] == pytest.approx(metrics["false_light"] + metrics["false_shadow"])
    assert math.isfinite(metrics["d_median"]) and metrics["d_median"] <= metrics["d_p95"]


@pytest.mark.gl
def test_default_report_options_record_what_was_run(default_metrics):
    options = default_metrics["results"]["shadow_map:sun"]["options"]
    assert options["size"] == 2048
    assert options["edge_width"] == 2


# --- reruns ----------------------------------------------------------------


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory, gl_ctx):
    """The same tiny analysis twice with the same seed, in this process: the two report folders."""
    root = tmp_path_factory.mktemp("reruns")
    folders = [root / "first", root / "second"]
    for folder in folders:
        result = invoke("analyze", "sphere-over-plane", *TINY, "--seed", "7", "--repeats", "0", "-q", "--out", folder)
        assert result.exit_code == 0, result.output or repr(result.exception)
    return folders


def _without_timings(document):
    document = json.loads(json.dumps(document))
    for result in document["results"].values():
        result.pop("time_ms")
        for name in TIMING_METRICS:
            result["metrics"].pop(name, None)
    return document


@pytest.mark.gl
def test_rerun_with_the_same_seed_reproduces_every_metric_except_timings(two_runs):
    first, second = (json.loads((folder / "metrics.json").read_text()) for folder in two_runs)
    assert first["seed"] == second["seed"] == 7
    assert _without_timings(first) == _without_timings(second)


@pytest.mark.gl
def test_rerun_with_the_same_seed_reproduces_every_report_layer_bit_for_bit(two_runs):
    (first, _), (second, _) = (read_exr(folder / "report.exr") for folder in two_runs)
    assert first.keys() == second.keys()
    for name in first:
        np.testing.assert_array_equal(first[name], second[name], err_msg=name)


@pytest.mark.gl
def test_resolution_and_shadow_map_size_options_are_what_the_report_records(two_runs):
    document = json.loads((two_runs[0] / "metrics.json").read_text())
    assert document["resolution"] == [64, 48]
    assert document["results"]["shadow_map:sun"]["options"]["size"] == 256
    layers, _ = read_exr(two_runs[0] / "report.exr")
    assert layers["gbuffer.position"].shape == (48, 64, 3)


# --- bad input: one line, exit 2, no report --------------------------------

SCENE_HEAD = """\
[camera]
eye = [0, 4, 10]
target = [0, 0, 0]
resolution = [64, 48]
"""
SUN = """
[[light]]
name = "sun"
type = "directional"
direction = [0, -1, 0]
"""
BOX = """
[[mesh]]
shape = "box"
size = [4, 0.2, 4]
"""


def _write(folder, name, text):
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def _missing_mesh(folder):
    _write(folder, "scene.toml", SCENE_HEAD + '\n[[mesh]]\nfile = "missing.obj"\n' + SUN)
    return ["scene.toml"], ["scene.toml", "mesh[0].file", "missing.obj"]


def _malformed_toml(folder):
    _write(folder, "scene.toml", "[camera\neye = [0, 4, 10]\n")
    return ["scene.toml"], ["scene.toml", "TOML"]


def _unknown_key(folder):
    _write(folder, "scene.toml", SCENE_HEAD + "colour = 1\n" + BOX + SUN)
    return ["scene.toml"], ["scene.toml", "camera.colour"]


def _nan_vertex(folder):
    _write(folder, "bad.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    _write(folder, "scene.toml", SCENE_HEAD + '\n[[mesh]]\nfile = "bad.obj"\n' + SUN)
    return ["scene.toml"], ["scene.toml", "mesh[0].file", "bad.obj", "NaN"]


def _camera_inside_closed_mesh(folder):
    scene = SCENE_HEAD.replace("eye = [0, 4, 10]", "eye = [0, 0.5, 0]").replace("target = [0, 0, 0]", "target = [0, 0, -1]")
    _write(folder, "scene.toml", scene + '\n[[mesh]]\nname = "crate"\nshape = "box"\nsize = [4, 4, 4]\n' + SUN)
    return ["scene.toml"], ["scene.toml", "camera.eye", "crate"]


def _unknown_builtin(folder):
    return ["no-such-scene"], ["no-such-scene", "pillars", "sphere-over-plane", "spot-room"]


def _resolution_not_a_size(folder):
    return ["pillars", "--resolution", "abc"], ["--resolution", "abc"]


def _resolution_above_the_limit(folder):
    return ["pillars", "--resolution", "16385x100"], ["--resolution", "16385x100", "16384"]


def _resolution_too_large_for_memory(folder):
    from hybrid.scene.preflight import BYTES_PER_PIXEL, available_memory

    if 16384 * 16384 * BYTES_PER_PIXEL <= available_memory():
        pytest.skip("this machine has the memory for a 16384x16384 analysis")
    return ["pillars", "--resolution", "16384x16384"], ["16384x16384", "GiB", "--resolution"]


BAD_INPUTS = {
    "missing mesh file": _missing_mesh,
    "malformed TOML": _malformed_toml,
    "unknown key": _unknown_key,
    "NaN vertex": _nan_vertex,
    "camera inside a closed mesh": _camera_inside_closed_mesh,
    "unknown built-in scene": _unknown_builtin,
    "resolution not WxH": _resolution_not_a_size,
    "resolution above the limit": _resolution_above_the_limit,
    "resolution too large for memory": _resolution_too_large_for_memory,
}


@pytest.mark.parametrize("case", BAD_INPUTS)
def test_bad_input_gives_one_line_naming_it_exit_2_and_no_report(tmp_path, case):
    args, named = BAD_INPUTS[case](tmp_path)
    out = tmp_path / "out"
    done = run_hybrid("analyze", *args, *(["--shadow-map-size", "256"] if "--resolution" in args else TINY), "--out", out, cwd=tmp_path)
    lines = done.stderr.splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("hybrid: error: "), lines[0]
    for word in named:
        assert word in lines[0], f"{word!r} not named in: {lines[0]}"
    assert not out.exists(), f"partial report: {sorted(p.name for p in out.iterdir())}"
    assert not (tmp_path / "reports").exists()


def test_out_that_is_a_file_is_refused_in_one_line_and_left_untouched(tmp_path):
    target = tmp_path / "taken"
    target.write_text("keep me")
    done = run_hybrid("analyze", "sphere-over-plane", *TINY, "--out", target, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.splitlines()) == 1 and "--out" in done.stderr, done.stderr
    assert target.read_text() == "keep me"


@pytest.mark.gl
def test_shadow_map_beyond_the_gl_texture_limit_is_refused_before_any_rendering(tmp_path, gl_ctx):
    size = gl_ctx.info["GL_MAX_TEXTURE_SIZE"] + 1
    out = tmp_path / "out"
    result = invoke("analyze", "sphere-over-plane", "--resolution", "64x48", "--shadow-map-size", size, "-q", "--out", out)
    assert result.exit_code != 0
    assert "shadow_map_size" in result.exception.fields and str(size) in str(result.exception)
    assert "--shadow-map-size" in cli_message(result.exception)  # the CLI's main() prints it with its option
    assert not out.exists()


# --- scenes and plan -------------------------------------------------------


def test_scenes_lists_each_builtin_scene_on_a_line_of_its_own():
    result = invoke("scenes")
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    for name in ("pillars", "sphere-over-plane", "spot-room"):
        matching = [line for line in lines if line.split()[0] == name]
        assert len(matching) == 1, f"{name}: {lines}"
        assert len(matching[0].split()) > 1, f"{name} has no description"
    assert "[default]" in next(line for line in lines if line.startswith("pillars"))


def test_plan_prints_each_pass_of_sphere_over_plane_with_its_effect_and_a_needed_for_reason():
    result = invoke("plan", "sphere-over-plane")
    assert result.exit_code == 0, result.output or repr(result.exception)
    lines = result.stdout.splitlines()
    header = re.match(r"plan for sphere-over-plane \(effects: hard_shadows\): (\d+) passes", lines[0])
    count = int(header.group(1))
    steps = [(i, m.group(1), m.group(2)) for i, line in enumerate(lines) if (m := re.match(r"\d+\. (\S+) \[(\w+)\]: \S", line))]
    assert len(steps) == count
    assert {effect for _, _, effect in steps} == {"scene", "hard_shadows"}  # no AO: nothing occludes within reach
    steps = [(i, name) for i, name, _ in steps]
    for i, name in steps:
        assert re.match(r"\s+needed by: \S", lines[i + 1]), f"pass {name} has no reason: {lines[i + 1]!r}"
    names = [name for _, name in steps]
    for expected in ("gbuffer", "truth:sun", "shadow_map:sun.render", "shadow_map:sun.lookup", "shadow_map:sun.error_class"):
        assert expected in names, names
    assert names.index("gbuffer") < names.index("truth:sun") < names.index("shadow_map:sun.error_class")
    assert names.index("shadow_map:sun.render") < names.index("shadow_map:sun.lookup")


def test_plan_of_a_scene_file_reports_its_errors_as_one_line(tmp_path):
    _write(tmp_path, "scene.toml", SCENE_HEAD + "colour = 1\n" + BOX + SUN)
    done = run_hybrid("plan", "scene.toml", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [done.stderr.strip()] and "camera.colour" in done.stderr


def test_a_setting_for_a_technique_that_does_not_run_is_an_error(tmp_path):
    result = run_hybrid("analyze", "sphere-over-plane", "-t", "ssao", "--set", "shadow_map.size=512", *TINY, "--out", tmp_path / "out", cwd=tmp_path)
    assert result.returncode == 2 and "not run here" in result.stderr and not (tmp_path / "out").exists()


HEAVY_MODULES = ("moderngl", "embreex", "scipy", "trimesh", "matplotlib", "OpenEXR", "numba")


@pytest.mark.parametrize("command", ["--help", "scenes", "analyze --help"])
def test_help_and_scenes_import_no_gl_embree_scipy_or_trimesh(command):
    code = (
        "import sys\n"
        f"sys.argv = ['hybrid', *{command.split()!r}]\n"
        "from hybrid.cli import main\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        f"print(sorted(m for m in {HEAVY_MODULES!r} if m in sys.modules))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]", done.stdout[-300:]


@pytest.mark.parametrize("module", ["typer", "moderngl"])  # while the command line loads; inside a command (typer's Exit(130))
def test_ctrl_c_at_any_moment_is_one_line_exit_130_and_writes_nothing(tmp_path, module):
    # A deterministic Ctrl-C: the KeyboardInterrupt arrives as ``module`` is imported.
    code = (
        "import sys\n"
        "class Interrupt:\n"
        f"    def find_spec(self, name, *args):\n        if name == {module!r}:\n            raise KeyboardInterrupt\n"
        "sys.meta_path.insert(0, Interrupt())\n"
        "sys.argv = ['hybrid', 'analyze', 'sphere-over-plane', '--resolution', '32x24', '--out', 'report']\n"
        "from hybrid.cli import main\n"
        "main()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 130 and done.stderr.strip().splitlines() == ["hybrid: error: interrupted"], (done.returncode, done.stderr[-800:])
    assert not os.listdir(tmp_path)


def test_truth_only_run_traces_the_scenes_truths_and_renders_no_technique(tmp_path):
    result = invoke("analyze", "pillars", "--resolution", "48x36", "-t", "truth", "--truth", "max_samples=64", "-q", "--out", tmp_path)
    assert result.exit_code == 0, result.output or repr(result.exception)
    results = json.loads((tmp_path / "metrics.json").read_text())["results"]
    assert set(results) == {"gbuffer", "truth:sun", "truth.ao"}  # pillars calls for hard shadows and AO
    assert results["truth.ao"]["options"]["max_samples"] == 64


def test_results_go_to_stdout_as_a_table_or_as_json_and_progress_to_stderr(tmp_path):
    done = run_hybrid("analyze", "sphere-over-plane", "--resolution", "48x36", "-t", "shadow_map", "--json", "--out", tmp_path / "r", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    assert document["scene"] == "sphere-over-plane" and "misclassified" in document["results"]["shadow_map:sun"]["metrics"]
    table = run_hybrid("analyze", "sphere-over-plane", "--resolution", "48x36", "-t", "shadow_map", "--out", tmp_path / "t", cwd=tmp_path)
    def rows(text):  # the ranked table's row of the result: its place, its name, then shares in percent
        return [line for line in text.splitlines() if re.match(r"\s*1\s+shadow_map:sun\s+[\d.]+%", line)]

    assert rows(table.stdout) and not rows(table.stderr) and "wrote" in table.stderr


def test_verbose_progress_says_what_each_pass_does_on_stderr(tmp_path):
    done = run_hybrid("analyze", "sphere-over-plane", "--resolution", "48x36", "-t", "shadow_map", "-v", "--out", tmp_path / "r", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert re.search(r"\] gbuffer \(t=[\d.]+s\): rasterise the scene", done.stderr)
    assert "rasterise" not in done.stdout


def test_the_shell_completion_can_be_shown_and_installed():
    done = invoke("--help")
    assert "--install-completion" in done.output and "--show-completion" in done.output


def test_local_sweep_workers_are_warned_that_they_share_the_cores():
    from hybrid.cli.sweep import shared_cores_warning

    line = shared_cores_warning(4, cores=2)
    assert "4 sweep workers share this machine's 2 cores" in line and "\n" not in line
