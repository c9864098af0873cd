"""Real three.js renders: hybrid compare accepts them, and refuses the misregistrations users make of them.

tests/data/threejs/ holds shadow-visibility buffers three.js r187 rendered of pillars at 256x192
(examples/threejs/render.mjs: headless Chromium, WebGL2 on SwiftShader; BasicShadowMap 512,
PCFShadowMap 1024, VSMShadowMap 1024; 16-bit grey PNG, row 0 at the top) and the camera.json of the
`hybrid export` they were rendered from (tests/data/threejs/README.md says how to remake them).
Every fault below is built from a real render, as a user's buffer would carry it, and must be
refused in one line naming it: through hybrid.external.buffers for each render, through the compare
command for the PCF one (three.js's default type; no report left), and through the installed `hybrid`
(exit 2, one line on stderr) for two of them.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid.cli import app
from typer.testing import CliRunner

DATA = Path(__file__).parent / "data" / "threejs"
CAMERA = json.loads((DATA / "camera.json").read_text())
WIDTH, HEIGHT = CAMERA["resolution"]
SIZE = f"{WIDTH}x{HEIGHT}"
RENDERS = ("sun-basic-512.png", "sun-pcf-1024.png", "sun-vsm-1024.png")
HYBRID = Path(sys.executable).with_name("hybrid")

# (fault, transform of the real render, what the one line must say)
FAULTS = [
    ("rolled 1 px in x", lambda v: np.roll(v, 1, axis=1), "moved by -1 px in x and +0 px in y"),
    ("rolled 1 px in x, the other way", lambda v: np.roll(v, -1, axis=1), "moved by +1 px in x and +0 px in y"),
    ("rolled 3 px", lambda v: np.roll(v, (3, -3), axis=(0, 1)), "moved by +3 px in x and -3 px in y"),
    ("mirrored left-right", np.fliplr, "mirrored left-right"),
    ("rows flipped (glReadPixels read bottom-up)", np.flipud, "rows look flipped (row 0 must be the image's top)"),
    ("inverted convention (1 = shadowed)", lambda v: 1.0 - v, "inverted"),
    ("constant, all lit (matrices read as columns draw nothing)", np.ones_like, "every compared pixel is 1 where the truth varies"),
    ("0/255 values (an 8-bit read not divided)", lambda v: np.round(v * 255.0), "they look 8-bit (0-255): divide by 255"),
]
# The fix each refusal must advise, where one fix is right.
FIXES = {
    "rows flipped (glReadPixels read bottom-up)": "flip its rows",
    "inverted convention (1 = shadowed)": "give 1 - value",
    "constant, all lit (matrices read as columns draw nothing)": "Matrix4.fromArray reads column-major",
}
# The 1 px x-rolls were the hard case (check_registration: mean |value - truth| over the compared
# pixels against the best whole-pixel shift's). Rolled by -1 px, the PCF render's shift gained back
# 0.29 of its disagreement and the VSM render's 0.31, which the old SHIFT_GAIN of 0.25 let through:
# their fractions at edges count in that mean. Now shifts are tried on the buffer thresholded at 0.5
# (0.12 and 0.16) and SHIFT_GAIN is 0.7 (no registered buffer gains from a shift at all, ratio >= 1.0).
TWO = ("rolled 1 px in x", "rows flipped (glReadPixels read bottom-up)")  # also through the installed command


def _read(name):
    from hybrid.external.buffers import read_buffer

    return read_buffer(str(DATA / name), (HEIGHT, WIDTH))


def _hybrid(*args, cwd):
    """The installed `hybrid` (its main(): a refusal is one line on stderr and exit 2)."""
    return subprocess.run([str(HYBRID), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=300, env={**os.environ, "COLUMNS": "200"})


@pytest.fixture(scope="module")
def truth(gl_ctx):
    """pillars' ray-traced visibility of the sun at the renders' size, and the pixels compare uses (its receivers)."""
    import hybrid
    from hybrid.compare.error_classes import NOT_RECEIVER

    report = hybrid.compare_buffers("pillars", visibility={"sun": _read(RENDERS[1])}, resolution=(WIDTH, HEIGHT), skip_registration_check=True)
    mask = report.results["external:sun"].layer("error_class") != NOT_RECEIVER
    return report.truths["truth:sun"].layer("visibility").astype(np.float64), mask


def test_the_renders_were_made_from_hybrids_current_export_of_pillars(tmp_path, gl_ctx):
    """If pillars or its camera changes, the renders are stale: remake them (tests/data/threejs/README.md)."""
    done = CliRunner().invoke(app, ["export", "pillars", "--resolution", SIZE, "--out", str(tmp_path / "export")])
    assert done.exit_code == 0, done.output
    now = json.loads((tmp_path / "export" / "camera.json").read_text())
    assert now["resolution"] == CAMERA["resolution"]
    for key in ("view", "projection"):
        assert np.allclose(now[key], CAMERA[key], rtol=0, atol=1e-12), f"camera.json's {key} changed: re-render tests/data/threejs"
    assert [(light["name"], light["direction"]) for light in now["lights"]] == [(light["name"], light["direction"]) for light in CAMERA["lights"]]


@pytest.mark.parametrize("render", RENDERS)
def test_a_real_three_js_render_is_accepted_and_measured(tmp_path, render, gl_ctx):
    done = CliRunner().invoke(app, ["compare", "pillars", "--resolution", SIZE, "--visibility", f"sun={DATA / render}", "--name", "threejs", "--json", "--out", str(tmp_path / "r")])
    assert done.exit_code == 0, (done.output, done.exception)
    metrics = json.loads(done.stdout)["results"]["threejs:sun"]["metrics"]
    assert 0.0 < metrics["misclassified"] < 0.01  # three.js's maps of pillars err on a few edge pixels (0.1-0.3%)


@pytest.mark.parametrize("render", RENDERS)
def test_each_real_render_passes_the_checks_as_it_is(render, truth):
    from hybrid.external.buffers import check_registration

    values = _read(render)
    check_registration(render, values, *truth)
    assert 0.0 <= values.min() and values.max() <= 1.0


@pytest.mark.parametrize("render", RENDERS)
@pytest.mark.parametrize("fault, transform, named", FAULTS, ids=[f[0] for f in FAULTS])
def test_a_misregistered_real_render_is_refused_in_one_line_naming_the_fault(render, fault, transform, named, truth):
    from hybrid.core.errors import HybridError
    from hybrid.external.buffers import check_registration, checked_buffer

    buffer = transform(_read(render))
    with pytest.raises(HybridError) as refused:
        check_registration(render, checked_buffer(buffer, (HEIGHT, WIDTH), render), *truth, lit_at=0.5)
    message = str(refused.value)
    assert named in message and "\n" not in message, (fault, message)
    assert refused.value.fields == ("skip_registration_check",)
    if fault in FIXES:
        assert FIXES[fault] in message, message
    if fault == "mirrored left-right":
        assert "rows look flipped" not in message  # never the wrong fix


@pytest.mark.parametrize("fault, transform, named", FAULTS, ids=[f[0] for f in FAULTS])
def test_compare_refuses_each_misregistration_of_the_pcf_render_leaving_no_report(tmp_path, fault, transform, named):
    """The command in this process: its HybridError is what main() prints as one line and exits 2 with (the next test runs main())."""
    from hybrid.cli import cli_message
    from hybrid.core.errors import HybridError

    np.save(tmp_path / "engine.npy", transform(_read("sun-pcf-1024.png")))
    result = CliRunner().invoke(app, ["compare", "pillars", "--resolution", SIZE, "--visibility", f"sun={tmp_path / 'engine.npy'}", "-q", "--out", str(tmp_path / "report")])
    assert isinstance(result.exception, HybridError), (fault, result.output, result.exception)
    line = cli_message(result.exception)
    assert named in line and "\n" not in line and "--skip-registration-check" in line, (fault, line)
    assert not (tmp_path / "report").exists()


@pytest.mark.parametrize("fault, transform, named", [f for f in FAULTS if f[0] in TWO], ids=TWO)
def test_the_installed_command_exits_2_with_one_line_on_stderr(tmp_path, fault, transform, named):
    np.save(tmp_path / "engine.npy", transform(_read("sun-pcf-1024.png")))
    done = _hybrid("compare", "pillars", "--resolution", SIZE, "--visibility", "sun=engine.npy", "-q", "--out", tmp_path / "report", cwd=tmp_path)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, (fault, done.returncode, done.stderr[-500:])
    assert len(lines) == 1 and lines[0].startswith("hybrid: error: engine.npy: ") and named in lines[0], (fault, done.stderr)
    assert not (tmp_path / "report").exists()


def test_basic_is_binary_and_vsm_is_fractional_on_truly_lit_receivers(truth):
    """For the soft-buffer work: VSM's Chebyshev bound gives fractions where the truth is lit, not only 0 and 1."""
    true_visibility, mask = truth
    lit = mask & (true_visibility >= 0.5)
    assert set(np.unique(_read("sun-basic-512.png"))) <= {0.0, 1.0}
    vsm = _read("sun-vsm-1024.png")
    band = lit & (vsm > 0.05) & (vsm < 0.95)
    assert band.sum() >= 50, band.sum()  # 134 pixels in the committed render
    assert np.ptp(vsm[band]) > 0.5  # a spread of fractions, not one value
    pcf = _read("sun-pcf-1024.png")
    assert np.sum(mask & (pcf > 0.05) & (pcf < 0.95)) >= 50


def test_vsms_darkening_band_is_its_own_class_and_map_where_the_threshold_sees_none(tmp_path, gl_ctx):
    import hybrid
    from hybrid.compare import partial_shadow

    report = hybrid.compare_buffers("pillars", visibility={"sun": str(DATA / "sun-vsm-1024.png")}, resolution=(WIDTH, HEIGHT), name="vsm")
    result = report.results["vsm:sun"]
    assert result.metrics["partial_darkening"] > result.metrics["misclassified"]  # the band the 0.5 threshold calls lit
    assert (result.layer("partial_class") == partial_shadow.PARTIAL_DARKENING).sum() > 0
    report.write(tmp_path / "report")
    assert (tmp_path / "report" / "vsm-sun.partial_class.png").is_file() and (tmp_path / "report" / "vsm-sun.abs_error.png").is_file()
    basic = hybrid.compare_buffers("pillars", visibility={"sun": str(DATA / "sun-basic-512.png")}, resolution=(WIDTH, HEIGHT), name="basic")
    assert basic.results["basic:sun"].metrics["partial_darkening"] == 0.0  # a binary buffer has none
