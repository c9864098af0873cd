"""Nothing measured is never silent: where a light has no receivers or an AO has no occluded pixel, the summary says why and what changes it."""

import numpy as np
import pytest

import hybrid
from hybrid.report.ranking import MORE_SAMPLES_CEILING, more_samples_advice, rank

BOX = {
    "name": "box",
    "camera": {"eye": [0.0, 2.0, 5.0], "target": [0.0, 0.0, 0.0], "resolution": [32, 24]},
    "mesh": [{"shape": "box", "name": "block"}, {"shape": "box", "name": "floor", "size": [8.0, 0.1, 8.0], "translate": [0.0, -0.55, 0.0]}],
    "light": [{"name": "sun", "type": "directional", "direction": [0.3, -1.0, 0.2]}],
}


def _scene(camera=None, light=None):
    return {**BOX, "camera": {**BOX["camera"], **(camera or {})}, "light": [light or BOX["light"][0]]}


def _why(scene, technique="shadow_map"):
    """The summary's reason the technique's result was not ranked, and the run's light entry."""
    report = hybrid.analyze(scene, [technique], repeats=0)
    (table,) = rank(report.document)
    (row,) = table.rows
    assert row.value is None  # nothing to rank, and exit status stays a success (no exception)
    return row.why_not, report.document["lights"][0]


@pytest.mark.parametrize(
    "case, scene, words",
    [
        ("far plane", _scene(camera={"far": 1.0}), ("far plane (1", "raise the camera's far")),
        ("behind the camera", _scene(camera={"target": [0.0, 2.0, 10.0]}), ("behind it", "target")),
        ("light from below", _scene(light={"name": "sun", "type": "directional", "direction": [0.0, 1.0, 0.0]}), ("faces away from sun", "shines from behind")),
        ("spot aimed away", _scene(light={"name": "sun", "type": "spot", "position": [0.0, 3.0, 0.0], "target": [0.0, 6.0, 0.0], "fov": 30.0}), ("inside sun's cone", "aim the light")),
    ],
)
def test_a_light_without_receivers_is_explained_in_words_with_the_setting_that_changes_it(gl_ctx, case, scene, words):
    why, light = _why(scene)
    assert light["receivers"] == 0 and "why_no_receivers" in light
    assert why.startswith("no receivers: ") and all(word in why for word in words), (case, why)


def test_a_light_with_receivers_carries_their_count_and_no_reason(gl_ctx):
    report = hybrid.analyze(_scene(), ["shadow_map"], repeats=0)
    light = report.document["lights"][0]
    assert light["receivers"] > 0 and "why_no_receivers" not in light


def test_an_ao_radius_below_every_gap_is_named_against_the_scenes_size(gl_ctx):
    scene = {**_scene(), "effects": ["ambient_occlusion"]}
    report = hybrid.analyze(scene, ["ssao"], options={"ssao": {"radius": 1e-4}}, repeats=0)
    (table,) = rank(report.document)
    (row,) = table.rows
    assert row.value is None and "AO radius 0.0001" in row.why_not and "of the scene's size" in row.why_not


def test_more_samples_advice_past_the_ceiling_says_why_instead_of_a_number():
    assert "about 6x the truth's rays" in more_samples_advice(6.0)
    past = more_samples_advice(247231913.0)
    assert "247" not in past and f"{MORE_SAMPLES_CEILING:g}x" in past and "as good as the truth can tell" in past
    assert more_samples_advice(None) == "" and more_samples_advice(float("inf")) == ""


def test_the_cli_prints_the_reason_under_its_table_with_the_result_key_as_typed(gl_ctx, tmp_path):
    from typer.testing import CliRunner

    from hybrid.cli import app

    (tmp_path / "far.toml").write_text(
        'name = "far"\n[camera]\neye = [0, 2, 5]\ntarget = [0, 0, 0]\nresolution = [32, 24]\nfar = 1.0\n'
        '[[mesh]]\nshape = "box"\n[[light]]\nname = "sun"\ntype = "directional"\ndirection = [0.3, -1, 0.2]\n'
    )
    done = CliRunner().invoke(app, ["analyze", str(tmp_path / "far.toml"), "-t", "shadow_map", "-q", "--out", str(tmp_path / "report")], env={"COLUMNS": "400"})
    assert done.exit_code == 0, done.output
    assert "shadow_map:sun: no receivers: the camera sees no surface" in done.output  # not rich's emoji for ":sun:"
    assert "raise the camera's far" in done.output


def test_an_area_light_with_nothing_between_it_and_the_receivers_has_no_penumbra_and_says_so(gl_ctx):
    scene = {
        "name": "bare-floor",
        "camera": {"eye": [0.0, 3.0, 5.0], "target": [0.0, 0.0, 0.0], "resolution": [32, 24]},
        "mesh": [{"shape": "box", "size": [8.0, 0.1, 8.0]}],
        "light": [{"name": "disk", "type": "area", "shape": "disk", "radius": 0.5, "position": [0.0, 3.0, 0.0], "normal": [0.0, -1.0, 0.0]}],
    }
    why, light = _why(scene, technique="pcss")
    assert light["receivers"] > 0 and why.startswith("no penumbra") and "no caster between it and the receivers" in why
