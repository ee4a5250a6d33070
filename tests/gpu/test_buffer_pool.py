"""The renderer's buffer pool (glshade.gpu.pool): a released scene's large vertex buffers
are written into by the next prepare, which draws exactly what a renderer with no pool
draws, even from a buffer longer than its data; what the next prepare does not take is
released, and nothing is kept past the renderer."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import glshade
from glshade.gpu import pool as pool_mod


@pytest.fixture
def small_pool(monkeypatch):
    """Pool the small test meshes' buffers too (the rule is the same at any size)."""
    monkeypatch.setattr(pool_mod, "MIN_BYTES", 1)


def _scene(segments: int, method: str = "walia-singh", **render):
    mesh = glshade.builtin("sphere", segments=segments, rings=segments // 2 + 1)
    scene = glshade.from_mesh(mesh, size=(64, 48), samples=0, method=method)
    return scene.with_render(**render) if render else scene


def _buffers(prepared) -> list:
    return [obj for d in prepared.draws for obj in d.gl_objects() if type(obj).__name__ == "Buffer"]


def _fresh(scene, **read) -> np.ndarray:
    """The picture of a renderer that never pooled anything."""
    with glshade.Renderer() as r:
        return r.render(scene, **read).color


def test_the_next_prepare_writes_into_the_released_buffers(small_pool):
    scene = _scene(24)
    with glshade.Renderer() as r:
        with r.prepare(scene) as first:
            kept = {b.glo for b in _buffers(first)}
            r.draw(first)
            before = r.read(first).color
        assert {b.glo for b in r._pool.objects()} == kept  # held, not released
        with r.prepare(scene) as again:
            assert {b.glo for b in _buffers(again)} == kept
            assert len(r._pool) == 0  # taken, none left over
            r.draw(again)
            np.testing.assert_array_equal(r.read(again).color, before)


@pytest.mark.parametrize("method", ["walia-singh", "phong", "lee-jen"])
def test_a_longer_buffer_draws_only_the_new_scene(small_pool, method):
    big, small = _scene(32, method), _scene(26, method)  # 992 and 650 triangles: within 2x
    with glshade.Renderer() as r:
        r.render(big)
        kept = {b.glo: b.size for b in r._pool.objects()}
        with r.prepare(small) as p:
            reused = [b for b in _buffers(p) if b.glo in kept]
            assert reused and all(b.size == kept[b.glo] for b in reused)
            r.draw(p)
            got = r.read(p).color
            uploaded = p.stats().upload_bytes
    # the stale tail of the big sphere's records is never drawn: the fresh picture exactly
    np.testing.assert_array_equal(got, _fresh(small))
    with glshade.Renderer() as fresh, fresh.prepare(small) as q:  # the data, not the buffers
        assert uploaded == q.stats().upload_bytes


def _released(buf) -> bool:
    return type(buf.mglo).__name__ == "InvalidObject"  # moderngl's mark of a released object


def test_buffers_the_next_prepare_cannot_use_are_released(small_pool):
    with glshade.Renderer() as r:
        r.render(_scene(64))  # 4032 triangles
        old = r._pool.objects()
        assert old and not any(map(_released, old))
        with r.prepare(_scene(10)) as p:  # 60 triangles: more than twice smaller, none fits
            assert all(map(_released, old)) and len(r._pool) == 0
            mine = _buffers(p)
        assert r._pool.objects() == mine  # back in the pool: this scene's own only


def test_small_buffers_are_never_kept():
    scene = _scene(17)  # 272 triangles: kilobytes, under MIN_BYTES
    with glshade.Renderer() as r:
        r.render(scene)
        assert len(r._pool) == 0 and r._pool.nbytes == 0


def test_large_buffers_are_kept_at_the_default_threshold():
    scene = _scene(260).with_render(controls="gpu")  # 67 600 triangles
    with glshade.Renderer() as r:
        with r.prepare(scene) as p:
            sizes = sorted(b.size for b in _buffers(p))
        kept = sorted(b.size for b in r._pool.objects())
    # the 84-byte records (5.7 MB) are kept, the 36-byte corner records (2.4 MB) are not
    assert kept == [s for s in sizes if s >= pool_mod.MIN_BYTES]
    assert len(kept) == 1 and len(sizes) == 2


def test_nothing_is_kept_once_the_renderer_is_released(small_pool):
    outer = glshade.Renderer()
    try:
        inner = glshade.Renderer(context=outer.gl)  # a shared context outlives it
        p = inner.prepare(_scene(24))
        mine = _buffers(p)
        inner.release()
        p.release()  # after its renderer: the buffers are released, not kept
        assert mine and all(map(_released, mine)) and len(inner._pool) == 0
    finally:
        outer.release()


def test_the_texture_path_reuses_its_textures_and_draws_the_fresh_picture(small_pool):
    from glshade import Light

    lights = tuple(
        Light(direction=(-1.0, -0.2 * i, -1.0)) for i in range(10)
    )  # past the attributes
    a = replace(_scene(24), lights=lights)
    b = replace(_scene(24), lights=lights[::-1])  # the same sizes, other values
    with glshade.Renderer() as r:
        with r.prepare(a) as p:
            assert p.draws[0].variant.texture
            kept = {t.glo for _, _, texs in p.draws[0].chunks for t in texs}
        assert kept and kept <= {o.glo for o in r._pool.objects()}
        with r.prepare(b) as p:
            assert {t.glo for _, _, texs in p.draws[0].chunks for t in texs} == kept
            r.draw(p)
            got = r.read(p).color
    np.testing.assert_array_equal(got, _fresh(b))
