"""Shader loading: preprocessing and error mapping without GL, then compiling with GL."""

import re
import shutil

import moderngl
import numpy as np
import pytest

from hybrid.raster.gl import read_texture
from hybrid.raster.shader_loader import (
    LINES_PER_FILE,
    ShaderError,
    load_program,
    map_log,
    preprocess,
    program_stages,
    shader_dir,
)

_LINE_DIRECTIVE = re.compile(r"#line (\d+) (\d+)$")


def _write(folder, files):
    """Write {relative name: text} under folder; return folder."""
    for name, text in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return folder


def _origins(source):
    """Yield (file index, original line, text) for each line after the first #line.

    Follows GLSL 3.30 semantics: ``#line N I`` makes the *next* line number N
    of source string I; N also encodes the file, as ``I * LINES_PER_FILE + line``.
    """
    position = None
    for text in source.splitlines():
        directive = _LINE_DIRECTIVE.match(text)
        if directive:
            number, index = int(directive[1]), int(directive[2])
            assert number // LINES_PER_FILE == index, text
            position = [index, number % LINES_PER_FILE]
        elif position is not None:
            yield position[0], position[1], text
            position[1] += 1


# --- preprocessing, no GL -------------------------------------------------

PROGRAM = """#version 330 core
#ifndef RADIUS
#define RADIUS 2
#endif
#if defined FRAGMENT_SHADER
out float value;
void main() { value = float(RADIUS); }
#endif
"""


def test_version_stays_first_then_stage_macro_then_defines(tmp_path):
    _write(tmp_path, {"p.glsl": PROGRAM})

    lines = preprocess("p", "fragment", {"RADIUS": 5, "SOFT": True}, root=tmp_path).splitlines()

    assert lines[:5] == [
        "#version 330 core",
        "#define FRAGMENT_SHADER",
        "#define RADIUS 5",
        "#define SOFT 1",
        "#line 2 0",
    ]


def test_given_defines_come_before_the_files_defaults_so_they_win(tmp_path):
    _write(tmp_path, {"p.glsl": PROGRAM})

    lines = preprocess("p.glsl", "fragment", {"RADIUS": 5}, root=tmp_path).splitlines()

    assert lines.index("#define RADIUS 5") < lines.index("#ifndef RADIUS")


def test_a_stand_in_is_read_from_its_own_path_in_place_of_the_folders_file(tmp_path):
    _write(tmp_path, {"p.glsl": '#version 330 core\n#include "stub.glsl"\n', "stub.glsl": "float stub_value;\n"})
    mine = _write(tmp_path / "elsewhere", {"mine.glsl": "float my_value;\n"}) / "mine.glsl"

    source = preprocess("p", "vertex", root=tmp_path, stand_ins={"stub.glsl": mine})

    assert "float my_value;" in source and "stub_value" not in source


def test_define_values_become_glsl_literals(tmp_path):
    _write(tmp_path, {"p.glsl": PROGRAM})
    defines = {"ON": True, "OFF": False, "N": 3, "BIAS": 0.5, "TINY": 1e-5, "FLAG": None,
               "MODE": "vec3(1.0)"}

    lines = preprocess("p", "vertex", defines, root=tmp_path).splitlines()

    assert lines[2:9] == ["#define ON 1", "#define OFF 0", "#define N 3", "#define BIAS 0.5",
                          "#define TINY 1e-05", "#define FLAG", "#define MODE vec3(1.0)"]


@pytest.mark.parametrize(
    "defines, error",
    [({"BIAS": float("nan")}, ValueError), ({"BIAS": float("inf")}, ValueError),
     ({"2D": 1}, ValueError), ({"A": "1\n#define B 2"}, ValueError), ({"A": [1]}, TypeError)],
)
def test_bad_defines_are_rejected(tmp_path, defines, error):
    _write(tmp_path, {"p.glsl": PROGRAM})
    with pytest.raises(error):
        preprocess("p", "fragment", defines, root=tmp_path)


def test_unknown_stage_is_rejected(tmp_path):
    _write(tmp_path, {"p.glsl": PROGRAM})
    with pytest.raises(ValueError, match="stage"):
        preprocess("p", "compute", root=tmp_path)


