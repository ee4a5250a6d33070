"""Test helpers for projects that render with glshade, registered as a pytest plugin.

Fixtures
--------
glshade_renderer (session)
    One headless :class:`~glshade.renderer.Renderer` for the whole run. Where no GL
    backend works the tests that use it are *skipped with the reason and an install hint*
    — or fail, when the environment variable ``GLSHADE_REQUIRE_GL=1`` is set (CI sets it,
    so a broken GL can never pass as skipped).
glshade_gl (function)
    The same renderer, with ``ctx.error == "GL_NO_ERROR"`` asserted before and after the
    test and the GL state reset.

The backend is ``auto`` unless ``GLSHADE_BACKEND`` names one (``egl`` or ``osmesa``).
"""

from __future__ import annotations

import os

import pytest

from .errors import BackendError

_STATE: dict = {}


def make_renderer(backend: str | None = None):
    """The one place tests make a context: a Renderer, or a skip/fail with the reason."""
    from .renderer import Renderer

    backend = backend or os.environ.get("GLSHADE_BACKEND", "auto")
    try:
        return Renderer(backend)
    except BackendError as exc:
        if os.environ.get("GLSHADE_REQUIRE_GL") == "1":
            pytest.fail(f"GLSHADE_REQUIRE_GL=1 but no GL context: {exc}", pytrace=False)
        pytest.skip(f"no headless OpenGL ({exc})")


@pytest.fixture(scope="session")
def glshade_renderer():
    """A session-wide glshade Renderer (skips with an install hint where GL is missing)."""
    r = make_renderer()
    yield r
    r.release()


@pytest.fixture
def glshade_gl(glshade_renderer):
    """The session renderer, checked for GL errors before and after the test."""
    ctx = glshade_renderer.ctx
    assert ctx.error == "GL_NO_ERROR", "GL error left over before the test"
    yield glshade_renderer
    err = ctx.error
    ctx.disable(ctx.BLEND | ctx.CULL_FACE)
    assert err == "GL_NO_ERROR", f"the test left a GL error: {err}"
