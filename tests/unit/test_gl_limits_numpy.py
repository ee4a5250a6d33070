"""Values the checked limits allowed but the GL refused: RenderErrors naming the value and
the GL's limit, not raw moderngl errors (each failed before its fix)."""

from __future__ import annotations

import pytest

from glshade import RenderError
from glshade.gpu import limits


def test_sample_counts_are_powers_of_two_up_to_the_limit():
    assert limits.sample_counts(4) == (0, 1, 2, 4)
    assert limits.sample_counts(8) == (0, 1, 2, 4, 8)
    assert limits.sample_counts(0) == (0,)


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
