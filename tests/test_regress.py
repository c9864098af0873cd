"""hybrid regress: an unchanged technique holds, a worsened one fails by name, the truth's noise raises no false alarm (a regress killed at any moment: tests/test_faults.py)."""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hybrid.cli import app

runner = CliRunner()

SHADOW_CHECK = """
[[check]]
scene = "sphere-over-plane"
resolution = [96, 72]
technique = "shadow_map"
options = {{{options}}}
[check.metrics]
misclassified = {{max = 0.004}}
"""
AO_CHECK = """
[[check]]
scene = "corner-room"
resolution = [64, 48]
technique = "ssao"
options = {{{options}}}
truth = {{tolerance = 0.03, max_samples = 512, seed = {seed}}}
[check.metrics]
rmse = {{max = {bound}}}
"""


def _regress(tmp_path, text, *args):
    baseline = tmp_path / "baseline.toml"
    baseline.write_text(text)
    return runner.invoke(app, ["regress", str(baseline), "-q", "--out", str(tmp_path / "reports"), *args])


@pytest.mark.gl
def test_the_unchanged_technique_holds_and_exits_0(tmp_path):
    result = _regress(tmp_path, SHADOW_CHECK.format(options="size = 1024"))
    assert result.exit_code == 0, result.output
    assert "held" in result.output and not (tmp_path / "reports").exists()


@pytest.mark.gl
@pytest.mark.parametrize(
    "options",
    ["size = 1024, constant_bias = 0.0, slope_bias = 0.0", "size = 64"],  # acne; texels too coarse
    ids=["zero bias", "a map sixteen times smaller"],
)
def test_a_worsened_shadow_map_exits_1_names_the_metric_and_writes_its_report(tmp_path, options):
    result = _regress(tmp_path, SHADOW_CHECK.format(options=options))
    assert result.exit_code == 1, result.output
    assert "REGRESSED" in result.output and "misclassified" in result.output
    assert list((tmp_path / "reports").glob("*/shadow_map-sun.error_class.png"))


@pytest.mark.gl
def test_a_worsened_ao_technique_is_caught_through_the_truths_noise(tmp_path):
    """SSAO with 2 kernel samples instead of 16 against the bound the 16-sample one holds."""
    assert _regress(tmp_path, AO_CHECK.format(options="samples = 16", seed=0, bound=0.09)).exit_code == 0
    result = _regress(tmp_path, AO_CHECK.format(options="samples = 2, blur = false", seed=0, bound=0.09))
    assert result.exit_code == 1 and "rmse" in result.output, result.output


@pytest.mark.gl
def test_truth_noise_alone_raises_no_false_alarm_over_twenty_truth_seeds(tmp_path):
    """The unchanged technique at bounds equal to its values with a fine truth, rerun with 20 truth seeds.

    A bound at the exact value is the hardest case: the file's two one-sided
    tests at 2.5% each fail at most 5% of the runs, i.e. about one of 20;
    more than three would mean the intervals are too narrow, or, for
    ``rmse_occluded``, that its pixels move with the truth's seed (as they
    did with a pilot of the truth's seed: 14 alarms in 100 seeds at 1% in
    benchmarks/regress_false_alarms.py, which measures 100 seeds).
    """
    fine_check = AO_CHECK.format(options="", seed=99, bound=1.0).replace("tolerance = 0.03, max_samples = 512", "tolerance = 0.005, max_samples = 4096")
    assert _regress(tmp_path, fine_check + "rmse_occluded = {max = 1.0}\n").exit_code == 0
    from hybrid.pipeline.regress import load_baseline, run_checks

    exact = run_checks(load_baseline(tmp_path / "baseline.toml"), tmp_path)[0].metrics

    def alarm(seed):
        text = AO_CHECK.format(options="", seed=seed, bound=exact["rmse"]) + f"rmse_occluded = {{max = {exact['rmse_occluded']!r}}}\n"
        return _regress(tmp_path, text).exit_code == 1

    assert sum(alarm(seed) for seed in range(20)) <= 3


REGIONS_CHECK = """
[[check]]
scene = "corner-room"
resolution = [48, 36]
technique = "ssao"
truth = {{tolerance = 0.03, max_samples = 256, seed = {seed}}}
[check.metrics]
rmse_occluded = {{max = 1.0}}
[[check]]
scene = "spheres-under-area-light"
resolution = [48, 36]
technique = "pcss"
truth = {{tolerance = 0.03, max_samples = 256, seed = {seed}}}
[check.metrics]
rmse_penumbra = {{max = 1.0}}
"""


@pytest.mark.gl
def test_a_new_truth_seed_redraws_the_truth_over_the_same_regions(tmp_path):
    """The occluded and penumbra pixels come from the truth's pilot, the same for every seed: a region's metric moves by its estimate's noise alone."""
    from hybrid.pipeline.regress import load_baseline, run_checks

    runs = []
    for seed in (1, 2):
        (tmp_path / "baseline.toml").write_text(REGIONS_CHECK.format(seed=seed))
        runs.append(run_checks(load_baseline(tmp_path / "baseline.toml"), tmp_path))
    for first, second, selection, estimate in zip(*runs, ("truth.ao.selection", "truth:disk.selection"), ("truth.ao.ao", "truth:disk.visibility")):
        np.testing.assert_array_equal(first.analysis.layers[selection], second.analysis.layers[selection])
        assert not np.array_equal(first.analysis.layers[estimate], second.analysis.layers[estimate])
    assert runs[0][0].metrics["occluded_fraction"] == runs[1][0].metrics["occluded_fraction"] > 0
    assert runs[0][1].metrics["fraction_penumbra"] == runs[1][1].metrics["fraction_penumbra"] > 0


@pytest.mark.parametrize(
    "text, named",
    [
        ("[[check]]\nscene = 'pillars'\n", "exactly one of technique or external"),
        ("[[check]]\nscene = 'pillars'\ntechnique = 'ssao'\n", "no [check.metrics]"),
        ("[[check]]\nscene = 'pillars'\ntechnique = 'ssao'\n[check.metrics]\nmae = 3\n", "give {max = X}"),
        ("[[check]]\nscene = 'pillars'\ntechnique = 'ssao'\ncolour = 1\n[check.metrics]\nmae = {max = 1}\n", "unknown key 'colour'"),
        ("[check\n", "not valid TOML"),
        ("title = 'x'\n", "no [[check]]"),
    ],
)
def test_a_bad_baseline_is_one_line_naming_the_problem(tmp_path, text, named):
    baseline = tmp_path / "b.toml"
    baseline.write_text(text)
    from hybrid.cli import main  # noqa: F401  (the entry point turns the error into one line)
    import subprocess
    import sys

    done = subprocess.run([str(Path(sys.executable).with_name("hybrid")), "regress", str(baseline)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and named in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr
