"""The numba cache warmed at set-up (python -m reference.warm_up): a first analysis after it compiles no kernel."""

import os
import subprocess
import sys

import pytest

ANALYSE = """
import json, sys
from hybrid import api
print(json.dumps({scene: api.analyze(scene, resolution="40x30", repeats=0).document["compile_ms"] for scene in sys.argv[1:]}))
"""


@pytest.mark.gl
@pytest.mark.slow
def test_after_the_warm_up_an_analysis_compiles_no_kernel(gl_ctx, tmp_path):
    """Into an empty cache (NUMBA_CACHE_DIR), as after a fresh install: every kernel the truths of these scenes call is compiled by the warm-up.

    A truth that hands a kernel a type the warm-up does not (a new kernel, a
    float64 array where the G-buffer's float32 was) compiles in the analysis
    and fails this.
    """
    cache = tmp_path / "numba"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    subprocess.run([sys.executable, "-m", "reference.warm_up", "-q"], env=env, check=True, capture_output=True)
    compiled = sorted(path.name for path in cache.rglob("*.nbc"))
    assert compiled, "the warm-up compiled nothing into the cache"
    scenes = ["pillars", "spheres-under-area-light", "translucent-panes", "point-room"]  # sun and AO, area light, transmittance, point light
    result = subprocess.run([sys.executable, "-c", ANALYSE, *scenes], env=env, check=True, capture_output=True, text=True)
    assert result.stdout.strip() == "{" + ", ".join(f'"{scene}": 0.0' for scene in scenes) + "}"
    assert sorted(path.name for path in cache.rglob("*.nbc")) == compiled
