"""Values the checked limits allowed but the GL refused: RenderErrors naming the value and
the GL's limit, not raw moderngl errors (each failed before its fix)."""

from __future__ import annotations

from dataclasses import replace

import by_hand as bh
import numpy as np
import pytest

from glshade import Light, Mesh, RenderError, RenderSettings, Scene, SceneMesh, builtin
from glshade.gpu import limits


def _scene(size=(8, 8), samples=0, method="flat") -> Scene:
    return Scene(
        (SceneMesh(builtin("sphere")),),
        render=RenderSettings(size=size, samples=samples, method=method),
    )


@pytest.mark.parametrize("samples", [3, 5])
def test_a_sample_count_the_gl_refuses_is_a_render_error(glshade_gl, samples):
    """samples = 3 passed the old check (3 <= GL_MAX_SAMPLES = 4) and moderngl raised
    'the number of samples is invalid'."""
    top = glshade_gl.limits.max_samples
    if samples > top:  # the same refusal, via the "exceeds" wording
        fragment = f"render.samples = {samples} exceeds"
    else:
        fragment = f"render.samples = {samples} is not a count allowed"
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene(samples=samples))
    assert fragment in str(info.value)
    assert f"limit of {top} MSAA samples (GL_MAX_SAMPLES)" in str(info.value)
    assert "use one of: 0, 1, 2" in str(info.value)


def test_every_allowed_sample_count_renders(glshade_gl):
    """Each count renders the same surface: one large triangle under a point light, whose
    pixels well inside are the pixel-centre shading of samples = 0, whose edge pixels are
    partly covered (alpha strictly between 0 and 1) exactly when multisampling is on, and
    whose alpha sums to the triangle's area in pixels. (A GL may use more samples than
    asked: llvmpipe resolves samples = 1 and 2 in quarters.)"""
    tri = bh.plane_triangle()
    mesh = Mesh(tri, np.array([[0, 1, 2]]))
    light = Light("point", position=(0.5, 0.3, 1.0))

    def scene(samples):
        settings = RenderSettings(method="phong", size=bh.SIZE, samples=samples)
        return Scene((SceneMesh(mesh),), (light,), bh.camera(), settings)

    base = glshade_gl.render(scene(0))
    inner = bh.inside(bh.barycentrics(tri), margin=0.05)
    assert inner.sum() > 300 and base.mask[inner].all()
    for samples in limits.sample_counts(glshade_gl.limits.max_samples):
        res = glshade_gl.render(scene(samples))
        rgb, alpha = res.color[..., :3], res.color[..., 3]
        np.testing.assert_allclose(rgb[inner], base.color[inner, :3], atol=2e-6, err_msg=samples)
        np.testing.assert_array_equal(alpha[inner], 1.0)
        assert ((alpha >= 0) & (alpha <= 1)).all()
        partial = (alpha > 0) & (alpha < 1)
        assert partial.any() == (samples > 0), samples  # 0: one sample at each centre
        covered = alpha.sum()  # about the triangle's area in pixels: 3.4 x 3.2 / 2 world
        assert abs(covered - 5.44 / (bh.EXTENT / bh.SIZE[1]) ** 2) < 0.01 * covered, samples


def test_a_size_over_the_gl_limits_names_each_limit(glshade_gl):
    top = glshade_gl.limits.max_size
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene(size=(top + 1, 4)))
    msg = str(info.value)
    assert f"render.size = [{top + 1}, 4] exceeds this GL's limit of {top}" in msg
    for name in ("GL_MAX_RENDERBUFFER_SIZE", "GL_MAX_TEXTURE_SIZE", "GL_MAX_VIEWPORT_DIMS"):
        assert name in msg


def test_a_target_the_gl_refuses_is_a_render_error(glshade_gl, monkeypatch):
    """A size within every checked limit that the GL still refuses (llvmpipe: a 16384²
    RGBA32F attachment, 'the framebuffer is not complete'): the refusal is simulated here,
    so that a GPU which could allocate 5 GiB does not, and the next render still works."""
    import moderngl

    ctx = glshade_gl.ctx
    real = type(ctx).framebuffer

    def refuse(self, *args, **kwargs):
        raise moderngl.Error("the framebuffer is not complete (INCOMPLETE_ATTACHMENT)")

    glshade_gl._targets.release()
    monkeypatch.setattr(type(ctx), "framebuffer", refuse)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene(size=(64, 32), samples=2))
    assert "refused a 64x32 RGBA32F target with 2 samples (0.0 GiB)" in str(info.value)
    assert "INCOMPLETE_ATTACHMENT" in str(info.value)
    monkeypatch.setattr(type(ctx), "framebuffer", real)
    assert glshade_gl.render(_scene(size=(64, 32), samples=2)).mask.any()


