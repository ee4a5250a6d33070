"""Values the checked limits allowed but the GL refused: RenderErrors naming the value and
the GL's limit, not raw moderngl errors (each failed before its fix)."""

from __future__ import annotations

import pytest

from glshade import RenderError, RenderSettings, Scene, SceneMesh, builtin
from glshade.gpu import limits


def _scene(size=(8, 8), samples=0, method="flat") -> Scene:
    return Scene(
        (SceneMesh(builtin("sphere")),),
        render=RenderSettings(size=size, samples=samples, method=method),
    )


def test_sample_counts_are_powers_of_two_up_to_the_limit():
    assert limits.sample_counts(4) == (0, 1, 2, 4)
    assert limits.sample_counts(8) == (0, 1, 2, 4, 8)
    assert limits.sample_counts(0) == (0,)


@pytest.mark.parametrize("samples", [3, 5])
def test_a_sample_count_the_gl_refuses_is_a_render_error(glshade_gl, samples):
    """samples = 3 passed the old check (3 <= GL_MAX_SAMPLES = 4) and moderngl raised
    'the number of samples is invalid'."""
    top = glshade_gl.limits["max_samples"]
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
    for samples in limits.sample_counts(glshade_gl.limits["max_samples"]):
        res = glshade_gl.render(_scene(samples=samples))
        assert res.mask.any(), samples


def test_a_size_over_the_gl_limits_names_each_limit(glshade_gl):
    top = glshade_gl.limits["max_size"]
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

    glshade_gl._release_target()
    monkeypatch.setattr(type(ctx), "framebuffer", refuse)
    with pytest.raises(RenderError) as info:
        glshade_gl.render(_scene(size=(64, 32), samples=2))
    assert "refused a 64x32 RGBA32F target with 2 samples (0.0 GiB)" in str(info.value)
    assert "INCOMPLETE_ATTACHMENT" in str(info.value)
    monkeypatch.setattr(type(ctx), "framebuffer", real)
    assert glshade_gl.render(_scene(size=(64, 32), samples=2)).mask.any()


def test_texture_chunks_fit_the_height_limit():
    # 48 vec4s a triangle (16 specular lights), rows of 4096, at most 16384 rows
    chunks = limits.texture_chunks(1_500_000, 48, 4096, 16384)
    per = 16384 * 4096 // 48
    assert chunks == [(0, per), (per, 1_500_000)]
    for a, b in chunks:
        assert -(-(b - a) * 48 // 4096) <= 16384
    assert limits.texture_chunks(10, 3, 4, 8) == [(0, 10)]  # 30 texels: 8 rows of 4
    assert limits.texture_chunks(11, 3, 4, 8) == [(0, 10), (10, 11)]
    with pytest.raises(RenderError, match="GL_MAX_TEXTURE_SIZE = 1024"):
        limits.texture_chunks(10, 3, 4096, 1024)


def test_float32_uniform_names_the_uniform():
    assert limits.float32_uniform("u_eye", (1.0, 2.0, 3.0)).dtype.name == "float32"
    with pytest.raises(RenderError, match=r"uniform u_eye = \[1e\+39"):
        limits.float32_uniform("u_eye", (1e39, 0.0, 0.0))
