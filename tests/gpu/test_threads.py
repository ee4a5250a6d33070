"""The Python API from threads, and after release (each failed before its fix: raw
moderngl errors from a second thread, AttributeError after release)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import glshade
from glshade import Light, RenderError, RenderSettings, Scene, SceneMesh, builtin
from glshade.gpu import defaults as defaults_mod
from glshade.gpu.threads import Owner, PerThread


def _scene(method: str = "walia-singh") -> Scene:
    return Scene(
        (SceneMesh(builtin("sphere")),),
        lights=(Light("point", position=(2.0, 2.0, 3.0)),),
        render=RenderSettings(method=method, size=(24, 24), samples=0),
    )


def _in_thread(fn):
    """Run fn() on a new thread; return its result or re-raise its exception here."""
    out: dict = {}

    def run():
        try:
            out["value"] = fn()
        except BaseException as exc:  # handed back to the test's thread
            out["error"] = exc

    t = threading.Thread(target=run)
    t.start()
    t.join(timeout=120)
    assert not t.is_alive(), "the thread did not finish"
    if "error" in out:
        raise out["error"]
    return out.get("value")


def test_glshade_render_works_from_many_threads_at_once(glshade_gl):
    """glshade.render keeps one renderer per thread: four threads rendering at once all
    get the image of the main thread (bit-identical); before, they shared one context and
    failed with 'cannot create buffer'."""
    expected = glshade_gl.render(_scene()).color
    results: list = [None] * 4
    errors: list = []
    barrier = threading.Barrier(4)

    def work(i: int) -> None:
        try:
            barrier.wait(timeout=60)
            for _ in range(3):
                results[i] = glshade.render(_scene()).color
            defaults_mod.release_default()  # this thread's renderer, in this thread
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors, errors
    for color in results:
        assert np.array_equal(color, expected)


def _renderer_calls(r, prepared):
    """Each drawing call of a Renderer, ready to make: render, prepare, draw, read, relight."""
    return (
        lambda: r.render(_scene()),
        lambda: r.prepare(_scene()),
        lambda: r.draw(prepared),
        lambda: r.read(prepared),
        lambda: r.relight(prepared, (Light("point", position=(1.0, 2.0, 3.0)),)),
    )


def test_a_renderer_used_from_another_thread_says_what_to_do(glshade_gl):
    r = glshade.Renderer()
    try:
        prepared = r.prepare(_scene())
        for call in (*_renderer_calls(r, prepared), r.release, prepared.release):
            with pytest.raises(RenderError) as info:
                _in_thread(call)
            assert "belongs to the thread that made it" in str(info.value)
            assert "make one Renderer per thread" in str(info.value)
        r.draw(prepared)  # still fine in its own thread
        assert r.read(prepared).mask.any()
        prepared.release()
    finally:
        r.release()


def test_calls_after_release_are_render_errors(glshade_gl):
    r = glshade.Renderer()
    prepared = r.prepare(_scene())
    r.release()
    for call in _renderer_calls(r, prepared):
        with pytest.raises(RenderError, match="this Renderer was released"):
            call()
    prepared.release()  # its GL objects went with the context: nothing left to free
    r.release()  # twice is fine
    assert prepared.draws == []


def test_owner_and_per_thread():
    owner = Owner()
    owner.check()
    with pytest.raises(RenderError, match="belongs to the thread that made it"):
        _in_thread(owner.check)

    class Thing:
        released = False

        def __init__(self, key):
            self.key = key

        def release(self):
            self.released = True

    per = PerThread(Thing, lambda obj, key: obj.key != key)
    a = per.get("egl")
    assert per.get("egl") is a
    b = per.get("osmesa")
    assert b is not a and a.released
    other = _in_thread(lambda: per.get("osmesa"))
    assert other is not b