def _many_lights_scene(n: int = 16, method: str = "walia-singh") -> Scene:
    """n specular lights: walia-singh's 12 n floats a triangle (the texture path at 16)."""
    from glshade import Light

    lights = tuple(
        Light("point" if i % 2 else "directional", direction=(-1.0, -0.2 * i, -1.0),
              position=(2.0, 0.3 * i - 2.0, 3.0), intensity=0.1)
        for i in range(n)
    )  # fmt: skip
    return Scene(
        (SceneMesh(builtin("sphere")),),
        lights=lights,
        render=RenderSettings(method=method, size=(48, 48), samples=0),
    )


@pytest.mark.parametrize(("n", "vertex_fetch"), [(16, False), (4, True)])
def test_a_per_triangle_texture_past_the_height_limit_is_split(glshade_gl, n, vertex_fetch):
    """The per-triangle texture's height was never checked against GL_MAX_TEXTURE_SIZE:
    past it (~1.4M triangles with 16 specular lights, 16384 rows of 4096 texels) the GL
    refused the texture and the image was ambient only. With the limit forced to 16 (rows
    of 16 texels: 5 triangles a texture with 16 lights, 21 with 4) the 136 triangles draw
    in 28 (7) chunks and the image is the unsplit one, bit for bit, on both texture paths
    (per pixel at gl_PrimitiveID, per vertex at gl_VertexID); a relight too."""
    from glshade import Light

    overrides = {"texture": True, "vertex_fetch": vertex_fetch}
    scene = _many_lights_scene(n)
    whole = glshade_gl.render(scene, variant_overrides=overrides)
    assert whole.info["draws"][0]["defines"]["TRI_TEXTURE"]
    limits_before = glshade_gl.limits
    try:
        glshade_gl.limits = replace(limits_before, max_texture_size=16)
        with glshade_gl.prepare(scene, variant_overrides=overrides) as prepared:
            d = prepared.draws[0]
            assert d.variant.texture_width == 16
            per = 256 // (3 * n)  # 16x16 texels, 3n vec4s a triangle
            assert [(a, b) for a, b, _ in d.chunks][:2] == [(0, per), (per, 2 * per)]
            assert len(d.chunks) == {16: 28, 4: 7}[n]
            glshade_gl.draw(prepared)
            split = glshade_gl.read(prepared)
            moved = tuple(Light("point", position=(1.0, 2.0 - 0.1 * i, 3.0)) for i in range(n))
            glshade_gl.relight(prepared, (*scene.lights[::2], *moved[1::2]))
            glshade_gl.draw(prepared)
            relit = glshade_gl.read(prepared)
    finally:
        glshade_gl.limits = limits_before
    assert whole.mask.mean() > 0.3
    assert np.array_equal(split.color, whole.color)
    lights = (*scene.lights[::2], *moved[1::2])
    fresh = glshade_gl.render(
        Scene(scene.meshes, lights=lights, render=scene.render), variant_overrides=overrides
    )
    assert np.array_equal(relit.color, fresh.color)


def test_a_lookup_table_wider_than_the_gl_allows_is_a_render_error(glshade_gl):
    settings = RenderSettings(size=(8, 8), samples=0, method="phong", specular_lut=True,
                              lut_size=4096)  # fmt: skip
    scene = Scene((SceneMesh(builtin("sphere")),), render=settings)
    before = glshade_gl.limits
    try:
        glshade_gl.limits = replace(before, max_texture_size=2048)
        with pytest.raises(RenderError, match="lut_size = 4096 exceeds .* = 2048"):
            glshade_gl.render(scene)
    finally:
        glshade_gl.limits = before
    assert glshade_gl.render(scene).mask.any()


def test_a_buffer_the_gl_refuses_is_a_render_error(glshade_gl, monkeypatch):
    """Out of GL memory for a mesh's vertex buffer: a RenderError naming the buffer."""
    import moderngl

    def refuse(self, *args, **kwargs):
        raise moderngl.Error("cannot create buffer")

    monkeypatch.setattr(type(glshade_gl.ctx), "buffer", refuse)
    with pytest.raises(
        RenderError,
        match=r"refused the 0 MiB vertex buffer of 'sphere': cannot create buffer; render fewer",
    ):
        glshade_gl.render(_scene())
