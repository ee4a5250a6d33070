"""One-line reprs of RenderResult, Prepared and CompareResult: what they are, no arrays."""

from __future__ import annotations

import numpy as np

import glshade
from glshade.tools.compare import compare


def _scene(method="phong"):
    return glshade.from_mesh(
        glshade.builtin("sphere", segments=17, rings=5), size=(64, 48), samples=0, method=method
    )


def test_render_result_repr_is_one_line_of_its_facts(glshade_gl):
    result = glshade_gl.render(_scene())
    text = repr(result)
    covered = int(np.count_nonzero(result.depth < 1.0))
    assert 0 < covered < 64 * 48
    assert text == (
        f"RenderResult(64x48, method='phong', samples=0, backend={glshade_gl.backend!r}, "
        f"covered={covered}/3072 px)"
    )
    # nothing of the arrays, and the default dataclass repr would be thousands of lines
    assert "array" not in text and "\n" not in text


def test_prepared_repr_counts_triangles_draws_and_lights(glshade_gl):
    with glshade_gl.prepare(_scene("walia-singh")) as prepared:
        text = repr(prepared)
        # the paper's sphere: 17 segments x 5 rings = 136 triangles, one light by default
        assert text.startswith(
            "Prepared(method='walia-singh', 64x48, 136 triangles in 1 draw, 1 light, setup "
        )
        assert text.endswith(" ms)") and "array" not in text
    assert repr(prepared).startswith("Prepared(method='walia-singh', 64x48, released, 1 light")


def test_compare_result_repr_gives_each_rmse_in_8bit_steps(glshade_gl):
    res = compare(_scene(), against="reference", renderer=glshade_gl)
    text = repr(res)
    assert text.startswith("CompareResult(against='reference', rmse/255: flat ")
    for method, stats in res.stats.items():
        assert f"{method} {255 * stats['rmse']:.2f}" in text
    assert "reference 0.00" in text and "\n" not in text and "array" not in text
