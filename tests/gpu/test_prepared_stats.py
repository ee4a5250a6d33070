"""Prepared.stats(): the bytes a prepared scene uploaded, checked against the layout the
Staging and corner records document (3 corners x 12-byte positions, plus 12-byte normals
for the methods that interpolate them; one record a triangle plus a spare one), and the
draws' GL objects as the split renderer holds them."""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import pytest

import glshade
from glshade import Light


def _scene(method: str, lights: int = 1, **render):
    mesh = glshade.builtin("sphere", segments=17, rings=5)  # 136 triangles
    scene = glshade.from_mesh(mesh, size=(48, 40), samples=0, method=method)
    scene = replace(scene, lights=tuple(Light(direction=(-1, -0.2 * i, -1)) for i in range(lights)))
    return scene.with_render(**render) if render else scene


@pytest.mark.parametrize(
    ("method", "corner_bytes"), [("phong", 24), ("gouraud", 24), ("walia-singh", 12)]
)
def test_geometry_bytes_are_three_corner_records_a_triangle(glshade_gl, method, corner_bytes):
    with glshade_gl.prepare(_scene(method)) as p:
        s = p.stats()
        (d,) = s.draws
        assert (s.triangles, d.triangles, d.mesh) == (136, 136, "sphere")
        assert d.geometry_bytes == 136 * 3 * corner_bytes
        assert d.bytes_per_triangle["geometry"] == 3 * corner_bytes
        assert d.upload_bytes == d.geometry_bytes + d.staging_bytes == s.upload_bytes
        assert s.upload_bytes_per_triangle == s.upload_bytes / 136


def test_attribute_records_are_one_a_triangle_and_one_spare(glshade_gl):
    with glshade_gl.prepare(_scene("walia-singh")) as p:
        (d,) = p.stats().draws
        record = d.bytes_per_triangle["shading"]
        assert record % 12 == 0  # a whole number of 3-word vertex strides
        assert d.staging_bytes == (136 + 1) * record
        assert (d.texture_path, d.draw_calls, d.controls) == (False, 1, "numpy")


def test_the_texture_path_counts_its_texels_in_whole_rows(glshade_gl):
    with glshade_gl.prepare(_scene("walia-singh", lights=10)) as p:
        (d,) = p.stats().draws
        assert d.texture_path and "texture" in d.bytes_per_triangle
        vec4s = (d.bytes_per_triangle["texture"] - 4) // 16  # RGBA32F texels + R32UI flags
        width = p.draws[0].staging.width
        rows = -(-136 * vec4s // width)
        flag_rows = -(-136 // width)
        assert d.staging_bytes == rows * width * 16 + flag_rows * width * 4
        assert d.draw_calls == 1


def test_stats_agree_with_the_render_info_and_sum_over_meshes(glshade_gl):
    scene = _scene("walia-singh", lights=2)
    two = replace(scene, meshes=(scene.meshes[0], scene.meshes[0]))
    info = glshade_gl.render(two).info["draws"]
    with glshade_gl.prepare(two) as p:
        s = p.stats()
        assert [d.bytes_per_triangle for d in s.draws] == [d["bytes_per_triangle"] for d in info]
        assert [d.culled for d in s.draws] == [d["culled_triangles"] for d in info]
        assert max(s.draws[0].culled["highlight_culled"]) > 0  # culling in play
        assert s.triangles == 272 and s.upload_bytes == 2 * s.draws[0].upload_bytes
    assert p.stats().draws == () and p.stats().triangles == 0  # released


def test_gpu_controls_are_reported_off_numpy(glshade_gl):
    with glshade_gl.prepare(_scene("walia-singh", controls="gpu")) as p:
        assert p.stats().draws[0].controls in ("vertex stage", "per pixel")


def test_a_draw_holds_its_setup_and_releases_every_gl_object_it_made(glshade_gl):
    with glshade_gl.prepare(_scene("walia-singh")) as p:
        d = p.draws[0]
        assert d.staging is d.arrays.staging and d.variant is d.plan.variant
        with pytest.raises(dataclasses.FrozenInstanceError):
            d.prog = None
        objs = d.gl_objects()
        # one vertex array, the corner buffer and the per-triangle records' buffer
        assert sorted(type(o).__name__ for o in objs) == ["Buffer", "Buffer", "VertexArray"]
    assert d.gl_objects() == []
    assert all(type(o.mglo).__name__ == "InvalidObject" for o in objs)
