"""A render that draws once drops its float64 setup arrays before the draw, and its image is
the same as a prepared scene's, which keeps them for its relights and camera moves."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import glshade
from glshade.scene.model import Camera


def _scene():
    mesh = glshade.builtin("sphere", segments=24, rings=12)
    scene = glshade.from_mesh(mesh, size=(48, 48), samples=0, method="walia-singh")
    return replace(scene, camera=Camera(eye=(0.0, 0.4, 3.0)))


def test_render_drops_the_float64_geometry_before_its_draw(glshade_gl, monkeypatch):
    scene = _scene()
    seen = []
    real = type(glshade_gl).draw

    def draw(self, prepared, *a, **k):
        seen.append([(d.geom.count, d.geom.keypoint_rows, d.arrays.cache) for d in prepared.draws])
        return real(self, prepared, *a, **k)

    monkeypatch.setattr(type(glshade_gl), "draw", draw)
    image = glshade_gl.render(scene).color
    ((count, rows, cache),) = seen[0]
    assert count == len(scene.meshes[0].mesh.faces) and rows is None and cache == {}
    seen.clear()
    with glshade_gl.prepare(scene) as p:  # a prepared scene keeps them
        glshade_gl.draw(p)
        kept = glshade_gl.read(p).color
        assert p.draws[0].geom.keypoint_rows is not None
    np.testing.assert_array_equal(image, kept)


def test_render_uploads_with_no_float64_geometry_and_draws_with_no_host_copies(
    glshade_gl, monkeypatch
):
    from glshade.gpu import upload

    scene = _scene().with_render(samples=4)  # the data pass: a second program's vertex array
    outs = "depth,triangle"
    seen = {}
    real_upload, real_draw = upload.upload_draw, type(glshade_gl).draw

    def upload_draw(ctx, limits, plan, arrays, prog, *rest):
        seen["upload"] = (arrays.geom.keypoint_rows, arrays.geom.corners.blocks, arrays.cache)
        return real_upload(ctx, limits, plan, arrays, prog, *rest)

    def draw(self, prepared, *a, **k):
        (d,) = prepared.draws
        records = d.buffers.vertices.records
        assert records is not None
        seen["draw"] = (d.staging.nbytes, d.arrays.corners.nbytes, d.shade.tri, records[1])
        seen["layout"] = d.layout
        return real_draw(self, prepared, *a, **k)

    monkeypatch.setattr(upload, "upload_draw", upload_draw)
    monkeypatch.setattr(type(glshade_gl), "draw", draw)
    once = glshade_gl.render(scene, outputs=outs)
    assert seen["upload"] == (None, {}, {})
    staging_bytes, corner_bytes, tri, staging = seen["draw"]
    assert staging_bytes == corner_bytes == 0 and tri is None
    assert staging.nbytes == 0  # the vertex arrays keep the layout, not the values
    with glshade_gl.prepare(scene, outputs=outs) as p:  # a prepared scene keeps its copies
        assert p.draws[0].staging.nbytes > 0
        assert seen["layout"] == p.draws[0].layout  # the widths stay: the bytes a triangle
        glshade_gl.draw(p)
        kept = glshade_gl.read(p)
    assert once.color.tobytes() == kept.color.tobytes()
    for name in outs.split(","):
        assert once.outputs[name].tobytes() == kept.outputs[name].tobytes(), name


def test_render_drops_the_keypoint_normals_before_the_corner_records(glshade_gl, monkeypatch):
    from glshade.geometry import setup

    scene = _scene()
    seen = []
    real = setup.corner_records

    def corner_records(variant, geom, alloc=None):
        seen.append(geom.keypoint_rows)
        return real(variant, geom, alloc)

    monkeypatch.setattr(setup, "corner_records", corner_records)
    once = glshade_gl.render(scene).color
    with glshade_gl.prepare(scene) as p:
        glshade_gl.draw(p)
        kept = glshade_gl.read(p).color
    assert seen[0] is None and seen[1] is not None  # render, then prepare
    np.testing.assert_array_equal(once, kept)
