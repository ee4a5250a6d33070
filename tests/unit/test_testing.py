"""The pytest plugin itself (glshade.testing), run inside pytest with ``pytester``.

The inner runs are in-process (the xdist ones in a subprocess) and never make a GL context
(a second context in this thread would be a side effect on the session renderer), so "no
GL" is simulated by monkeypatching :func:`glshade.gpu.context.create_context`.
"""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest
from helpers import IMAGES, ramp
from PIL import Image

from glshade.errors import SceneError
from glshade.imaging.image import heatmap, to_uint8
from glshade.testing import ImageMismatch, assert_image_close, image_uint8

pytestmark = pytest.mark.usefixtures("clean_testing_env")


def _png(path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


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
    actual = _png(files["actual"]).astype(int)
    expected = _png(files["expected"]).astype(int)
    differs = np.abs(actual - expected).max(axis=2) > 0
    assert np.argwhere(differs).tolist() == [[2, 3]]
    # sRGB(1.0) = 255 against sRGB(0.5) = 188 in green: 67 steps
    assert int(np.abs(actual - expected).max()) == 67


def test_diff_is_a_scaled_heat_map_with_a_colour_bar_marking_the_tolerance(tmp_path):
    a = np.zeros((8, 10, 4), dtype=np.uint8)
    a[..., 3] = 255
    b = a.copy()
    b[2, 3, 0] = 40  # 40 steps off
    b[5, 7, 1] = 10  # 10 steps off
    with pytest.raises(ImageMismatch) as info:
        assert_image_close(a, b, tol_8bit=8, name="bar", out_dir=tmp_path)
    diff = _png(info.value.files["diff"])
    # 8 rows scaled 20 times (to 160 rows), nearest: the heat map of the differences
    s = 20
    values = np.zeros((8, 10))
    values[2, 3], values[5, 7] = 40, 10
    expected_heat = to_uint8(heatmap(values, vmax=40.0))
    heat = diff[: 8 * s, : 10 * s]
    assert np.array_equal(heat[::s, ::s], expected_heat)
    assert np.array_equal(heat, np.repeat(np.repeat(expected_heat, s, 0), s, 1))
    # the colour bar right of the map: the colormap's 0 at its bottom, its top colour at
    # the top, and the white tolerance line at 8/40 of its height
    panel = diff[:, 10 * s :]
    top_colour, zero_colour = expected_heat[2, 3], expected_heat[0, 0]
    is_top = (panel[..., :3] == top_colour[:3]).all(axis=2)
    is_zero = (panel[..., :3] == zero_colour[:3]).all(axis=2)
    cols = np.nonzero(is_top.any(axis=0))[0]  # the bar's columns
    assert cols.size >= 10 and np.array_equal(cols, np.nonzero(is_zero.any(axis=0))[0])
    bar = panel[:, cols]
    bar_top = np.nonzero(is_top[:, cols].all(axis=1))[0].min()
    bar_bottom = np.nonzero(is_zero[:, cols].all(axis=1))[0].max()
    assert bar_top < bar_bottom - 50
    # luminance falls from the top of the bar to its bottom (the colormap is monotone)
    lum = bar[bar_top : bar_bottom + 1, 0, :3].astype(int).sum(axis=1)
    white = (bar[bar_top : bar_bottom + 1, :, :3] == 255).all(axis=(1, 2))
    (line,) = bar_top + np.nonzero(white)[0]  # one white row across the whole bar
    expected_row = bar_bottom - (bar_bottom - bar_top) * 8 / 40
    assert abs(line - expected_row) <= 1.0
    kept = np.delete(lum, [line - bar_top, line - bar_top + 1])  # the line and its shadow
    assert (np.diff(kept) <= 0).all()


def test_passing_again_removes_the_failure_files(pytester):
    pytester.makepyfile(images=IMAGES)
    test = """
        from images import ramp
        from glshade.testing import assert_image_close

        def test_it():
            assert_image_close(ramp(SHIFT), ramp())
        """
    pytester.makepyfile(test_stale=test.replace("SHIFT", "0.5"))
    pytester.runpytest().assert_outcomes(failed=1)
    folder = pytester.path / "glshade-failures"
    # no name: the test's id names the files
    assert sorted(p.name for p in folder.iterdir()) == [
        "summary.html",
        "test_stale.test_it.actual.png",
        "test_stale.test_it.diff.png",
        "test_stale.test_it.expected.png",
    ]
    pytester.makepyfile(test_stale=test.replace("SHIFT", "0.0"))
    pytester.runpytest().assert_outcomes(passed=1)
    assert not folder.exists()  # the three files and the run's summary are gone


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
    for bad, match in (
        ({"tol_8bit": 1.5}, "whole number"),
        ({"max_share": 2}, "share of pixels"),
        ({"ssim": 1.5}, "similarity from -1 to 1"),
    ):
        with pytest.raises(SceneError, match=match):
            assert_image_close(a, a, **bad)


def test_float_images_compare_as_their_srgb_png_bytes():
    lin = np.full((2, 2, 4), 0.5, dtype=np.float32)
    lin[..., 3] = 1.0
    u8 = image_uint8(lin)
    assert u8[0, 0].tolist() == [188, 188, 188, 255]  # sRGB(0.5) = 0.7354 -> 188
    assert image_uint8(lin, encoding="linear")[0, 0].tolist() == [128, 128, 128, 255]


def _gradient(h=48, w=48, shift=0.0):
    y, x = np.mgrid[0:h, 0:w]
    grey = 0.5 + 0.4 * np.sin((x + shift) / 6.0) * np.cos(y / 7.0)
    out = np.ones((h, w, 4))
    out[..., :3] = grey[..., None]
    return (out * 255).round().astype(np.uint8)


def test_ssim_tolerates_a_shifted_gradient_that_8bit_steps_refuse(tmp_path):
    from skimage.metrics import structural_similarity

    a, b = _gradient(), _gradient(shift=0.4)
    with pytest.raises(ImageMismatch):
        assert_image_close(a, b, tol_8bit=1, out_dir=tmp_path, name="steps")
    stats = assert_image_close(a, b, ssim=0.95, out_dir=tmp_path)
    # the score is scikit-image's on the colour (alpha is opaque here)
    direct = structural_similarity(
        a[..., :3].astype(float), b[..., :3].astype(float), channel_axis=2, data_range=255.0
    )
    assert stats["ssim"] == pytest.approx(direct, abs=1e-12) and 0.95 < direct < 1.0
    assert stats["differing"] > 0  # the pixel rule would have failed it
    # colour hidden by alpha 0 counts as black: the same RGB, half transparent, differs
    c = b.copy()
    c[:, 24:, 3] = 0
    with pytest.raises(ImageMismatch, match=r"SSIM 0\.\d+ is below the allowed 0\.9500") as info:
        assert_image_close(a, c, ssim=0.95, out_dir=tmp_path, name="alpha")
    assert info.value.stats["ssim"] < 0.9 and info.value.files["diff"].is_file()
    with pytest.raises(SceneError, match="at least 7x7 pixels"):
        assert_image_close(a[:5, :5], b[:5, :5], ssim=0.9)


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
    missing.stdout.fnmatch_lines(
        ["*golden image*ramp.png does not exist*--glshade-update=missing*"]
    )

    written = pytester.runpytest("--glshade-update")
    written.assert_outcomes(passed=2)
    written.stdout.fnmatch_lines(["glshade: goldens (all): 2 new, 0 changed, 0 unchanged"])
    golden = pytester.path / "golden" / "ramp.png"
    assert golden.is_file() and (pytester.path / "golden" / "ramp-fixture.png").is_file()
    assert np.array_equal(_png(golden), image_uint8(ramp()))

    pytester.runpytest().assert_outcomes(passed=2)
    pytester.makepyfile(test_gold=GOLDEN_TEST.replace("SHIFT", "0.5"))
    changed = pytester.runpytest()
    changed.assert_outcomes(failed=2)
    assert (pytester.path / "glshade-failures" / "ramp.diff.png").is_file()


def test_update_reports_new_changed_and_unchanged_and_keeps_matching_goldens(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(
        test_three="""
        from images import ramp
        from glshade.testing import assert_matches_golden

        def test_a():
            assert_matches_golden(ramp(SHIFT_A), "a")

        def test_b():
            assert_matches_golden(ramp(SHIFT_B), "b", tol_8bit=1)
        """.replace("SHIFT_A", "0.0").replace("SHIFT_B", "0.0")
    )
    pytester.runpytest("--glshade-update").assert_outcomes(passed=2)
    golden_b = pytester.path / "golden" / "b.png"
    before = golden_b.read_bytes()
    # a: 67 steps off -> changed; b: one step off, within tol_8bit=1 -> unchanged, kept;
    # c: new
    pytester.makepyfile(
        test_three="""
        import numpy as np
        from images import ramp
        from glshade.testing import assert_matches_golden, image_uint8

        def test_a():
            assert_matches_golden(ramp(0.5), "a")

        def test_b():
            img = image_uint8(ramp())
            img[0, 0, 2] -= 1
            assert_matches_golden(img, "b", tol_8bit=1)

        def test_c():
            assert_matches_golden(ramp(), "c")
        """
    )
    # the bare option before a path does not take the path as its value
    result = pytester.runpytest("--glshade-update", "test_three.py")
    result.assert_outcomes(passed=3)
    out = result.stdout.str()
    assert "glshade: goldens (all): 1 new, 1 changed, 1 unchanged" in out
    assert re.search(r"new +\S+golden/c\.png", out) and re.search(r"changed +\S+a\.png", out)
    assert golden_b.read_bytes() == before
    assert np.array_equal(_png(pytester.path / "golden" / "a.png"), image_uint8(ramp(0.5)))


def test_update_missing_writes_only_absent_goldens(pytester, monkeypatch):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_gold=GOLDEN_TEST.replace("SHIFT", "0.0"))
    pytester.runpytest("--glshade-update").assert_outcomes(passed=2)
    (pytester.path / "golden" / "ramp.png").unlink()
    pytester.makepyfile(test_gold=GOLDEN_TEST.replace("SHIFT", "0.5"))
    result = pytester.runpytest("--glshade-update=missing")
    # ramp is written anew from the shifted image; ramp-fixture still compares and fails
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(["glshade: goldens (missing): 1 new, 0 changed, 0 unchanged"])
    assert np.array_equal(_png(pytester.path / "golden" / "ramp.png"), image_uint8(ramp(0.5)))
    # the environment variable does the same (an explicit value checked by glshade.env)
    (pytester.path / "golden" / "ramp.png").unlink()
    monkeypatch.setenv("GLSHADE_UPDATE_GOLDENS", "missing")
    pytester.runpytest().assert_outcomes(passed=1, failed=1)
    assert (pytester.path / "golden" / "ramp.png").is_file()


def test_golden_names_default_to_the_test_id(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(
        test_names="""
        import pytest
        from images import ramp
        from glshade.testing import assert_matches_golden

        @pytest.mark.parametrize("shift", [0.0, 0.25], ids=["flat", "a/b c"])
        def test_param(shift):
            assert_matches_golden(ramp(shift))

        class TestGroup:
            def test_twice(self):
                assert_matches_golden(ramp())
                assert_matches_golden(ramp(0.5))

        def test_fixture(glshade_golden):
            glshade_golden(ramp(0.75))
        """
    )
    result = pytester.runpytest("--glshade-update")
    result.assert_outcomes(passed=4)
    names = sorted(p.name for p in (pytester.path / "golden").iterdir())
    assert names == [
        "test_names.TestGroup.test_twice.1.png",
        "test_names.TestGroup.test_twice.png",
        "test_names.test_fixture.png",
        "test_names.test_param[a_b_c].png",
        "test_names.test_param[flat].png",
    ]
    twice = pytester.path / "golden" / "test_names.TestGroup.test_twice.1.png"
    assert np.array_equal(_png(twice), image_uint8(ramp(0.5)))
    pytester.runpytest().assert_outcomes(passed=4)


def test_one_golden_name_in_two_tests_fails_with_both_ids(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(
        test_dup="""
        from images import ramp
        from glshade.testing import assert_matches_golden

        def test_one():
            assert_matches_golden(ramp(), "shared")

        def test_two():
            assert_matches_golden(ramp(0.5), "shared")

        def test_same_test_twice():
            assert_matches_golden(ramp(), "again")
            assert_matches_golden(ramp(), "again")
        """
    )
    result = pytester.runpytest("--glshade-update")
    result.assert_outcomes(passed=1, failed=2)
    result.stdout.fnmatch_lines(
        [
            "*golden image *shared.png is used by two tests: "
            "test_dup.py::test_one and test_dup.py::test_two*",
            "*again.png is checked twice in test_dup.py::test_same_test_twice*",
        ]
    )
    # the first user's golden was written, the second did not overwrite it
    golden = pytester.path / "golden" / "shared.png"
    assert np.array_equal(_png(golden), image_uint8(ramp()))


HTML_TESTS = """
import pytest
from images import ramp
from glshade.testing import ImageMismatch, assert_image_close

def test_red():
    assert_image_close(ramp(0.5), ramp(), name="red")

@pytest.mark.parametrize("k", [1, 2])
def test_param(k):
    assert_image_close(ramp(0.25 * k), ramp())

def test_expected_mismatch():
    with pytest.raises(ImageMismatch):
        assert_image_close(ramp(0.5), ramp(), name="caught")

def test_fine():
    assert_image_close(ramp(), ramp())
"""


def test_html_summary_lists_every_failure_side_by_side(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_html=HTML_TESTS)
    result = pytester.runpytest()
    result.assert_outcomes(passed=2, failed=3)
    page_path = pytester.path / "glshade-failures" / "summary.html"
    result.stdout.fnmatch_lines(
        [f"glshade: 3 image failure(s) in 3 test(s); side by side in {page_path}"]
    )
    page = page_path.read_text()
    for nodeid in ("test_html.py::test_red", "test_html.py::test_param[1]", "test_param[2]"):
        assert f">{nodeid}" in page or nodeid in page
    assert "test_expected_mismatch" not in page and "test_fine" not in page  # passed
    # three embedded images per failure; the first is the actual image itself
    uris = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert len(uris) == 9
    actual = (pytester.path / "glshade-failures" / "red.actual.png").read_bytes()
    assert base64.b64decode(uris[0]) == actual
    custom = pytester.path / "out" / "page.html"
    pytester.runpytest(f"--glshade-summary={custom}").assert_outcomes(passed=2, failed=3)
    assert "test_html.py::test_red" in custom.read_text()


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


def test_update_option_refuses_an_unknown_mode(pytester):
    pytester.makepyfile(test_x="def test_x():\n    pass\n")
    result = pytester.runpytest("--glshade-update=some")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    result.stderr.fnmatch_lines(["*--glshade-update=some is not allowed; use --glshade-update*"])


def test_a_rerun_of_a_test_checks_its_goldens_afresh(pytester):
    # what pytest-rerunfailures does: the same item's protocol run twice
    pytester.makeconftest(
        """
        import pytest
        from _pytest.runner import runtestprotocol

        @pytest.hookimpl(tryfirst=True)
        def pytest_runtest_protocol(item, nextitem):
            item.ihook.pytest_runtest_logstart(nodeid=item.nodeid, location=item.location)
            runtestprotocol(item, nextitem=item, log=False)
            for report in runtestprotocol(item, nextitem=nextitem, log=False):
                item.ihook.pytest_runtest_logreport(report=report)
            return True
        """
    )
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(
        test_rerun="""
        from images import ramp
        from glshade.testing import assert_matches_golden

        def test_it():
            assert_matches_golden(ramp(), "named")
            assert_matches_golden(ramp(0.5))
        """
    )
    result = pytester.runpytest("--glshade-update")
    result.assert_outcomes(passed=1)
    # the second run's unnamed check is the test's first again, not its third
    names = sorted(p.name for p in (pytester.path / "golden").iterdir())
    assert names == ["named.png", "test_rerun.test_it.png"]
