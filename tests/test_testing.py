"""The pytest plugin itself (glshade.testing), run inside pytest with ``pytester``.

The inner runs are in-process and never make a GL context (a second context in this
thread would be a side effect on the session renderer), so "no GL" is simulated by
monkeypatching :func:`glshade.gpu.context.create_context`.
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from glshade.testing import ImageMismatch, assert_image_close, image_uint8

pytest_plugins = ["pytester"]


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch):
    """CI sets GLSHADE_REQUIRE_GL=1; the inner runs choose it themselves."""
    for var in ("GLSHADE_REQUIRE_GL", "GLSHADE_UPDATE_GOLDENS", "GLSHADE_BACKEND"):
        monkeypatch.delenv(var, raising=False)


IMAGES = """
import numpy as np

def ramp(shift=0.0):
    rgba = np.ones((8, 10, 4), dtype=np.float32)
    rgba[..., 0] = np.linspace(0.0, 1.0, 10)[None, :]
    rgba[2, 3, 1] = 1.0 - shift
    return rgba
"""


def test_failing_comparison_writes_three_files_and_names_them(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(
        test_cmp="""
        from images import ramp
        from glshade.testing import assert_image_close

        def test_close():
            assert_image_close(ramp(), ramp(), name="same")

        def test_far():
            assert_image_close(ramp(0.5), ramp(), name="ramp-check")
        """
    )
    result = pytester.runpytest()
    result.assert_outcomes(passed=1, failed=1)
    folder = pytester.path / "glshade-failures"
    files = {kind: folder / f"ramp-check.{kind}.png" for kind in ("actual", "expected", "diff")}
    for path in files.values():
        assert path.is_file(), path
    text = result.stdout.str()
    for path in files.values():
        assert str(path) in text
    assert "1 of 80 pixels (1.250%) differ by more than 1 8-bit steps" in text
    assert "x=3 y=2" in text
    assert not (folder / "same.actual.png").exists()
    # the files hold what was compared: actual differs from expected at (2, 3) only
    actual = np.asarray(Image.open(files["actual"]).convert("RGBA")).astype(int)
    expected = np.asarray(Image.open(files["expected"]).convert("RGBA")).astype(int)
    differs = np.abs(actual - expected).max(axis=2) > 0
    assert np.argwhere(differs).tolist() == [[2, 3]]
    diff = np.asarray(Image.open(files["diff"]).convert("RGBA"))
    assert diff.shape == (8, 10, 4)
    # heat map: the differing pixel is the brightest, the others all the colormap's 0
    lum = diff[..., :3].astype(int).sum(axis=2)
    assert lum[2, 3] == lum.max() and (lum[differs == 0] == lum[0, 0]).all()


def test_tolerances_in_8bit_steps_and_share_of_pixels(tmp_path):
    a = np.zeros((10, 10, 4), dtype=np.uint8)
    a[..., 3] = 255
    b = a.copy()
    b[0, 0, 0] = 2  # one pixel, two steps off
    assert assert_image_close(a, b, tol_8bit=2)["differing"] == 0
    stats = assert_image_close(a, b, tol_8bit=1, max_share=0.01, out_dir=tmp_path)
    assert stats == {"differing": 1, "share": 0.01, "max_diff": 2}
    with pytest.raises(ImageMismatch) as info:
        assert_image_close(a, b, tol_8bit=1, max_share=0.009, out_dir=tmp_path, name="x")
    assert set(info.value.files) == {"actual", "expected", "diff"}
    with pytest.raises(ImageMismatch, match="sizes differ: actual 10x10, expected 9x10"):
        assert_image_close(a, b[:, :9], out_dir=tmp_path, name="size")


def test_float_images_compare_as_their_srgb_png_bytes():
    lin = np.full((2, 2, 4), 0.5, dtype=np.float32)
    lin[..., 3] = 1.0
    u8 = image_uint8(lin)
    assert u8[0, 0].tolist() == [188, 188, 188, 255]  # sRGB(0.5) = 0.7354 -> 188
    assert image_uint8(lin, encoding="linear")[0, 0].tolist() == [128, 128, 128, 255]


GOLDEN_TEST = """
from images import ramp
from glshade.testing import assert_matches_golden

def test_golden():
    assert_matches_golden(ramp(SHIFT), "ramp")

def test_golden_fixture(glshade_golden):
    glshade_golden(ramp(SHIFT), "ramp-fixture", tol_8bit=0)
"""


def test_update_option_writes_goldens_then_compares(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_gold=GOLDEN_TEST.replace("SHIFT", "0.0"))
    missing = pytester.runpytest()
    missing.assert_outcomes(failed=2)
    missing.stdout.fnmatch_lines(["*golden image*ramp.png does not exist*--glshade-update*"])

    written = pytester.runpytest("--glshade-update")
    written.assert_outcomes(passed=2)
    written.stdout.fnmatch_lines(["*glshade: wrote 2 golden image(s)*"])
    golden = pytester.path / "golden" / "ramp.png"
    assert golden.is_file() and (pytester.path / "golden" / "ramp-fixture.png").is_file()
    ns: dict = {}
    exec(IMAGES, ns)
    stored = np.asarray(Image.open(golden).convert("RGBA"))
    assert np.array_equal(stored, image_uint8(ns["ramp"]()))

    pytester.runpytest().assert_outcomes(passed=2)
    pytester.makepyfile(test_gold=GOLDEN_TEST.replace("SHIFT", "0.5"))
    changed = pytester.runpytest()
    changed.assert_outcomes(failed=2)
    assert (pytester.path / "glshade-failures" / "ramp.diff.png").is_file()


NO_GL = """
import pytest
import glshade.gpu.context
from glshade.errors import BackendError

@pytest.fixture(scope="session", autouse=True)
def no_gl():
    mp = pytest.MonkeyPatch()
    def create_context(backend="auto"):
        raise BackendError("simulated: eglInitialize failed (EGL_NOT_INITIALIZED)")
    mp.setattr(glshade.gpu.context, "create_context", create_context)
    yield
    mp.undo()

def test_needs_gl(glshade_renderer):
    raise AssertionError("must not run without GL")

def test_needs_gl_too(glshade_gl):
    raise AssertionError("must not run without GL")
"""


def test_no_gl_skips_with_reason_and_install_hint(pytester):
    pytester.makepyfile(test_nogl=NO_GL)
    result = pytester.runpytest("-rs")
    result.assert_outcomes(skipped=2)
    text = result.stdout.str()
    assert "no headless OpenGL (simulated: eglInitialize failed" in text
    assert "apt-get install libegl1" in text
    assert "GLSHADE_REQUIRE_GL=1" in text


def test_require_gl_turns_the_skip_into_a_failure(pytester, monkeypatch):
    monkeypatch.setenv("GLSHADE_REQUIRE_GL", "1")
    pytester.makepyfile(test_nogl=NO_GL)
    result = pytester.runpytest()
    result.assert_outcomes(errors=2)
    result.stdout.fnmatch_lines(["*GLSHADE_REQUIRE_GL=1 but no GL context: simulated*"])
