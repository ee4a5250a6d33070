"""The pytest plugin itself (glshade.testing), run inside pytest with ``pytester``.

The inner runs are in-process (the xdist ones in a subprocess) and never make a GL context
(a second context in this thread would be a side effect on the session renderer), so "no
GL" is simulated by monkeypatching :func:`glshade.gpu.context.create_context`.
"""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
from helpers import IMAGES, ramp
from PIL import Image

from glshade.testing import image_uint8

pytestmark = pytest.mark.usefixtures("clean_testing_env")


def _png(path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def test_loading_the_plugin_imports_neither_numpy_nor_skimage():
    code = (
        "import sys, glshade, glshade.testing; "
        "heavy = sorted(m for m in ('numpy', 'skimage', 'moderngl', 'PIL', 'trimesh') "
        "if m in sys.modules); print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


XDIST_TESTS = """
import pytest
from images import ramp
from glshade.testing import assert_matches_golden

@pytest.mark.parametrize("k", range(6))
def test_frame(k, glshade_golden):
    glshade_golden(ramp(0.1 * k), tol_8bit=0)
"""


@pytest.mark.slow
def test_two_xdist_workers_write_then_check_goldens(pytester):
    pytest.importorskip("xdist", reason="pytest-xdist is in glshade's test extra")
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(test_frames=XDIST_TESTS)
    written = pytester.runpytest_subprocess("-n", "2", "--glshade-update", "-p", "no:cacheprovider")
    # fnmatch_lines, not assert_outcomes: on a mismatch it shows the whole inner output
    written.stdout.fnmatch_lines(["*2 workers*", "*= 6 passed in *"])  # really two workers
    out = written.stdout.str()
    # the controller's summary holds the goldens of both workers
    assert "glshade: goldens (all): 6 new, 0 changed, 0 unchanged" in out
    for k in range(6):
        golden = pytester.path / "golden" / f"test_frames.test_frame[{k}].png"
        assert f"golden/test_frames.test_frame[{k}].png" in out
        assert np.array_equal(_png(golden), image_uint8(ramp(0.1 * k)))
    checked = pytester.runpytest_subprocess("-n", "2", "-p", "no:cacheprovider")
    checked.stdout.fnmatch_lines(["*= 6 passed in *"])
    assert "glshade:" not in checked.stdout.str(), checked.stdout.str()  # nothing to report
    again = pytester.runpytest_subprocess("-n", "2", "--glshade-update", "-p", "no:cacheprovider")
    again.stdout.fnmatch_lines(["glshade: goldens (all): 0 new, 0 changed, 6 unchanged"])
    # a changed frame fails on its worker; the controller writes the page
    pytester.makepyfile(test_frames=XDIST_TESTS.replace("0.1 * k", "0.1 * k + (k == 4) * 0.05"))
    failed = pytester.runpytest_subprocess("-n", "2", "-p", "no:cacheprovider")
    failed.stdout.fnmatch_lines(["*= 1 failed, 5 passed in *"])
    page = (pytester.path / "glshade-failures" / "summary.html").read_text()
    assert "test_frames.py::test_frame[4]" in page and "test_frame[3]" not in page


@pytest.mark.slow
def test_one_golden_on_two_xdist_workers_fails_the_run(pytester):
    pytest.importorskip("xdist", reason="pytest-xdist is in glshade's test extra")
    pytester.makepyfile(images=IMAGES)
    pytester.makepyfile(
        test_dup="""
        import time
        from images import ramp
        from glshade.testing import assert_matches_golden

        def test_one():
            time.sleep(0.5)  # keep the first worker busy: test_two goes to the other
            assert_matches_golden(ramp(), "shared")

        def test_two():
            time.sleep(0.5)
            assert_matches_golden(ramp(), "shared")
        """
    )
    result = pytester.runpytest_subprocess("-n", "2", "--glshade-update", "-p", "no:cacheprovider")
    out = result.stdout.str()
    # each worker saw one use, so both tests passed; the controller fails the run
    result.assert_outcomes(passed=2)
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    assert re.search(r"golden image \S+shared\.png is used by 2 tests:", out), out
    assert "test_dup.py::test_one" in out and "test_dup.py::test_two" in out
