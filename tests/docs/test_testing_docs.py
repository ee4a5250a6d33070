"""docs/testing.md's complete example, run as a user's project would run it."""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers import ROOT
from PIL import Image

DOC = ROOT / "docs" / "testing.md"


def _example() -> str:
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)
    assert blocks and blocks[0].startswith("# tests/test_my_renders.py\n")
    return blocks[0]


@pytest.mark.subprocess
@pytest.mark.slow
def test_the_documented_example_writes_goldens_then_passes(pytester, monkeypatch, glshade_renderer):
    # glshade_renderer: where this machine has no GL, skip here with the reason; the
    # inner runs must then not skip silently either
    monkeypatch.setenv("GLSHADE_REQUIRE_GL", "1")
    monkeypatch.delenv("GLSHADE_UPDATE_GOLDENS", raising=False)
    tests = pytester.mkdir("tests")
    (tests / "test_my_renders.py").write_text(_example())
    run = ["-p", "no:cacheprovider", "tests"]
    written = pytester.runpytest_subprocess("--glshade-update", *run)
    written.assert_outcomes(passed=4)
    written.stdout.fnmatch_lines(["glshade: goldens (all): 3 new, 0 changed, 0 unchanged"])
    golden = tests / "golden"
    assert sorted(p.name for p in golden.iterdir()) == [
        "red-sphere.png",
        "test_my_renders.test_sphere_matches_its_golden[phong].png",
        "test_my_renders.test_sphere_matches_its_golden[walia-singh].png",
    ]
    red = np.asarray(Image.open(golden / "red-sphere.png").convert("RGBA")).astype(int)
    lit = red[..., 3] == 255
    # the red material: red over green and blue on the lit sphere, background elsewhere
    assert lit.sum() > 1000 and (red[lit][:, 0] >= red[lit][:, 1]).mean() > 0.99
    pytester.runpytest_subprocess(*run).assert_outcomes(passed=4)
