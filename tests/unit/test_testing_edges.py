"""The test plugin's edges: failures that point at the test, goldens no test uses,
``ssim=`` without scikit-image, unreadable goldens, and a summary that removes only its
own page. Run inside pytest with ``pytester`` (in-process, no GL context)."""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from helpers import IMAGES, ramp
from PIL import Image

from glshade.testing import image_uint8

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[2]


pytestmark = pytest.mark.usefixtures("clean_testing_env")


TWO = """
from images import ramp
from glshade.testing import assert_matches_golden

def test_a():
    assert_matches_golden(ramp(), "a")

def test_b():
    assert_matches_golden(ramp(), "b")
"""


def test_a_failing_golden_shows_the_tests_line_not_the_plugins_source(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_gold=TWO)
    pytester.runpytest("--glshade-update").assert_outcomes(passed=2)
    pytester.makepyfile(
        test_gold=TWO.replace('ramp(), "a"', 'ramp(0.5), "a"').replace(
            "def test_b",
            "def test_fixture(glshade_golden):\n"
            "    glshade_golden(ramp(0.5), 'b')\n\ndef _unused_b",
        )
    )
    result = pytester.runpytest()
    result.assert_outcomes(failed=2)
    text = result.stdout.str()
    result.stdout.fnmatch_lines(['>*assert_matches_golden(ramp(0.5), "a")*'])
    result.stdout.fnmatch_lines([">*glshade_golden(ramp(0.5), 'b')*"])
    assert "differ by more than 1 8-bit steps" in text  # the message stays
    for frame in ("glshade/testing/golden.py", "glshade/testing/images.py", "def _fail"):
        assert frame not in text, frame


def test_goldens_no_test_used_are_listed_and_removed_by_update(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_gold=TWO)
    pytester.runpytest("--glshade-update").assert_outcomes(passed=2)
    b = pytester.path / "golden" / "b.png"
    pytester.makepyfile(test_gold=TWO.split("def test_b")[0])  # test_b is gone
    result = pytester.runpytest()
    result.assert_outcomes(passed=1)
    result.stdout.fnmatch_lines(
        [
            "glshade: 1 golden(s) no test used (`pytest --glshade-update` removes them):",
            f"  unused  {b}",
        ]  # fmt: skip
    )
    assert b.is_file()  # listed, not touched
    # a partial run cannot know: nothing listed
    partial = pytester.runpytest("-k", "test_a")
    assert "no test used" not in partial.stdout.str()
    removed = pytester.runpytest("--glshade-update")
    removed.stdout.fnmatch_lines(["glshade: removed 1 golden(s) no test used:", f"  unused  {b}"])
    assert not b.exists() and (pytester.path / "golden" / "a.png").is_file()
    assert "no test used" not in pytester.runpytest().stdout.str()


def test_a_skipped_or_failing_test_keeps_its_folders_goldens_off_the_unused_list(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_gold=TWO)
    pytester.runpytest("--glshade-update").assert_outcomes(passed=2)
    skipped = TWO.replace("def test_b", "import pytest\n\n@pytest.mark.skip('no GL')\ndef test_b")
    pytester.makepyfile(test_gold=skipped)
    result = pytester.runpytest("--glshade-update")
    result.assert_outcomes(passed=1, skipped=1)
    assert "no test used" not in result.stdout.str()
    assert (pytester.path / "golden" / "b.png").is_file()  # its test did not run: kept


def test_ssim_without_scikit_image_is_a_collection_error_naming_the_extra(pytester, monkeypatch):
    monkeypatch.setitem(sys.modules, "skimage", None)  # as if scikit-image were missing
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(
        test_ssim="""
        from images import ramp
        from glshade.testing import assert_image_close

        def test_it():
            assert_image_close(ramp(), ramp(), ssim=0.99)
        """,
        test_plain="""
        from images import ramp
        from glshade.testing import assert_image_close

        def test_plain():
            assert_image_close(ramp(), ramp())
        """,
    )
    result = pytester.runpytest("--continue-on-collection-errors")
    result.assert_outcomes(passed=1, errors=1)  # the module without ssim= runs
    result.stdout.fnmatch_lines(
        ["*ERROR collecting test_ssim.py*", "*test_ssim.py:5 compares with ssim=*glshade?ssim?*"]
    )


def test_the_ssim_extra_installs_scikit_image():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert any(d.startswith("scikit-image") for d in meta["optional-dependencies"]["ssim"])


LFS = (
    "version https://git-lfs.github.com/spec/v1\n"
    "oid sha256:4d7a214614ab2935c943f9e0ff69d22eadbb8f32b1258daaa5e2ca24d17e2393\n"
    "size 12345\n"
)


def test_a_git_lfs_pointer_golden_is_reported_and_replaced_by_update(pytester):
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_gold=TWO.split("def test_b")[0])
    golden = pytester.path / "golden" / "a.png"
    golden.parent.mkdir()
    golden.write_text(LFS)
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(
        [
            "*golden image*a.png is a Git LFS pointer, not the image (run `git lfs pull`*"
            "`pytest --glshade-update` replaces it*"
        ]  # fmt: skip
    )
    updated = pytester.runpytest("--glshade-update")
    updated.assert_outcomes(passed=1)
    updated.stdout.fnmatch_lines(["glshade: goldens (all): 0 new, 1 changed, 0 unchanged"])
    with Image.open(golden) as im:
        assert np.array_equal(np.asarray(im.convert("RGBA")), image_uint8(ramp()))
    pytester.runpytest().assert_outcomes(passed=1)


def test_a_passing_run_removes_only_a_summary_glshade_wrote(pytester):
    pytester.makepyfile(images=IMAGES)
    theirs = pytester.path / "report.html"
    theirs.write_text("<html>the project's own coverage report</html>")
    pytester.makepyfile(
        test_cmp="""
        from images import ramp
        from glshade.testing import assert_image_close

        def test_it():
            assert_image_close(ramp(SHIFT), ramp())
        """.replace("SHIFT", "0.0")
    )
    pytester.runpytest("--glshade-summary=report.html").assert_outcomes(passed=1)
    assert theirs.read_text() == "<html>the project's own coverage report</html>"
    ours = pytester.path / "ours.html"
    test = (pytester.path / "test_cmp.py").read_text()
    (pytester.path / "test_cmp.py").write_text(test.replace("ramp(0.0)", "ramp(0.5)"))
    pytester.runpytest("--glshade-summary=ours.html").assert_outcomes(failed=1)
    assert ours.is_file()
    (pytester.path / "test_cmp.py").write_text(test)
    pytester.runpytest("--glshade-summary=ours.html").assert_outcomes(passed=1)
    assert not ours.exists()  # glshade's own stale page: removed
