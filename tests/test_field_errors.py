"""Distance-field error classes (hybrid.compare.field_errors): each cause where a synthetic scene puts it, exclusive, summing with the others to the misclassified share."""

from dataclasses import replace

import numpy as np
import pytest
import trimesh

from hybrid.compare import error_classes as ec, field_errors as fe
from hybrid.scene.model import Mesh
from hybrid.scene.primitives import box, ground
from hybrid.scene.scene_file import scene_from_dict

pytestmark = pytest.mark.gl

SUN = {"name": "sun", "type": "directional", "direction": [-1.0, -1.2, 0.3]}
#: The classes a misclassified receiver may take; with the field's, they are every wrong receiver.
SHARES = ("edge_aliasing", "bias_error", "light_bleeding", "bias_displacement", "field_step_limit", "field_sign", "field_thin_caster", "field_start_offset")


def _scene(meshes, light=SUN, eye=(0.0, 5.0, 6.0)):
    spec = {
        "name": "field-case",
        "camera": {"eye": list(eye), "target": [0.0, 0.5, 0.0], "fov": 45, "resolution": [96, 72], "near": 0.1, "far": 40},
        "mesh": meshes,
        "light": [light],
    }
    return replace(scene_from_dict(spec, source="test"), techniques=("df_shadow",))


def _analyse(scene, **options):
    from hybrid.pipeline.analysis import Settings, analyze, select_techniques

    return analyze(scene, select_techniques(scene, {"df_shadow": options}), settings=Settings(), repeats=0)


def _classes(analysis):
    return analysis.layers["df_shadow:sun.error_class"], analysis.document["results"]["df_shadow:sun"]["metrics"]


def _wrong(classes):
    return np.isin(classes, ec.MISCLASSIFIED)


def test_a_fin_narrower_than_a_cell_loses_its_shadow_and_every_error_is_the_thin_caster_class(gl_ctx):
    """A fin 0.05 wide in cells of 0.25 (grid 32 over 8): the field holds no sample inside it, and its whole shadow is false light."""
    analysis = _analyse(_scene([ground(8.0), box("fin", [0.05, 1.5, 2.0], [0.0, 0.75, 0.0])]), grid=32)
    classes, metrics = _classes(analysis)
    assert analysis.document["results"]["volume.r32"]["metrics"]["cell_size"] == pytest.approx(0.25)
    assert _wrong(classes).sum() > 100 and np.all(classes[_wrong(classes)] == ec.THIN_CASTER)
    assert metrics["field_thin_caster"] == metrics["misclassified"] == metrics["false_light"] > 0.03
    assert metrics["thin_caster_shadowed"] >= metrics["field_thin_caster"]  # the fin's shadow, all of it lost
    thick = _classes(_analyse(_scene([ground(8.0), box("fin", [0.6, 1.5, 2.0], [0.0, 0.75, 0.0])]), grid=32))[1]
    assert thick["field_thin_caster"] == 0.0 and thick["misclassified"] < metrics["misclassified"] / 2  # as thick as 2.4 cells: kept


def test_a_march_of_two_steps_stops_short_of_a_high_caster_and_the_step_limit_class_holds_its_errors(gl_ctx):
    """A slab 3 units up: two steps of at most 8 cells (2 units) never reach it; 64 do."""
    scene = _scene([ground(8.0), box("slab", [1.5, 0.5, 1.5], [0.0, 3.0, 0.0])], {**SUN, "direction": [-0.3, -1.0, 0.2]}, eye=(0.0, 6.0, 7.0))
    short, full = (_analyse(scene, grid=32, steps=steps) for steps in (2, 64))
    (classes, metrics), (after, full_metrics) = _classes(short), _classes(full)
    ended = short.layers["df_shadow:sun.march_end"]
    assert _wrong(classes).sum() > 100 and np.all(classes[_wrong(classes)] == ec.STEP_LIMIT)
    assert np.all(ended[classes == ec.STEP_LIMIT] == fe.OUT_OF_STEPS) and metrics["march_step_limited"] == 1.0
    assert full_metrics["field_step_limit"] == 0.0 and full_metrics["march_step_limited"] == 0.0
    right = np.isin(after[classes == ec.STEP_LIMIT], (ec.LIT, ec.SHADOWED)).mean()
    assert right > 0.8  # more steps mend them; the rest stay wrong for another cause (the start offset, at the shadow's edge)


def _lid(faces):
    """A box 2 x 1 x 2 floating at y = 2 (its bottom at 1.5), with the faces ``faces(mesh)`` picks, as a mesh."""
    scene = _scene([ground(8.0), box("lid", [2.0, 1.0, 2.0], [0.0, 2.0, 0.0])], {**SUN, "direction": [-0.3, -1.0, 0.2]}, eye=(0.0, 6.0, 7.0))
    lid = scene.meshes[1]
    return replace(scene, meshes=(scene.meshes[0], Mesh("lid", lid.vertices, faces(trimesh.Trimesh(lid.vertices, lid.faces, process=False)))))


def test_a_box_turned_inside_out_reads_outside_everywhere_and_its_lost_shadow_is_the_sign_class(gl_ctx):
    closed, inverted = (_analyse(_lid(faces), grid=32) for faces in (lambda m: m.faces, lambda m: m.faces[:, ::-1]))
    (right, right_metrics), (classes, metrics) = _classes(closed), _classes(inverted)
    assert right_metrics["field_sign"] == 0.0
    assert metrics["field_sign"] > 0.05 and metrics["field_sign"] > 0.9 * metrics["misclassified"]  # the shadow gone: the field's inside is the box's outside
    lit, dark = inverted.layers["df_shadow:sun.visibility"] >= 0.5, inverted.layers["truth:sun.visibility"] < 0.5
    assert np.all((lit & dark)[classes == ec.FIELD_SIGN])  # false light: no negative sample in a box the ray crosses


