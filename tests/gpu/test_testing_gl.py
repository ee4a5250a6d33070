"""The pytest plugin itself (glshade.testing), run inside pytest with ``pytester``.

The inner runs are in-process (the xdist ones in a subprocess) and never make a GL context
(a second context in this thread would be a side effect on the session renderer), so "no
GL" is simulated by monkeypatching :func:`glshade.gpu.context.create_context`.
"""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch):
    """CI sets GLSHADE_REQUIRE_GL=1; the inner runs choose it themselves."""
    for var in ("GLSHADE_REQUIRE_GL", "GLSHADE_UPDATE_GOLDENS", "GLSHADE_BACKEND"):
        monkeypatch.delenv(var, raising=False)


def test_gl_fixture_resets_the_state_a_test_changed(glshade_gl):
    import moderngl

    ctx = glshade_gl.ctx
    ctx.enable(moderngl.BLEND | moderngl.CULL_FACE | moderngl.DEPTH_TEST)
    ctx.wireframe = True
    ctx.blend_func = moderngl.ONE, moderngl.ONE
    from glshade.testing.gl import _reset_state

    _reset_state(ctx)
    assert not ctx.wireframe and ctx.error == "GL_NO_ERROR"
    # what was enabled is off: 0.5 drawn over a 0.25 clear gives 0.75 with (ONE, ONE)
    # blending left on, 0.5 with blending off
    fbo = ctx.simple_framebuffer((2, 2), components=4, dtype="f4")
    # moderngl rebinds the framebuffer bound before, which an earlier render may have
    # released (GL_INVALID_OPERATION); not this test's subject: read and drop it
    _ = ctx.error
    fbo.use()
    fbo.clear(0.25, 0.25, 0.25, 1.0)
    prog = ctx.program(
        vertex_shader="#version 330\nin vec2 p; void main(){gl_Position=vec4(p,0,1);}",
        fragment_shader="#version 330\nout vec4 c; void main(){c=vec4(0.5,0.5,0.5,0.5);}",
    )
    vbo = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], dtype="f4").tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
    vao.render()
    got = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype="f4").reshape(2, 2, 4)
    for obj in (vao, vbo, prog, fbo):
        obj.release()
    assert np.allclose(got[..., 0], 0.5)
