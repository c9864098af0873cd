"""The public Python API (hybrid.api, docs/api.md): the example gives the CLI's numbers; scenes in code, arrays into compare, a [truth] honoured."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hybrid
from hybrid.core.errors import HybridError
from hybrid.report.exr import read_exr

ROOT = Path(__file__).resolve().parents[1]
SMALL = (48, 36)


def _metrics_without_times(document):
    """Each result's metrics but the rates, which are times too."""
    return {key: {name: value for name, value in entry["metrics"].items() if not name.endswith("_per_s")} for key, entry in document["results"].items()}


def test_the_example_prints_the_cli_numbers_and_writes_the_cli_report(tmp_path):
    """examples/api_example.py against `python -m hybrid analyze ... --json` on the same settings: every metric and layer equal."""
    example = subprocess.run([sys.executable, ROOT / "examples" / "api_example.py", tmp_path / "api"], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert example.returncode == 0, example.stderr[-2000:]
    cli = subprocess.run([sys.executable, "-m", "hybrid", "analyze", "pillars", "--resolution", "96x72", "-t", "shadow_map", "-t", "pssm", "--repeats", "0",
                          "--json", "--out", tmp_path / "cli"], capture_output=True, text=True, timeout=300, cwd=tmp_path)  # fmt: skip
    assert cli.returncode == 0, cli.stderr[-2000:]
    printed = dict(re.findall(r"^(\S+): misclassified (\S+) \(95% interval: exact\); error_class \(72, 96\)", example.stdout, re.M))
    results = json.loads(cli.stdout)["results"]
    assert set(printed) == {"shadow_map:sun", "pssm:sun"}
    assert {key: float(value) for key, value in printed.items()} == {key: results[key]["metrics"]["misclassified"] for key in printed}
    written = {name: json.loads((tmp_path / name / "metrics.json").read_text()) for name in ("api", "cli")}
    assert _metrics_without_times(written["api"]) == _metrics_without_times(written["cli"])
    api_layers, cli_layers = (read_exr(tmp_path / name / "report.exr")[0] for name in ("api", "cli"))
    assert api_layers.keys() == cli_layers.keys()
    assert all(np.array_equal(api_layers[name], cli_layers[name]) for name in api_layers)


def test_a_report_holds_metrics_intervals_layers_truths_and_times(gl_ctx):
    report = hybrid.analyze("sphere-over-plane", ["shadow_map"], resolution=SMALL, repeats=0)
    result = report.results["shadow_map:sun"]
    assert result.role == "technique" and result.effect == "hard_shadows"
    assert result.interval("misclassified") is None  # an exact truth: no noise to bound
    classes = result.layer("error_class")
    assert classes.shape == (SMALL[1], SMALL[0]) and classes.dtype == np.float32
    assert np.array_equal(result.layer("visibility"), report.layers["shadow_map:sun.visibility"])
    assert set(report.truths) == {"truth:sun"} and report.truths["truth:sun"].layer("visibility").shape == classes.shape
    assert result.time_ms["wall"] > 0 and [table.metric for table in report.summary] == ["misclassified"]
    with pytest.raises(KeyError, match="no layer 'nope'.*error_class"):
        result.layer("nope")


def test_a_scene_built_in_code_from_numpy_meshes_is_analysed(gl_ctx):
    """A Scene of Mesh arrays (a slab and a box floating above it), lit from straight above: the box's square shadow."""

    def box(name, low, high):
        corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])], dtype=np.float64)
        faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
        return hybrid.Mesh(name, corners, np.array(faces, dtype=np.int64))

    camera = hybrid.Camera(np.array([0.0, 6.0, 6.0]), np.zeros(3), np.array([0.0, 1.0, 0.0]), 45.0, 64, 48, 0.1, 50.0)
    scene = hybrid.Scene("in-code", (box("ground", (-5, -0.2, -5), (5, 0, 5)), box("box", (-1, 1, -1), (1, 2, 1))), camera,
                         (hybrid.DirectionalLight("sun", np.array([0.0, -1.0, 0.0])),))  # fmt: skip
    report = hybrid.analyze(scene, "shadow_volume", repeats=0)
    truth = report.truths["truth:sun"].layer("visibility")
    assert 0 < (truth == 0).sum() < truth.size / 2  # the box's shadow on the slab
    assert report.results["shadow_volume:sun"].metrics["misclassified"] <= 0.01


def test_compare_takes_arrays_and_files_alike_and_refuses_a_flipped_array(gl_ctx, tmp_path):
    """shadow_volume's own visibility, handed back as an array or a .npy file: compare measures it as the technique itself."""
    analysed = hybrid.analyze("sphere-over-plane", "shadow_volume", resolution=SMALL, repeats=0)
    visibility = analysed.results["shadow_volume:sun"].layer("visibility")
    np.save(tmp_path / "mine.npy", visibility)
    from_array = hybrid.compare_buffers("sphere-over-plane", visibility={"sun": visibility}, name="mine", resolution=SMALL)
    from_file = hybrid.compare_buffers("sphere-over-plane", visibility={"sun": tmp_path / "mine.npy"}, name="mine", resolution=SMALL)
    measured = analysed.results["shadow_volume:sun"].metrics["misclassified"]
    assert from_array.results["mine:sun"].metrics == from_file.results["mine:sun"].metrics
    assert from_array.results["mine:sun"].metrics["misclassified"] == measured
    with pytest.raises(HybridError, match="flipped"):
        hybrid.compare_buffers("sphere-over-plane", visibility={"sun": np.flipud(visibility)}, resolution=SMALL)
    with pytest.raises(HybridError, match="48x36"):
        hybrid.compare_buffers("sphere-over-plane", visibility={"sun": np.ones((10, 12))}, resolution=SMALL)


