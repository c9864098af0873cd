"""Shared fixtures: the GL context, skipped with the reason where there is none."""

import pytest

from hybrid.gl import GLUnavailableError, create_context


@pytest.fixture(scope="session")
def gl_ctx():
    """The process's headless OpenGL context; skips the test where EGL or GL is missing."""
    try:
        return create_context()
    except GLUnavailableError as exc:
        pytest.skip(str(exc))
