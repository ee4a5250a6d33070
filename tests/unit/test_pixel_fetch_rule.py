"""Where a draw's per-triangle data go by flat varyings and where they are fetched per
pixel: the large-mesh rule of choose_variant (PIXEL_FETCH_VEC4S), from the mesh's
triangles times its per-triangle vec4s (and the flags word)."""

from __future__ import annotations

import pytest

from glshade import Camera, Light, Material, RenderSettings, builtin
from glshade.methods import variant as variant_mod
from glshade.scene import camera as camera_mod

LIGHT = (Light(direction=(-1.0, -1.0, -1.0)),)
FRAME = camera_mod.resolve(Camera(eye=(0.0, 0.0, 3.0)), builtin("sphere").bounds, (64, 64), None)


def _variant(method, triangles, lights=LIGHT, **settings):
    settings.setdefault("size", (64, 64))
    render = RenderSettings(method=method, **settings)
    return variant_mod.choose_variant(
        render, lights, Material(shininess=20), FRAME, triangles=triangles
    )


def _vec4s(method, lights=LIGHT):
    v = _variant(method, 1, lights)
    return -(-v.tri_floats // 4) + bool(v.highlight_cull or v.diffuse_cull)


@pytest.mark.parametrize("method", ["walia-singh", "lee-jen", "flat", "pn-triangles"])
def test_a_large_mesh_fetches_per_pixel_and_a_smaller_one_keeps_the_attributes(method):
    n = _vec4s(method)
    edge = -(-variant_mod.PIXEL_FETCH_VEC4S // n)  # the first count at the threshold
    small, large = _variant(method, edge - 1), _variant(method, edge)
    assert not small.texture
    assert large.texture and not large.vertex_fetch
    assert large.defines["TRI_TEXTURE"] and not large.defines.get("TRI_VERTEX_FETCH")


def test_the_rule_counts_the_flags_word():
    # walia-singh, one specular light: 12 floats (3 vec4s) and the culling flags
    with_flags, without = _vec4s("walia-singh"), 3
    assert with_flags == without + 1
    t = -(-variant_mod.PIXEL_FETCH_VEC4S // with_flags)
    assert t * without < variant_mod.PIXEL_FETCH_VEC4S  # the flags tip it over
    assert _variant("walia-singh", t).texture


def test_nothing_per_triangle_needs_no_texture():
    # phong and gouraud have no per-triangle data: nothing to fetch, whatever the size
    for method in ("phong", "gouraud"):
        assert not _variant(method, 10**8).texture


def test_an_override_or_gpu_controls_keep_their_way():
    big = 10**7
    kept = variant_mod.choose_variant(
        RenderSettings(method="lee-jen", size=(64, 64)),
        LIGHT,
        Material(),
        FRAME,
        triangles=big,
        overrides={"texture": False},
    )
    assert not kept.texture
    gpu = _variant("walia-singh", big, controls="gpu")
    assert gpu.gpu_controls and not gpu.texture


def test_many_samples_keep_the_attributes_longer():
    # at 1024² with MSAA 4 the fragments are 4.2M: the fetch pays from twice that
    n = _vec4s("lee-jen")
    samples = 1024 * 1024 * 4
    edge = -(-variant_mod.PIXEL_FETCH_PER_SAMPLE * samples // n)
    assert edge * n > variant_mod.PIXEL_FETCH_VEC4S
    big = {"size": (1024, 1024), "samples": 4}
    assert not _variant("lee-jen", edge - 1, **big).texture
    assert _variant("lee-jen", edge, **big).texture
    # the same mesh without MSAA is past both thresholds
    assert _variant("lee-jen", edge - 1, size=(1024, 1024), samples=0).texture