def test_includes_expand_once_with_line_directives_into_the_original_files(tmp_path):
    files = {
        "p.glsl": '#version 330 core\n#include "a.glsl"\nint p3;\n#include "common.glsl"\nint p5;\n',
        "a.glsl": 'int a1;\n#include "sub/b.glsl"\n#include "common.glsl"\nint a4;\n',
        "sub/b.glsl": "int b1;\nint b2;\n",
        "common.glsl": "int c1;\n",
    }
    _write(tmp_path, files)
    # Source-string numbers follow the order in which files are first included.
    table = ["p.glsl", "a.glsl", "sub/b.glsl", "common.glsl"]

    source = preprocess("p", "vertex", root=tmp_path)
    emitted = list(_origins(source))

    for index, line, text in emitted:
        assert files[table[index]].splitlines()[line - 1] == text, (table[index], line)
    # Every declaration appears exactly once, in include order.
    declarations = [text for _, _, text in emitted if text.startswith("int")]
    assert declarations == ["int a1;", "int b1;", "int b2;", "int c1;", "int a4;",
                            "int p3;", "int p5;"]


def test_include_cycle_is_rejected_naming_the_chain(tmp_path):
    _write(tmp_path, {
        "p.glsl": '#version 330 core\n#include "a.glsl"\n',
        "a.glsl": '#include "b.glsl"\n',
        "b.glsl": '#include "a.glsl"\n',
    })
    with pytest.raises(ShaderError, match="include cycle: p.glsl -> a.glsl -> b.glsl -> a.glsl"):
        preprocess("p", "vertex", root=tmp_path)


def test_missing_include_names_the_including_file_and_line(tmp_path):
    _write(tmp_path, {
        "p.glsl": '#version 330 core\n#include "a.glsl"\n',
        "a.glsl": 'int a1;\n\n#include "missing.glsl"\n',
    })
    with pytest.raises(ShaderError) as info:
        preprocess("p", "vertex", root=tmp_path)
    assert str(info.value) == f'a.glsl:3: included file "missing.glsl" not found in {tmp_path}'


def test_missing_program_names_the_file_and_the_folder_searched(tmp_path):
    with pytest.raises(ShaderError) as info:
        preprocess("nowhere", "vertex", root=tmp_path)
    assert str(info.value) == f'shader program "nowhere.glsl" not found in {tmp_path}'


def test_program_without_version_on_line_one_is_rejected(tmp_path):
    _write(tmp_path, {"p.glsl": "// comment first\n#version 330 core\n"})
    with pytest.raises(ShaderError, match=r"p\.glsl:1: .*#version"):
        preprocess("p", "vertex", root=tmp_path)


def test_stages_are_found_by_their_guards_also_in_includes(tmp_path):
    _write(tmp_path, {
        "screen.glsl": '#version 330 core\n#include "vs.glsl"\n#ifdef FRAGMENT_SHADER\n#endif\n',
        "vs.glsl": "#if defined(VERTEX_SHADER)\n#endif\n",
        "full.glsl": "#version 330 core\n#if defined FRAGMENT_SHADER\n"
                     "#elif defined GEOMETRY_SHADER\n#elif defined VERTEX_SHADER\n#endif\n",
    })
    assert program_stages("screen", root=tmp_path) == ("vertex", "fragment")
    assert program_stages("full", root=tmp_path) == ("vertex", "geometry", "fragment")


def test_shader_dir_holds_the_shared_includes():
    assert (shader_dir() / "fullscreen.glsl").is_file()
    assert (shader_dir() / "common.glsl").is_file()


@pytest.mark.parametrize(
    "log, mapped",
    [
        ("0:12(5): error: syntax error", "p.glsl:12:5: error: syntax error"),  # Mesa
        ("1:100003(10): warning: unused", "a.glsl:3:10: warning: unused"),
        # Mesa prints source string 0 for semantic errors; the line number decides.
        ("0:100003(9): error: `x' undeclared", "a.glsl:3:9: error: `x' undeclared"),
        ("ERROR: 1:100003: 'x' : undeclared", "ERROR: a.glsl:3: 'x' : undeclared"),  # Khronos, AMD
        ("1(100003) : error C0000: bad", "a.glsl:3 : error C0000: bad"),  # NVIDIA
        ("7:700003(1): error: elsewhere", "7:700003(1): error: elsewhere"),  # unknown file kept
        ("error: `main' lacks 0:12(5)", "error: `main' lacks 0:12(5)"),  # not at a line start
    ],
)
def test_map_log_points_driver_references_at_original_files(log, mapped):
    assert map_log(log, ["p.glsl", "a.glsl"]) == mapped


