"""GLContext.finish waits for the GL with the GIL released (glshade.gpu.nogil): another
Python thread runs while the main thread waits for a long draw, and the draw is complete
when it returns."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from glshade.gpu import context, nogil

# a full-screen triangle whose every pixel loops: a draw that takes the GL a while
_VS = """#version 330
void main() {
    vec2 p = vec2((gl_VertexID & 1) * 4 - 1, (gl_VertexID & 2) * 2 - 1);
    gl_Position = vec4(p, 0.0, 1.0);
}"""
_FS = """#version 330
uniform int u_loops;
out vec4 f;
void main() {
    float x = gl_FragCoord.x * 1e-3;
    for (int i = 0; i < u_loops; i++) x = fract(sin(x) * 43758.5453 + 0.1);
    f = vec4(x, 0.25, 0.5, 1.0);
}"""


def _heavy(gl, loops: int):
    ctx = gl.ctx
    prog = ctx.program(vertex_shader=_VS, fragment_shader=_FS)
    prog["u_loops"].value = loops
    vao = ctx.vertex_array(prog, [])
    fbo = ctx.framebuffer([ctx.renderbuffer((512, 512), 4, dtype="f4")])
    return prog, vao, fbo


def _count(counted: list, started: threading.Event, stop: threading.Event) -> None:
    started.set()
    while not stop.is_set():
        counted[0] += 1


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_finish_lets_another_thread_run_and_waits_for_the_draw(backend):
    gl = context.create_context(backend)
    try:
        assert gl._finish is not None  # found for this backend
        loops = 64
        for _ in range(8):  # grow the draw until the wait is long enough to see
            prog, vao, fbo = _heavy(gl, loops)
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            counted = [0]
            stop = threading.Event()
            started = threading.Event()

            t = threading.Thread(target=_count, args=(counted, started, stop))
            t.start()
            started.wait()
            time.sleep(0.02)  # the thread's own pace, with this one asleep (no GIL)
            c0, t0 = counted[0], time.perf_counter()
            time.sleep(0.05)
            free_rate = (counted[0] - c0) / (time.perf_counter() - t0)
            vao.render(vertices=3)
            before = counted[0]
            t0 = time.perf_counter()
            gl.finish()
            waited = time.perf_counter() - t0
            during = counted[0] - before
            stop.set()
            t.join()
            pixels = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
            for obj in (fbo, vao, prog):
                obj.release()
            if waited > 0.05:
                break
            loops *= 4
        assert waited > 0.05, f"the draw took only {waited:.3f} s at {loops} loops"
        # the other thread ran while this one waited, at a good part of its own pace (with
        # the GIL held, moderngl's finish let it run at 1/20 to 1/60 of it on llvmpipe)
        assert during / waited > 0.1 * free_rate, (during / waited, free_rate)
        # and the draw is done: every pixel written
        assert np.all(pixels.reshape(-1, 4)[:, 1] == np.float32(0.25))
    finally:
        gl.release()


def test_an_unknown_library_leaves_moderngl_finish(monkeypatch):
    monkeypatch.setattr(nogil, "_EGL_NAMES", ("libglshade-no-such-egl.so",))
    assert nogil.finisher("egl") is None
