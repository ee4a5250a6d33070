"""Upload arrays formed in the GL buffers themselves (glshade.gpu.mapping.InPlace) on a
software rasterizer: the pictures, outputs and stats are those of the copying upload bit
for bit, the host keeps no alias of the GL's memory, a camera move still rewrites what it
must, and a failure part-way (a refused mapping, lost contents, an exception in the
setup) leaves no buffer mapped or alive."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import glshade
from glshade.errors import RenderError
from glshade.geometry import setup
from glshade.gpu import mapping
from glshade.scene.model import Camera
from glshade.testing.gl import GLObjectTracker

#: 160 000 triangles: both records (84 bytes a triangle) and corners (36) pass MIN_BYTES
SEGMENTS = 400


@pytest.fixture(scope="module")
def sphere():
    return glshade.builtin("sphere", segments=SEGMENTS, rings=SEGMENTS // 2 + 1)


def _scene(mesh, method: str = "walia-singh", controls: str | None = "gpu"):
    scene = glshade.from_mesh(mesh, size=(64, 48), samples=4, method=method)
    scene = replace(scene, camera=Camera(eye=(0.3, 0.5, 2.6)))
    return scene if controls is None else scene.with_render(controls=controls)


class _Spy:
    """Counts the mappings and unmappings, and keeps the buffers mapped."""

    def __init__(self, monkeypatch) -> None:
        self.mapped: list = []
        self.unmapped = 0
        real_map, real_unmap = mapping.BufferMapper.map, mapping.BufferMapper.unmap

        def map_(this, buf, nbytes):
            got = real_map(this, buf, nbytes)
            if got is not None:
                self.mapped.append(buf)
            return got

        def unmap(this, buf):
            self.unmapped += 1
            return real_unmap(this, buf)

        monkeypatch.setattr(mapping.BufferMapper, "map", map_)
        monkeypatch.setattr(mapping.BufferMapper, "unmap", unmap)


def _picture(r, scene, outputs="depth,triangle"):
    with r.prepare(scene, outputs=outputs) as p:
        r.draw(p)
        got = r.read(p)
        stats = replace(p.stats(), setup_seconds=0.0)
        (d,) = p.draws
        held = (d.staging.nbytes, d.arrays.corners.nbytes, d.shade.tri is None)
        return got, stats, held


def _copied(scene, monkeypatch, outputs="depth,triangle"):
    """The picture, outputs and stats of the copying upload (a fresh renderer)."""
    with monkeypatch.context() as m:
        m.setattr(mapping, "IN_PLACE", False)
        with glshade.Renderer() as r:
            return _picture(r, scene, outputs)


@pytest.mark.parametrize(
    ("method", "controls", "formed"),
    [("walia-singh", "gpu", 2), ("phong", None, 1), ("walia-singh", "cpu", 1)],
)
def test_formed_in_place_draws_what_the_copy_draws(sphere, monkeypatch, method, controls, formed):
    scene = _scene(sphere, method, controls)
    want, want_stats, want_held = _copied(scene, monkeypatch)
    spy = _Spy(monkeypatch)
    with glshade.Renderer() as r:
        got, stats, held = _picture(r, scene)
        software = r.limits.software
    assert got.color.tobytes() == want.color.tobytes()
    for name in ("depth", "triangle"):
        assert got.outputs[name].tobytes() == want.outputs[name].tobytes(), name
    assert stats == want_stats  # the same bytes uploaded, the same layout
    if not software:  # a GPU copies its host arrays
        assert spy.mapped == [] and held == want_held
        return
    assert len(spy.mapped) == formed and spy.unmapped == formed
    # corners: the copy keeps none either; records: only numpy's control values stay
    assert held[1] == want_held[1] == 0
    if formed == 2:  # the GPU-controls records too: no host copy, no view of the GL's memory
        assert want_held[0] > 0 and not want_held[2]
        assert held[0] == 0 and held[2]
    else:
        assert held == want_held


def test_a_camera_move_rewrites_the_numpy_records_beside_corners_in_place(sphere, monkeypatch):
    """numpy's control values follow the eye: they stay a host array that the move writes
    and uploads again, while the corners went up in place."""
    scene = _scene(sphere, controls="cpu")
    moved = Camera(eye=(-1.8, 0.9, 1.7))
    want, _, _ = _copied(replace(scene, camera=moved), monkeypatch, outputs="color")
    with glshade.Renderer() as r, r.prepare(scene) as p:
        r.draw(p)
        before = r.read(p).color
        r.set_camera(p, moved)
        r.draw(p)
        after = r.read(p).color
    assert after.tobytes() == want.color.tobytes()
    assert not np.array_equal(before, after)


def test_pooled_buffers_are_mapped_again(sphere, monkeypatch):
    scene = _scene(sphere)
    spy = _Spy(monkeypatch)
    with glshade.Renderer() as r:
        software = r.limits.software
        first, _, _ = _picture(r, scene)
        kept = {b.glo for b in spy.mapped}
        spy.mapped.clear()
        again, _, _ = _picture(r, scene)
    assert again.color.tobytes() == first.color.tobytes()
    assert {b.glo for b in spy.mapped} == kept  # the same buffers, written in place again
    assert len(kept) == (2 if software else 0)  # a GPU copies its host arrays


def _tracked_failure(scene, monkeypatch, expect):
    """Prepare ``scene`` in a fresh renderer expecting ``expect``; return the spy and how
    many GL objects the failed prepare left alive, then check the renderer draws right."""
    spy = _Spy(monkeypatch)
    with glshade.Renderer() as r:
        with GLObjectTracker(r.ctx) as t, pytest.raises(expect) as info:
            r.prepare(scene)
        live = t.live_by_type().get("Buffer", 0)  # the compiled programs stay cached
        monkeypatch.undo()
        got, _, _ = _picture(r, scene)
    return spy, live, info, got


def test_a_setup_failing_after_the_records_were_mapped_leaves_nothing_behind(sphere, monkeypatch):
    scene = _scene(sphere)
    want, _, _ = _copied(scene, monkeypatch)

    def corner_records(variant, geom, alloc=None):
        raise MemoryError("the corner records")

    monkeypatch.setattr(setup, "corner_records", corner_records)
    spy, live, _, got = _tracked_failure(scene, monkeypatch, MemoryError)
    assert spy.unmapped == len(spy.mapped)
    assert all(type(b.mglo).__name__ == "InvalidObject" for b in spy.mapped)  # released
    assert live == 0
    assert got.color.tobytes() == want.color.tobytes()  # and the renderer draws on


def test_contents_lost_while_mapped_is_a_one_line_render_error(sphere, monkeypatch):
    scene = _scene(sphere)
    want, _, _ = _copied(scene, monkeypatch)
    real = mapping.BufferMapper.unmap

    def unmap(this, buf):
        real(this, buf)
        raise RenderError("the GL lost a vertex buffer's contents while it was written")

    spy = _Spy(monkeypatch)
    monkeypatch.setattr(mapping.BufferMapper, "unmap", unmap)
    with glshade.Renderer() as r:
        if not r.limits.software:  # nothing is mapped on a GPU: the prepare just works
            with r.prepare(scene) as p:
                assert spy.mapped == [] and p.draws
            return
    _, live, info, got = _tracked_failure(scene, monkeypatch, RenderError)
    assert "\n" not in str(info.value) and "lost" in str(info.value)
    assert spy.mapped and all(type(b.mglo).__name__ == "InvalidObject" for b in spy.mapped)
    assert live == 0
    assert got.color.tobytes() == want.color.tobytes()


@pytest.mark.parametrize("how", ["refused", "no functions"])
def test_without_a_mapping_the_arrays_are_copied(sphere, monkeypatch, how):
    scene = _scene(sphere)
    want, want_stats, want_held = _copied(scene, monkeypatch)
    if how == "refused":  # glMapBufferRange returned NULL: that array is a host one
        monkeypatch.setattr(mapping.BufferMapper, "map", lambda self, buf, nbytes: None)
    else:  # no glMapBufferRange to be found
        monkeypatch.setattr(mapping, "mapper", lambda backend: None)
    with glshade.Renderer() as r, GLObjectTracker(r.ctx) as t:
        got, stats, held = _picture(r, scene)
        r._pool.clear()
        assert t.live_by_type().get("Buffer", 0) == 0  # no refused buffer kept
    assert got.color.tobytes() == want.color.tobytes()
    assert stats == want_stats and held == want_held


def test_the_mapper_maps_what_it_is_asked_and_refuses_past_the_buffer(glshade_gl):
    ctx = glshade_gl.ctx
    found = mapping.mapper(glshade_gl.backend)
    assert found is not None  # EGL and OSMesa both export glMapBufferRange
    buf = ctx.buffer(np.arange(16, dtype=np.float32))
    try:
        assert found.map(buf, buf.size + 4) is None and found.map(buf, 0) is None
        raw = found.map(buf, 32)
        assert raw is not None and raw.nbytes == 32
        seen = raw.view(np.float32).copy()  # the buffer's own values
        raw.view(np.float32)[:] = -1.0
        found.unmap(buf)
        got = np.frombuffer(buf.read(), np.float32)
    finally:
        buf.release()
    np.testing.assert_array_equal(seen, np.arange(8, dtype=np.float32))
    np.testing.assert_array_equal(got, np.r_[np.full(8, -1.0), np.arange(8, 16)].astype(np.float32))


def test_huge_pages_are_asked_for_the_aligned_inside_of_a_mapped_range(monkeypatch):
    calls = []
    monkeypatch.setattr(mapping, "_madvise", lambda *a: calls.append(a) or 0)
    mib = 1 << 20
    mapping._huge_pages(3 * mib + 5, 10 * mib)  # [3 MiB + 5, 13 MiB + 5)
    mapping._huge_pages(3 * mib, 2 * mib)  # no whole 2 MiB page inside [3, 5) MiB
    assert calls == [(4 * mib, 8 * mib, 14)]  # MADV_HUGEPAGE over [4, 12) MiB