def test_map_log_maps_every_line_of_a_log():
    log = "0:12(5): error: first\n1:100002(1): error: second\n"
    assert map_log(log, ["p.glsl", "a.glsl"]) == (
        "p.glsl:12:5: error: first\na.glsl:2:1: error: second\n"
    )


# --- compiling, with GL ---------------------------------------------------

SCREEN_PROGRAM = """#version 330 core
#include "fullscreen.glsl"
#include "common.glsl"
#ifndef VALUE
#define VALUE 0.25
#endif

#if defined FRAGMENT_SHADER
in vec2 v_uv;
out vec2 result;
void main() { result = vec2(saturate(VALUE), v_uv.y); }
#endif
"""


@pytest.fixture
def screen_folder(tmp_path):
    """A shader folder with the real shared includes and a full-screen test program."""
    for include in ("fullscreen.glsl", "common.glsl"):
        shutil.copy(shader_dir() / include, tmp_path / include)
    return _write(tmp_path, {"screen.glsl": SCREEN_PROGRAM})


def _render(ctx, program, size=(2, 4)):
    texture = ctx.texture(size, 2, dtype="f4")
    framebuffer = ctx.framebuffer([texture])
    framebuffer.use()
    ctx.vertex_array(program, []).render(moderngl.TRIANGLES, vertices=3)
    return read_texture(texture)


@pytest.mark.gl
def test_program_compiles_from_a_folder_and_its_defines_override_defaults(gl_ctx, screen_folder):
    default = load_program(gl_ctx, "screen", root=screen_folder)
    overridden = load_program(gl_ctx, "screen", {"VALUE": 0.75}, root=screen_folder)

    assert _render(gl_ctx, default)[..., 0] == pytest.approx(0.25)
    image = _render(gl_ctx, overridden)
    assert image[..., 0] == pytest.approx(0.75)
    # fullscreen.glsl's v_uv runs bottom to top; read_texture puts the top row first.
    np.testing.assert_allclose(image[:, 0, 1], [0.875, 0.625, 0.375, 0.125])


@pytest.mark.gl
def test_programs_are_cached_per_context_name_and_defines(gl_ctx, screen_folder):
    first = load_program(gl_ctx, "screen", {"VALUE": 0.5}, root=screen_folder)
    assert load_program(gl_ctx, "screen.glsl", {"VALUE": 0.5}, root=screen_folder) is first
    assert load_program(gl_ctx, "screen", {"VALUE": 0.6}, root=screen_folder) is not first


HELPERS = """// helpers
float twice(float x) {
    float y = HELPER_VALUE;
    return y * 2.0 HELPER_END
}
"""
BROKEN_PROGRAM = """#version 330 core
#include "helpers.glsl"
#if defined VERTEX_SHADER
void main() { gl_Position = vec4(twice(0.5)); }
#elif defined FRAGMENT_SHADER
out vec4 color;
void main() { color = vec4(PROGRAM_VALUE); }
#endif
"""
# Correct values for the placeholders; each case breaks one of them.
_FIXED = {"HELPER_VALUE": "x", "HELPER_END": ";", "PROGRAM_VALUE": "1.0"}


@pytest.mark.gl
@pytest.mark.parametrize(
    "broken, file, line",
    [
        ({"HELPER_VALUE": "undeclared"}, "helpers.glsl", 3),  # semantic error in an include
        ({"HELPER_END": ""}, "helpers.glsl", 5),  # syntax error in an include: at the `}`
        ({"PROGRAM_VALUE": "undeclared"}, "broken.glsl", 7),  # in the program, after an include
    ],
)
def test_compile_error_names_the_original_file_and_line(gl_ctx, tmp_path, broken, file, line):
    _write(tmp_path, {"helpers.glsl": HELPERS, "broken.glsl": BROKEN_PROGRAM})

    with pytest.raises(ShaderError) as info:
        load_program(gl_ctx, "broken", {**_FIXED, **broken}, root=tmp_path)

    message = str(info.value)
    assert message.startswith("broken.glsl: ") and "\n" not in message
    errors = re.findall(r"(\w+\.glsl):(\d+):\d+: error", message)
    assert errors and set(errors) == {(file, str(line))}, message


@pytest.mark.gl
def test_program_without_a_vertex_stage_is_rejected(gl_ctx, tmp_path):
    _write(tmp_path, {"p.glsl": PROGRAM})
    with pytest.raises(ShaderError, match="p.glsl: .*VERTEX_SHADER"):
        load_program(gl_ctx, "p", root=tmp_path)
