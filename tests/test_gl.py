"""The GL context and image read-back: renderer, row order, a clear error without EGL."""

import moderngl
import numpy as np
import pytest

from hybrid.raster import gl
from hybrid.core.errors import HybridError
from hybrid.raster.gl import GLUnavailableError, create_context, read_texture, renderer_name

# Writes each pixel's window-space y (OpenGL counts rows from the bottom).
_ROW_VERTEX = """#version 330 core
void main() {
    vec2 corner = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
"""
_ROW_FRAGMENT = """#version 330 core
out float row;
void main() { row = gl_FragCoord.y; }
"""


@pytest.mark.gl
def test_context_is_cached_and_reports_a_renderer(gl_ctx):
    assert create_context() is gl_ctx
    assert gl_ctx.version_code >= gl.GL_VERSION
    name = renderer_name(gl_ctx)
    assert isinstance(name, str) and name.strip()


@pytest.mark.gl
def test_read_texture_of_a_render_is_top_row_first(gl_ctx):
    width, height = 4, 3
    texture = gl_ctx.texture((width, height), 1, dtype="f4")
    framebuffer = gl_ctx.framebuffer([texture])
    program = gl_ctx.program(vertex_shader=_ROW_VERTEX, fragment_shader=_ROW_FRAGMENT)
    framebuffer.use()
    gl_ctx.vertex_array(program, []).render(moderngl.TRIANGLES, vertices=3)

    image = read_texture(texture, 1)

    assert image.shape == (height, width, 1) and image.dtype == np.float32
    # Pixel centres have gl_FragCoord.y = row + 0.5, counted from the bottom.
    np.testing.assert_array_equal(image[:, 0, 0], [2.5, 1.5, 0.5])


@pytest.mark.gl
def test_read_texture_flips_written_rows_and_normalizes_bytes(gl_ctx):
    # texture.write takes the bottom row first: rows 0 (bottom), 1, 2 (top).
    rows = np.array([[[0, 0], [0, 0]], [[0, 0], [0, 0]], [[255, 51], [255, 51]]], np.uint8)
    texture = gl_ctx.texture((2, 3), 2, rows.tobytes(), dtype="f1")

    image = read_texture(texture)

    assert image.shape == (3, 2, 2)
    np.testing.assert_allclose(image[0, :, :], [[1.0, 0.2], [1.0, 0.2]])
    np.testing.assert_array_equal(image[1:], 0.0)
    np.testing.assert_allclose(read_texture(texture, 1)[0, :, 0], [1.0, 1.0])


@pytest.mark.gl
def test_read_texture_rejects_more_components_than_the_texture_has(gl_ctx):
    texture = gl_ctx.texture((2, 2), 1, dtype="f4")
    with pytest.raises(ValueError, match="components"):
        read_texture(texture, 3)


def test_missing_egl_raises_one_line_naming_the_packages(monkeypatch):
    def no_egl(**settings):
        raise Exception("libEGL.so.1 not loaded")  # as glcontext reports it

    monkeypatch.setattr(gl, "_contexts", {})
    monkeypatch.setattr(moderngl, "create_standalone_context", no_egl)

    with pytest.raises(GLUnavailableError) as info:
        create_context()

    message = str(info.value)
    assert isinstance(info.value, HybridError)
    assert "libEGL.so.1 not loaded" in message
    assert "libegl1 libgl1-mesa-dri libegl-mesa0" in message
    assert "\n" not in message
