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
