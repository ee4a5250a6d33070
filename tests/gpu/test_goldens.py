"""Golden images: the GPU render of four small scenes against committed PNGs, and those
PNGs against the float64 numpy oracle (glshade.cpu), so a golden is never just whatever
the renderer produced the day it was written.

Regenerate (after a deliberate change, then look at them and commit):
``pytest tests/gpu/test_goldens.py --glshade-update``.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import glshade
from glshade import cpu
from glshade.imaging.image import to_uint8
from glshade.testing import assert_image_close, assert_matches_golden, image_uint8

GOLDEN = Path(__file__).parent / "golden"
MESHES = {
    "zigzag": lambda: glshade.builtin("zigzag"),
    "sphere136": lambda: glshade.builtin("sphere", segments=17, rings=5),
}
METHODS = ("walia-singh", "phong")
CASES = [(m, k) for m in MESHES for k in METHODS]


def scene(mesh: str, method: str) -> glshade.Scene:
    return glshade.from_mesh(MESHES[mesh](), size=(64, 64), samples=0, method=method)


@pytest.mark.parametrize(("mesh", "method"), CASES)
def test_render_matches_golden(glshade_gl, mesh, method):
    result = glshade_gl.render(scene(mesh, method))
    # goldens are written on Mesa llvmpipe; another GL may round an edge pixel differently
    assert_matches_golden(result, f"{mesh}-{method}", tol_8bit=1, max_share=0.005)


@pytest.mark.parametrize(("mesh", "method"), CASES)
def test_golden_matches_numpy_oracle(mesh, method):
    path = GOLDEN / f"{mesh}-{method}.png"
    assert path.is_file(), f"{path} missing: run pytest tests/gpu/test_goldens.py --glshade-update"
    golden = image_uint8(path)
    assert golden.shape == (64, 64, 4)
    ref = cpu.render(scene(mesh, method))
    expected = to_uint8(ref.color.astype(np.float32))
    # pixel centres within 1e-3 px of an edge may be covered by either triangle
    assert ref.ambiguous.mean() < 0.02
    golden = golden.copy()
    golden[ref.ambiguous] = expected[ref.ambiguous]
    assert_image_close(golden, expected, tol_8bit=1, max_share=0.0, name=f"oracle-{mesh}-{method}")
    # (alpha is compared too, so coverage agrees); and the golden is a shaded surface
    covered = golden[:, :, 3] == 255
    assert 0.2 < covered.mean() < 0.8
    lit = golden[covered, :3].astype(int)
    assert lit.max() - lit.min() > 60


def test_phong_and_walia_singh_goldens_differ_on_the_sphere():
    """The two methods are not the same image (else the goldens could hide a mix-up)."""
    a = image_uint8(GOLDEN / "sphere136-walia-singh.png").astype(int)
    b = image_uint8(GOLDEN / "sphere136-phong.png").astype(int)
    assert np.abs(a - b).max() > 2


def test_repr_png_is_a_png_of_the_render(glshade_gl):
    result = glshade_gl.render(scene("sphere136", "phong").with_render(size=(48, 32)))
    data = result._repr_png_()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "PNG"
        assert im.size == (48, 32)
        pixels = np.asarray(im.convert("RGBA"))
    assert np.array_equal(pixels, to_uint8(result.color))
