"""hybrid compare: a buffer from a renderer that is not hybrid's gets the comparison a built-in technique gets.

The outside renderer here is a small numpy ray caster (Moeller-Trumbore on
the exported triangles), reading only what ``hybrid export`` writes: the
PLY, the camera matrices and the conventions of camera.json. It shares no
code with hybrid's raster or truth. Its shadows are exact, like the stencil
shadow volumes', so both must misclassify (almost) nothing.
"""

import json

import numpy as np
import pytest
import trimesh
from skimage import io

from hybrid.cli import app
from typer.testing import CliRunner

RESOLUTION = (48, 36)
runner = CliRunner()


def _invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def _first_hits(origins, directions, corners, chunk=24):
    """Distance to the nearest triangle along each ray (inf on a miss): Moeller-Trumbore, vectorised."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    e1, e2 = b - a, c - a
    t_best = np.full(len(origins), np.inf)
    for start in range(0, len(origins), chunk):
        o, d = origins[start : start + chunk, None, :], directions[start : start + chunk, None, :]
        p = np.cross(d, e2)
        det = np.einsum("rtk,tk->rt", p, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            s = o - a
            u = np.einsum("rtk,rtk->rt", s, p) * inv
            q = np.cross(s, e1)
            v = np.einsum("rk,rtk->rt", d[:, 0], q) * inv
            t = np.einsum("tk,rtk->rt", e2, q) * inv
            hit = (np.abs(det) > 1e-12) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6)
        t_best[start : start + chunk] = np.where(hit, t, np.inf).min(axis=1)
    return t_best


def _outside_render(export):
    """Visibility of the sun per pixel, (H, W) uint8, from the exported files alone."""
    camera = json.loads((export / "camera.json").read_text())
    mesh = trimesh.load(export / "scene.ply", process=False)
    corners = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    width, height = camera["resolution"]
    inverse = np.linalg.inv(np.array(camera["projection"]) @ np.array(camera["view"]))
    xs, ys = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)  # row 0 at the top
    ndc = np.stack([xs / width * 2 - 1, 1 - ys / height * 2, np.ones_like(xs), np.ones_like(xs)], axis=-1).reshape(-1, 4)
    far = ndc @ inverse.T
    eye = np.array(camera["eye"])
    directions = far[:, :3] / far[:, 3:] - eye
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    t = _first_hits(np.broadcast_to(eye, directions.shape), directions, corners)
    hit = np.isfinite(t)
    to_sun = -np.array(camera["lights"][0]["direction"])
    to_sun /= np.linalg.norm(to_sun)
    points = eye + directions[hit] * t[hit, None]
    blocked = np.isfinite(_first_hits(points + 1e-4 * to_sun, np.broadcast_to(to_sun, points.shape), corners))
    visibility = np.zeros(len(t))
    visibility[np.flatnonzero(hit)] = ~blocked
    return (visibility.reshape(height, width) * 255).astype(np.uint8)


SIZE = f"{RESOLUTION[0]}x{RESOLUTION[1]}"


@pytest.fixture(scope="module")
def outside(tmp_path_factory, gl_ctx):
    """The outside renderer's visibility of the exported sphere-over-plane, (H, W) uint8."""
    folder = tmp_path_factory.mktemp("outside")
    exported = _invoke("export", "sphere-over-plane", "--resolution", SIZE, "--out", folder / "export")
    assert exported.exit_code == 0, exported.output
    return _outside_render(folder / "export")


def test_an_outside_ray_caster_is_measured_like_the_exact_builtin_technique(tmp_path, outside):
    size = SIZE
    io.imsave(tmp_path / "caster.png", outside, check_contrast=False)
    result = _invoke("compare", "sphere-over-plane", "--resolution", size, "--visibility", f"sun={tmp_path / 'caster.png'}",
                     "--name", "caster", "-t", "shadow_volume", "-q", "--out", tmp_path / "report")  # fmt: skip
    assert result.exit_code == 0, result.output or repr(result.exception)
    results = json.loads((tmp_path / "report" / "metrics.json").read_text())["results"]
    caster, volumes = results["caster:sun"]["metrics"], results["shadow_volume:sun"]["metrics"]
    assert caster["misclassified"] <= 0.005 and volumes["misclassified"] <= 0.005
    assert abs(caster["misclassified"] - volumes["misclassified"]) <= 0.005
    assert results["caster:sun"]["options"]["visibility"] == {"sun": str(tmp_path / "caster.png")}


@pytest.mark.parametrize("transform, named", [(np.flipud, "flipped"), (lambda v: np.roll(v, 2, axis=1), "moved by")])
def test_a_flipped_or_shifted_buffer_is_refused_with_one_line_and_no_report(tmp_path, outside, transform, named):
    np.save(tmp_path / "bad.npy", transform(outside / 255.0))
    result = _invoke("compare", "sphere-over-plane", "--resolution", SIZE, "--visibility", f"sun={tmp_path / 'bad.npy'}", "-q", "--out", tmp_path / "report")
    assert result.exception is not None and named in str(result.exception)
    assert not (tmp_path / "report").exists()


