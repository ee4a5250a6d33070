"""Headless context creation: backends, and the one error when none works."""

import pytest

from glshade.gpu import context


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_each_backend_reports_its_renderer_and_limits(backend):
    gl = context.create_context(backend)
    try:
        info = gl.info
        assert gl.backend == backend == info["backend"]
        assert info["max_size"] >= 2048 and info["max_vertex_attribs"] >= 16
        assert "3.3" <= info["version"][:3] and info["renderer"]
    finally:
        gl.release()
