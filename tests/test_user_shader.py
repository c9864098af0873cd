"""Techniques from a user's GLSL file: registered by path, options from the header, compared like built-ins."""

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from conftest import traced_ao_definitions
import pytest

from hybrid.core.errors import HybridError
from hybrid.pipeline.analysis import build_graph, select_techniques
from hybrid.scene.builtin import builtin_scene
from hybrid.techniques import TECHNIQUES, resolve

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TENT = EXAMPLES / "user-shadow" / "tent_pcf.glsl"
CONE = EXAMPLES / "user-ao" / "normal_cone_ao.glsl"


def test_the_header_declares_name_options_and_their_defaults():
    name = resolve([str(TENT)])[0]
    cls = TECHNIQUES[name]
    assert name == "tent_pcf" and "width" in cls.option_names() and cls().options.width == 3
    assert "size" in cls.option_names()  # the shadow-map family's options come with it


def test_a_one_texel_tent_is_exactly_the_unfiltered_shadow_map(run_techniques):
    resolve([str(TENT)])
    layers = run_techniques("pillars", (96, 72), {"tent_pcf": {"width": 1, "size": 512}, "shadow_map": {"size": 512}}).layers
    np.testing.assert_array_equal(layers["tent_pcf:sun.visibility"], layers["shadow_map:sun.visibility"])


def test_a_user_ao_is_compared_with_the_truth_of_the_definition_it_declares():
    name = resolve([str(CONE)])[0]
    scene = replace(builtin_scene("corner-room").with_resolution(32, 24), techniques=(name,))
    graph = build_graph(scene, select_techniques(scene))
    assert "truth.ao.cosine" in traced_ao_definitions(graph) and f"{name}.compare" in graph.passes


def test_a_compile_error_names_the_users_file_and_line(run_techniques, tmp_path):
    shader = tmp_path / "broken_filter.glsl"
    shader.write_text("// hybrid: shadow\n\nfloat user_visibility(vec2 tile, vec2 texel, float depth, vec3 p, vec3 n, vec3 l) {\n    return nothing_here;\n}\n")
    name = resolve([str(shader)])[0]
    with pytest.raises(HybridError, match=r"broken_filter\.glsl:4"):
        run_techniques("sphere-over-plane", (32, 24), {name: {}})


@pytest.mark.parametrize(
    "body, named",
    [
        ("// hybrid: shadow\nfloat other(vec2 t) { return 1.0; }\n", r"defines no `float user_visibility\(vec2, vec2, float, vec3, vec3, vec3\)`"),
        ("// hybrid: shadow\n// float user_visibility(vec2 tile, vec2 texel, float depth, vec3 p, vec3 n, vec3 l) {\n", "defines no"),  # a comment is no code
        ("// hybrid: shadow\nfloat user_visibility(vec2 tile, vec2 texel) { return 1.0; }\n", r"user_visibility takes \(vec2, vec2\)"),
        ("// hybrid: ao\nfloat other(ivec2 pixel) { return 1.0; }\n", r"defines no `float user_ao\(ivec2\)`"),
    ],
)
def test_a_file_without_its_entry_point_is_refused_naming_the_users_file_not_hybrids_shader(tmp_path, body, named):
    shader = tmp_path / "mine.glsl"
    shader.write_text(body)
    with pytest.raises(HybridError, match=named) as error:
        resolve([str(shader)])
    assert str(error.value).startswith(str(shader)) and "shadow_lookup" not in str(error.value) and "user_ao.glsl" not in str(error.value)


def test_a_user_shader_run_leaves_no_folder_in_the_temp_directory(tmp_path):
    temp = tmp_path / "tmp"
    temp.mkdir()
    command = [str(Path(sys.executable).with_name("hybrid")), "analyze", "sphere-over-plane", "--resolution", "32x24", "-t", str(TENT), "-t", str(CONE), "--repeats", "0", "-q", "--out", str(tmp_path / "r")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, env={**os.environ, "TMPDIR": str(temp)})
    assert done.returncode == 0, done.stderr[-500:]
    assert not os.listdir(temp)


@pytest.mark.parametrize(
    "header, named",
    [
        ("// name: x\nfloat f() { return 1.0; }\n", "hybrid: shadow"),
        ("// hybrid: shadow\n// option: width integer 3\n", "expected `// option: NAME int|float|bool"),
        ("// hybrid: shadow\n// option: width int three\n", "'three' is not a int"),
        ("// hybrid: ao\n// definition: cos\n", "definition"),
    ],
)
def test_a_bad_header_is_one_line_naming_the_file(tmp_path, header, named):
    shader = tmp_path / "bad.glsl"
    shader.write_text(header)
    with pytest.raises(HybridError, match=named) as error:
        resolve([str(shader)])
        TECHNIQUES["bad"]().definition()  # an AO definition is read when the technique is built
    assert str(shader) in str(error.value) or "bad.glsl" in str(error.value)