def test_a_buffer_of_another_size_is_refused_naming_both_sizes(tmp_path):
    np.save(tmp_path / "small.npy", np.ones((10, 12)))
    result = _invoke("compare", "sphere-over-plane", "--resolution", "48x36", "--visibility", f"sun={tmp_path / 'small.npy'}", "--out", tmp_path / "r")
    assert "12x10" in str(result.exception) and "48x36" in str(result.exception)


def test_a_users_texel_coordinates_and_map_frustum_give_the_builtins_d(tmp_path, run_techniques):
    """The built-in shadow map's own visibility, texels and frustum, handed in as files, get its very d."""
    import json as json_

    from hybrid.pipeline.analysis import build_graph, select_techniques
    from hybrid.pipeline.frame import Frame
    from hybrid.core.graph import execute, plan
    from hybrid.scene.builtin import builtin_scene
    from dataclasses import replace

    scene = replace(builtin_scene("sphere-over-plane").with_resolution(*RESOLUTION), techniques=("shadow_map",))
    graph = build_graph(scene, select_techniques(scene, {"shadow_map": {"size": 512}}))
    run = execute(plan(list(graph.passes.values()), graph.requested), Frame(scene), repeats=0)
    frustum = run.resources["shadow_map:sun.map"].frusta[0]
    np.save(tmp_path / "v.npy", run.resources["shadow_map:sun.visibility"])
    np.save(tmp_path / "t.npy", run.resources["shadow_map:sun.texel"])
    (tmp_path / "map.json").write_text(json_.dumps({"view": frustum.view.tolist(), "projection": frustum.projection.tolist(), "size": frustum.size}))
    result = _invoke("compare", "sphere-over-plane", "--resolution", SIZE, "--visibility", f"sun={tmp_path / 'v.npy'}",
                     "--texels", f"sun={tmp_path / 't.npy'}", "--shadow-map", f"sun={tmp_path / 'map.json'}", "-q", "--out", tmp_path / "r")  # fmt: skip
    assert result.exit_code == 0, result.output or repr(result.exception)
    external = json.loads((tmp_path / "r" / "metrics.json").read_text())["results"]["external:sun"]["metrics"]
    assert external["d_median"] == run.metrics["shadow_map:sun.sampling_error"]["d_median"]
    assert external["d_measured_median"] == run.metrics["shadow_map:sun.sampling_error"]["d_measured_median"]


# --- registration: the buffers users really get wrong (hybrid.external.buffers) ----------------------


