"""A catalogue of bad input: each one line on stderr, exit status 2, no traceback, nothing written to --out.

Each case is a command line run as a user runs it (the installed ``hybrid``
script), in a fresh folder that holds the files the case needs.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

HYBRID = Path(sys.executable).with_name("hybrid")
GOOD_SCENE = """name = "box"
[camera]
eye = [0, 2, 5]
target = [0, 0, 0]
resolution = [32, 24]
[[mesh]]
shape = "box"
[[light]]
name = "sun"
type = "directional"
direction = [0, -1, 0]
"""

CASES = {
    # the option parser
    "map size 0": ["analyze", "--shadow-map-size", "0"],
    "unknown option": ["analyze", "--bogus"],
    "extra argument": ["analyze", "pillars", "extra"],
    "seed not a number": ["analyze", "--seed", "abc"],
    "repeats negative": ["analyze", "--repeats", "-1"],
    "unknown command": ["bogus-command"],
    "regress without baseline": ["regress"],
    # values
    "bias nan": ["analyze", "--set", "shadow_map.slope_bias=nan"],
    "ssao radius inf": ["analyze", "--set", "ssao.radius=inf"],
    "ssao radius zero": ["analyze", "--set", "ssao.radius=0"],
    "unknown technique option": ["analyze", "--set", "shadow_map.colour=1"],
    "setting without value": ["analyze", "--set", "shadow_map.size"],
    "truth tolerance nan": ["analyze", "--truth", "tolerance=nan"],
    "truth option unknown": ["analyze", "--truth", "rays=3"],
    "truth samples not a multiple": ["analyze", "--truth", "samples=10"],
    "resolution malformed": ["analyze", "--resolution", "640by480"],
    "resolution zero": ["analyze", "--resolution", "0x10"],
    "unknown technique": ["analyze", "-t", "raytrace"],
    "technique without its light": ["analyze", "sphere-over-plane", "-t", "pcss"],
    "unknown scene": ["analyze", "no-such-scene"],
    "missing scene file": ["analyze", "missing.toml"],
    "max error nan": ["recommend", "pillars", "--max-error", "nan"],
    "sweep without params": ["sweep", "pillars"],
    "sweep param not typed": ["sweep", "pillars", "--param", "shadow_map.size=1x"],
    "sweep into a file": ["sweep", "box.toml", "--param", "shadow_map.size=64", "--out", "a-file"],
    "analyze into a file": ["analyze", "box.toml", "--out", "a-file"],
    "compare without buffers": ["compare", "pillars"],
    "compare unknown light": ["compare", "pillars", "--visibility", "moon=x.npy"],
    "compare missing buffer": ["compare", "pillars", "--visibility", "sun=missing.npy"],
    "compare bad definition": ["compare", "pillars", "--ao", "x.npy", "--ao-definition", "cos"],
    "user shader without header": ["analyze", "box.toml", "-t", "plain.glsl"],
    "scene name escaping": ["analyze", "escape.toml"],
}


def _folder(tmp_path):
    (tmp_path / "box.toml").write_text(GOOD_SCENE)
    (tmp_path / "escape.toml").write_text(GOOD_SCENE.replace('name = "box"', 'name = "../../x"'))
    (tmp_path / "a-file").write_text("not a folder")
    (tmp_path / "plain.glsl").write_text("float f() { return 1.0; }\n")
    import numpy as np

    np.save(tmp_path / "x.npy", np.ones((4, 4)))
    return tmp_path


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, name):
    folder = _folder(tmp_path)
    before = set(os.listdir(folder))
    done = subprocess.run([str(HYBRID), *CASES[name]], cwd=folder, capture_output=True, text=True, timeout=120, env={**os.environ, "COLUMNS": "200"})
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, (done.returncode, done.stderr[-500:])
    assert len(lines) == 1 and lines[0].startswith("hybrid: error: "), done.stderr
    assert "Traceback" not in done.stderr
    assert set(os.listdir(folder)) == before, "a refused command wrote files"
