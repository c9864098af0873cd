"""What importing costs: hybrid.api and reference load no numba or matplotlib until a kernel runs or a chart is drawn (issue 31)."""

import subprocess
import sys

import numpy as np
import pytest

LOADED = "print(sorted({m.split('.')[0] for m in sys.modules} & {'numba', 'matplotlib', 'moderngl', 'trimesh'}))"


def _run(code):
    done = subprocess.run([sys.executable, "-c", f"import sys\n{code}\n{LOADED}"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.strip().splitlines()


@pytest.mark.parametrize("module", ["hybrid.api", "reference", "hybrid.pipeline.analysis", "hybrid.report.write"])
def test_importing_loads_no_numba_matplotlib_gl_or_trimesh(module):
    assert _run(f"import {module}") == ["[]"]


def test_a_kernel_loads_numba_on_its_first_call_and_kernels_calling_kernels_of_other_modules_run():
    """The AO truth's kernels call ray_offset's and replicates' (not yet turned into dispatchers): the first call makes them all dispatchers."""
    lines = _run(
        "import numpy as np\n"
        "import reference\n"
        "from reference import TraceScene, ambient_occlusion_set\n"
        "assert 'numba' not in sys.modules\n"
        "scene = TraceScene(np.array([[-1, 0, -1], [1, 0, -1], [0, 0, 1], [0, 0.5, 0]], float), np.array([[0, 2, 1], [0, 1, 3]]))\n"
        "estimate, = ambient_occlusion_set(scene, np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]), [('cosine', 'none', 1.0)], samples=32)\n"
        "import reference.ray_offset as ray_offset, reference.replicates as replicates\n"
        "from numba.core.registry import CPUDispatcher\n"
        "print(isinstance(ray_offset.offset_along_normals, CPUDispatcher), isinstance(replicates.row_shifts, CPUDispatcher), 0.0 <= float(estimate.ao[0]) <= 1.0)\n"
    )
    assert lines == ["True True True", "['numba']"]


def test_a_lazy_kernel_is_numbas_dispatcher_with_its_options_once_called():
    from reference._jit import LazyKernel, njit

    namespace = {}
    exec(
        "from reference._jit import njit\n"
        "@njit(cache=False, error_model='numpy')\n"
        "def inner(x):\n    return x / 0.0\n"
        "@njit\n"
        "def outer(x):\n    return inner(x) + 1.0\n",
        namespace,
    )
    outer = namespace["outer"]
    assert isinstance(outer, LazyKernel) and isinstance(namespace["inner"], LazyKernel)
    assert outer(1.0) == np.inf  # numpy's error model: no ZeroDivisionError inside the compiled inner
    assert not isinstance(namespace["outer"], LazyKernel) and not isinstance(namespace["inner"], LazyKernel)  # the globals are dispatchers now
    assert namespace["inner"].targetoptions["error_model"] == "numpy"
    assert len(outer.signatures) == 1  # attributes reach the dispatcher
    with pytest.raises(TypeError):
        njit("float64(float64)")


@pytest.mark.gl
def test_a_script_or_sweep_can_leave_the_previews_and_charts_out(gl_ctx, tmp_path):
    from hybrid import api

    report = api.analyze("sphere-over-plane", ["shadow_map"], resolution="48x36", repeats=0, out=tmp_path / "bare", previews=False)
    bare = {path.name for path in (tmp_path / "bare").iterdir()}
    assert {"report.exr", "metrics.json", "index.html"} <= bare and not any(name.endswith(".png") for name in bare)
    assert "<img" not in (tmp_path / "bare" / "index.html").read_text(encoding="utf-8")
    written = report.write(tmp_path / "full")  # the same report with its previews
    assert any(path.suffix == ".png" for path in written) and "<img" in (tmp_path / "full" / "index.html").read_text(encoding="utf-8")

    (tmp_path / "sweep").mkdir()
    stale = tmp_path / "sweep" / "pareto_misclassified.png"
    stale.write_bytes(b"an earlier sweep's chart")
    done = api.sweep("sphere-over-plane", ["shadow_map.size=64"], resolution="32x24", repeats=0, out=tmp_path / "sweep", charts=False)
    assert done.charts == [] and (tmp_path / "sweep" / "pareto.csv").is_file()
    assert not list((tmp_path / "sweep").glob("pareto_*"))  # no chart, and none left to contradict pareto.csv