def _synthetic():
    """An asymmetric truth (shadows of different shapes off-centre) and a good buffer of it: right but for 3 pixels at shadow edges (0.17%)."""
    ys, xs = np.mgrid[0:36, 0:48]
    truth = np.ones((36, 48))
    truth[(ys - 9) ** 2 / 16 + (xs - 10) ** 2 / 49 < 1] = 0.0  # an ellipse, upper left
    truth[20:31, 30:36] = 0.0  # a bar, lower right
    truth[5:8, 35:46] = 0.0  # a thin strip, upper right
    edges = np.flatnonzero((np.abs(np.diff(truth, axis=1, prepend=1.0)) > 0).ravel())
    good = truth.copy().ravel()
    wrong = edges[:: len(edges) // 3][:3]
    good[wrong] = 1.0 - good[wrong]
    return good.reshape(truth.shape), truth, np.ones(truth.shape, bool)


def test_a_good_buffer_with_a_few_wrong_edge_pixels_is_accepted():
    from hybrid.external.buffers import check_registration

    good, truth, mask = _synthetic()
    assert np.sum(good != truth) == 3
    check_registration("good.npy", good, truth, mask)


@pytest.mark.parametrize(
    "fault, transform, named",
    [
        ("rolled 1 px in x (or a projection offset by 1 px)", lambda v: np.roll(v, 1, axis=1), "moved by -1 px in x and +0 px in y"),
        ("rolled 3 px", lambda v: np.roll(v, (3, -3), axis=(0, 1)), "moved by +3 px in x and -3 px in y"),
        ("mirrored left-right", np.fliplr, "mirrored left-right"),
        ("rows read bottom-up", np.flipud, "rows look flipped"),
        ("a mirrored projection, then rows flipped as once advised", lambda v: np.flipud(np.fliplr(v)), "turned by 180 degrees"),
        ("matrices read as columns: nothing drawn, all lit", lambda v: np.ones_like(v), "every compared pixel is 1 where the truth varies"),
        ("inverted convention (1 = shadowed)", lambda v: 1.0 - v, "inverted"),
    ],
)
def test_a_misregistered_buffer_is_refused_in_one_line_naming_the_fault_and_its_fix(fault, transform, named):
    from hybrid.core.errors import HybridError
    from hybrid.external.buffers import check_registration

    good, truth, mask = _synthetic()
    with pytest.raises(HybridError) as refused:
        check_registration("engine.npy", transform(good), truth, mask)
    message = str(refused.value)
    assert named in message and "\n" not in message, (fault, message)
    assert refused.value.fields == ("skip_registration_check",)  # the CLI names --skip-registration-check
    if "mirrored" in named or "180" in named:
        assert "rows look flipped" not in message  # never advise the wrong fix


@pytest.mark.parametrize(
    "values, named",
    [
        (np.where(_synthetic()[0] > 0.5, 255.0, 0.0), "they look 8-bit (0-255): divide by 255"),
        (np.where(_synthetic()[0] > 0.5, 65535.0, 0.0), "they look 16-bit (0-65535): divide by 65535"),
        (_synthetic()[0] * 200.0 + 0.5, "outside [0, 1]"),
        (_synthetic()[0] + 0j, "complex128 values"),
        (np.full((36, 48), "1"), "<U1 values"),
    ],
)
def test_values_a_visibility_or_ao_buffer_cannot_hold_are_refused_before_any_metric(values, named):
    from hybrid.core.errors import HybridError
    from hybrid.external.buffers import checked_buffer

    with pytest.raises(HybridError, match=named.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        checked_buffer(values, (36, 48), "engine.npy")
    assert checked_buffer(np.clip(_synthetic()[0], 0, 1), (36, 48), "engine.npy").shape == (36, 48)


def test_the_skip_compares_an_out_of_range_buffer_as_it_is():
    from hybrid.external.buffers import checked_buffer

    values = checked_buffer(_synthetic()[0] * 255.0, (36, 48), "engine.npy", fractions=False)
    assert values.max() == 255.0


def test_a_buffer_one_pixel_off_is_refused_end_to_end_with_exit_2(tmp_path, outside):
    """Through the CLI, on the outside renderer's real buffer: the offset a 0.005 floor once let through."""
    np.save(tmp_path / "off.npy", np.roll(outside / 255.0, 1, axis=1))
    result = _invoke("compare", "sphere-over-plane", "--resolution", SIZE, "--visibility", f"sun={tmp_path / 'off.npy'}", "-q", "--out", tmp_path / "report")
    assert result.exception is not None and "moved by -1 px in x" in str(result.exception)
    assert not (tmp_path / "report").exists()
    np.save(tmp_path / "bytes.npy", outside.astype(np.float64))  # 0/255 as a .npy: refused before the analysis
    result = _invoke("compare", "sphere-over-plane", "--resolution", SIZE, "--visibility", f"sun={tmp_path / 'bytes.npy'}", "-q", "--out", tmp_path / "report")
    assert result.exception is not None and "divide by 255" in str(result.exception)


def test_a_visibility_and_an_ao_buffer_of_one_renderer_are_compared_in_one_run(outside):
    """The README's example: shadows and AO at once (their previews clashed as one producer's 'external.shade')."""
    import hybrid

    ao = np.clip(outside / 255.0 * 0.5 + 0.4, 0.0, 1.0)  # any AO: the run, not its figures, is the point
    report = hybrid.compare_buffers("sphere-over-plane", visibility={"sun": outside / 255.0}, ao=ao, ao_definition="cosine",
                                    resolution=RESOLUTION, skip_registration_check=True)  # fmt: skip
    assert {"external:sun", "external_ao"} <= set(report.results)
    assert report.results["external:sun"].metrics["misclassified"] <= 0.005
    assert report.results["external_ao"].effect == "ambient_occlusion"


def test_compare_writes_beside_analyzes_report_and_prints_its_results_even_quiet_or_as_json(tmp_path, outside, monkeypatch):
    """A command people script: the default --out never replaces another command's report, -q hides progress only, --json as analyze."""
    monkeypatch.chdir(tmp_path)
    np.save("sun.npy", outside / 255.0)
    analyzed = tmp_path / "reports" / "sphere-over-plane"
    analyzed.mkdir(parents=True)
    (analyzed / "metrics.json").write_text("{}")  # another command's report
    quiet = _invoke("compare", "sphere-over-plane", "--resolution", SIZE, "--visibility", "sun=sun.npy", "-q")
    assert quiet.exit_code == 0, quiet.output
    assert "hard shadows: ranked by misclassified" in quiet.stdout and "external:sun" in quiet.stdout
    assert (analyzed / "metrics.json").read_text() == "{}"
    assert (tmp_path / "reports" / "sphere-over-plane-external" / "metrics.json").is_file()
    as_json = _invoke("compare", "sphere-over-plane", "--resolution", SIZE, "--visibility", "sun=sun.npy", "--json", "--out", tmp_path / "j")
    assert as_json.exit_code == 0, as_json.output
    assert json.loads(as_json.stdout)["results"]["external:sun"]["metrics"]["misclassified"] <= 0.005