TRUTH_SCENE = """
name = "truth-table"
effects = ["ambient_occlusion"]
techniques = ["ssao"]
[truth]
tolerance = 0.05
max_samples = 64
[camera]
eye = [0, 3, 5]
target = [0, 0, 0]
resolution = [32, 24]
[[mesh]]
shape = "box"
size = [6, 0.2, 6]
translate = [0, -0.1, 0]
[[mesh]]
shape = "box"
translate = [0, 0.5, 0]
[[light]]
name = "sun"
type = "directional"
direction = [0, -1, 0]
"""


def test_a_scenes_truth_table_is_honoured_by_assert_close_to_truth(gl_ctx, tmp_path):
    from hybrid.testing import assert_close_to_truth

    (tmp_path / "scene.toml").write_text(TRUTH_SCENE)
    report = assert_close_to_truth(str(tmp_path / "scene.toml"), "ssao", metric="rmse_occluded", max_error=1.0)
    assert report.truths["truth.ao"].options["max_samples"] == 64 and report.truths["truth.ao"].options["tolerance"] == 0.05
    over = assert_close_to_truth(str(tmp_path / "scene.toml"), "ssao", metric="rmse_occluded", max_error=1.0, truth={"max_samples": 32, "min_samples": 16})
    assert over.truths["truth.ao"].options["max_samples"] == 32 and over.truths["truth.ao"].options["tolerance"] == 0.05


def test_regress_honours_the_scenes_truth_table_under_the_checks_own(gl_ctx, tmp_path):
    (tmp_path / "scene.toml").write_text(TRUTH_SCENE)
    (tmp_path / "baseline.toml").write_text('[[check]]\nscene = "scene.toml"\ntechnique = "ssao"\ntruth = {min_samples = 16, max_samples = 32}\n'
                                            "[check.metrics]\nrmse_occluded = {max = 1.0}\n")  # fmt: skip
    regression = hybrid.regress(tmp_path / "baseline.toml")
    assert regression.held and regression.failed == []
    truth = regression.report(regression.runs[0].label).truths["truth.ao"].options
    assert (truth["tolerance"], truth["max_samples"]) == (0.05, 32)  # the scene's tolerance, the check's count
    assert "rmse_occluded = {max = 1.0}" in regression.updated()


def test_a_sweep_gives_each_configurations_record_and_its_front(gl_ctx, tmp_path):
    notes = []
    swept = hybrid.sweep("sphere-over-plane", ["shadow_map.size=64,256"], out=tmp_path / "r", resolution=SMALL, repeats=0, on_note=notes.append)
    assert sorted(r["options"]["size"] for r in swept.records) == [64, 256] and swept.metrics[0] == "misclassified"
    assert (tmp_path / "r" / "pareto.csv").is_file() and f"pareto_{swept.metrics[0]}" in swept.charts
    records, front = swept.fronts("misclassified")["shadow_map:sun"]
    assert len(records) == 2 and front
    assert notes[0] == "sweep of sphere-over-plane: 2 configurations, 0 already stored"


def test_the_settings_builder_takes_the_scenes_truth_then_typed_values_checked_once():
    """One sampling type from typed values: the scene's [truth], then the caller's; the CLI's texts are parsed once, before."""
    from dataclasses import replace

    from hybrid.cli.common import truth_values
    from hybrid.pipeline.analysis import Settings

    scene = replace(hybrid.load_scene("pillars"), truth={"tolerance": 0.05})
    assert Settings.for_scene(scene).ao_truth.tolerance == 0.05
    assert Settings.for_scene(scene, truth={"max_samples": 64}).ao_truth.max_samples == 64
    assert Settings.for_scene(scene, truth=truth_values(["max_samples=64"])) == Settings.for_scene(scene, truth={"max_samples": 64})
    for bad, named in (({"rays": 3}, "truth rays: not an option"), ({"max_samples": "64"}, "truth max_samples: '64' is not of type int"), ({"tolerance": 2.0}, "truth tolerance must be in (0, 1]")):
        with pytest.raises(HybridError) as failure:
            Settings.for_scene(scene, truth=bad)
        assert failure.value.fields == ("truth",) and str(failure.value).startswith(named), str(failure.value)
    with pytest.raises(HybridError, match=r"pillars: \[truth\] tolerance must be in \(0, 1\]"):  # the scene's own table, named as its
        Settings.for_scene(replace(scene, truth={"tolerance": 0.0}))


def test_options_for_a_technique_that_does_not_run_are_an_error():
    with pytest.raises(HybridError, match="'pssm' is not run here"):
        hybrid.analyze("sphere-over-plane", ["shadow_map"], options={"pssm": {"splits": 2}}, resolution=SMALL)


def test_a_resolution_is_checked_whether_text_or_a_tuple():
    for resolution in ((96, 72), "96x72"):
        camera = hybrid.load_scene("pillars", resolution).camera
        assert (camera.width, camera.height) == (96, 72)
    with pytest.raises(HybridError, match="positive"):
        hybrid.load_scene("pillars", (0, 72))


def test_import_hybrid_is_cheap_and_all_names_exactly_the_documented_public_api():
    code = "import sys, hybrid\nprint(sorted(m for m in ('numpy', 'moderngl', 'embreex', 'numba', 'hybrid.api') if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "[]", done.stdout + done.stderr
    documented = set(re.findall(r"^#+ `(?:hybrid\.)?(\w+)", (ROOT / "docs" / "api.md").read_text(), re.M))
    assert set(hybrid.__all__) == documented
    assert all(getattr(hybrid, name) is not None for name in hybrid.__all__)
    with pytest.raises(AttributeError):
        hybrid.not_a_public_name
