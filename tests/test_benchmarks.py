"""Every benchmark script still runs, at a tiny size, and its own self-check (identical results) passes.

The timings they print are not asserted (never in tests); this guards the
scripts against API changes, like passes whose outputs became deferred.
"""

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).parent.parent / "benchmarks"

RUNS = {
    "truth_throughput.py": ["--resolution", "96x72", "--repeats", "1"],
    "ao_truth_throughput.py": ["--resolution", "64x48", "--repeats", "1"],
    "ao_adaptive.py": ["--resolution", "48x36", "--reference", "512"],
    "shadow_volume_cost.py": ["--resolution", "96x72", "--repeats", "1", "--subdivisions", "1", "2", "3"],
    "bias_defaults.py": ["--scenes", "sphere-over-plane", "--size", "64"],
    "cli_startup.py": ["--repeats", "1", "--cold-repeats", "0"],  # the first run without a warm-up compiles for a minute
    "regress_false_alarms.py": ["--seeds", "2", "--resolution", "32x24"],
    "penumbra_width.py": ["--resolution", "160x120"],
    "cone_tracing_resolution.py": ["--grids", "16", "24", "--across", "8", "16", "--scenes", "corner-room", "--rays", "8", "--resolution", "64x48"],
    "area_light_calibration.py": ["--resolution", "48x36", "--seeds", "1", "--tolerances", "0.05", "--reference", "256"],
    "sweep_cost.py": ["--resolution", "96x72", "--sizes", "256", "512", "--rounds", "1", "--repeats", "1"],
    "ao_truth_calibration.py": ["--resolution", "48x48", "--seeds", "1", "--tolerances", "0.05", "--fixed", "32"],
    "ao_time_to_accuracy.py": ["--resolution", "48x48", "--targets", "0.02", "--seeds", "1", "--repeats", "1", "--max-rays", "256", "--samplers", "multijitter"],
    "light_bleeding_seams.py": ["--resolution", "64x48", "--size", "128"],
    "embree_build.py": ["--subdivisions", "3", "--repeats", "1"],
    "embree_binding_agreement.py": ["--resolution", "48x36", "--samples", "16", "--grazing", "500", "--scenes", "pillars", "corner-room"],
    "suite_cost.py": ["--jobs", "0", "2", "--", "tests/test_names.py"],
}


@pytest.mark.gl
@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(RUNS))
def test_benchmark_runs_and_its_self_check_passes(script):
    result = subprocess.run([sys.executable, str(BENCHMARKS / script), *RUNS[script]], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert result.stdout.strip()


def test_every_benchmark_script_is_covered():
    scripts = {p.name for p in BENCHMARKS.glob("*.py") if p.name != "throughput_table.py"}
    assert scripts == set(RUNS)