def test_a_box_open_below_errs_as_the_closed_box_does_and_none_of_it_is_called_the_sign(gl_ctx):
    """Not watertight (the scene volume names it), yet its winding number still marks the inside the shadow needs: its few errors are the start offset's and the edges'."""
    closed = _analyse(_lid(lambda m: m.faces), grid=32)
    open_ = _analyse(_lid(lambda m: m.faces[m.face_normals[:, 1] > -0.5]), grid=32)
    assert open_.document["results"]["volume.r32"]["metrics"]["meshes_not_watertight"] == ["lid"]
    (closed_classes, closed_metrics), (classes, metrics) = _classes(closed), _classes(open_)
    assert metrics["field_sign"] == 0.0 and np.array_equal(_wrong(classes), _wrong(closed_classes))
    assert metrics["field_start_offset"] > 0.5 * metrics["misclassified"]


def test_the_classes_are_exclusive_and_sum_to_the_misclassified_share(gl_ctx):
    classes, metrics = _classes(_analyse(_scene([ground(8.0), box("fin", [0.05, 1.5, 2.0], [0.0, 0.75, 0.0]), box("post", [0.6, 1.0, 0.6], [2.0, 0.5, 1.0])]), grid=32))
    assert metrics["field_thin_caster"] > 0 and metrics["field_start_offset"] > 0  # the fin lost, the post's shadow seen from the march's origin
    assert sum(metrics[share] for share in SHARES) == pytest.approx(metrics["misclassified"], abs=1e-12)
    codes = {code: float((classes == code).sum()) / metrics["receivers"] for code in ec.FIELD_METRICS}
    assert all(codes[code] == pytest.approx(metrics[name], abs=1e-12) for code, name in ec.FIELD_METRICS.items())


def test_causes_take_the_first_that_holds_and_only_misclassified_receivers():
    """The rule on made-up layers: step limit, then sign, then a thin caster, then the start offset."""
    shape = (1, 6)
    truth = np.array([[0, 0, 0, 0, 1, 0]], dtype=np.float32)  # the truth shadows all but the fifth
    raster = np.array([[1, 1, 1, 1, 0, 0]], dtype=np.float32)  # lit, lit, lit, lit, dark (false shadow), dark (right)
    layers = dict(
        cell=0.25,
        march_end=np.array([[fe.OUT_OF_STEPS, fe.OUT_OF_STEPS, fe.REACHED, fe.REACHED, fe.ENTERED, fe.REACHED]]),
        march_reach=np.array([[1.0, 5.0, 9.0, 9.0, 1.0, 9.0]]),
        occluder_distance=np.array([[3.0, 3.0, 3.0, 3.0, np.inf, 3.0]]),
        thickness=np.array([[0.1, 0.1, 0.1, 1.0, np.inf, 0.1]]),
        sign_wrong=np.array([[True, True, False, False, False, True]]),
        own_blocked=np.array([[False, False, False, False, True, False]]),
    )
    causes = fe.causes(raster, truth, np.ones(shape, bool), **layers)
    assert causes.tolist() == [[fe.STEP_LIMIT, fe.FIELD_SIGN, fe.THIN_CASTER, fe.START_OFFSET, fe.START_OFFSET, fe.NONE]]
    # out of steps past the occluder is no step limit; a receiver the march gets right has no cause, whatever its layers say


def test_the_analysis_march_is_the_timed_march(gl_ctx):
    """The diagnostics pass runs the same shader with its outputs added: its visibility is the technique's, bit for bit."""
    from hybrid.core.graph import execute, plan
    from hybrid.pipeline.analysis import build_graph, select_techniques
    from hybrid.pipeline.frame import Frame

    scene = _scene([ground(8.0), box("post", [0.6, 1.0, 0.6], [0.0, 0.5, 0.0])])
    graph = build_graph(scene, select_techniques(scene, {"df_shadow": {"grid": 32}}))
    wanted = ["df_shadow:sun.visibility", "df_shadow:sun.march_visibility", "df_shadow:sun.march_end"]
    outputs = execute(plan(list(graph.passes.values()), wanted), Frame(scene), repeats=0).resources
    assert np.array_equal(outputs["df_shadow:sun.visibility"], outputs["df_shadow:sun.march_visibility"])
    assert set(np.unique(outputs["df_shadow:sun.march_end"])) <= {fe.REACHED, fe.ENTERED}  # 64 steps reach the light or a surface here
    assert graph.passes["df_shadow:sun.march"].accounting.value == "analysis"  # never part of the technique's time


def test_the_report_names_the_field_classes(gl_ctx, tmp_path):
    import json

    import hybrid

    scene = _scene([ground(8.0), box("fin", [0.05, 1.5, 2.0], [0.0, 0.75, 0.0])])
    report = hybrid.analyze(scene, ["df_shadow"], options={"df_shadow": {"grid": 32}}, repeats=0)
    report.write(tmp_path)
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert all(name in page for name in ec.FIELD_METRICS.values()) and "caster thinner than a field cell" in page
    written = json.loads((tmp_path / "metrics.json").read_text())["results"]["df_shadow:sun"]["metrics"]
    assert written["field_thin_caster"] == written["misclassified"] > 0
