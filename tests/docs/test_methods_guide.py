"""docs/methods.md's out-of-tree method, installed as a package and used through its
entry point (never imported by the test): compare, bench --quick, info, the oracle."""

import json
import os
import re
import subprocess
import sys

import pytest
from helpers import ROOT

GUIDE = ROOT / "docs" / "methods.md"
FILES = ("pyproject.toml", "glshade_toon/__init__.py", "glshade_toon/toon.glsl")


def guide_files() -> dict[str, str]:
    """The example's files: the code block after each "`<path>`:" line of the guide."""
    text = GUIDE.read_text()
    out = {}
    for name in FILES:
        m = re.search(rf"^`{re.escape(name)}`:\n\n```\w*\n(.*?)^```", text, re.M | re.S)
        assert m, f"docs/methods.md has no code block for {name}"
        out[name] = m.group(1)
    return out


def test_the_guides_example_is_about_sixty_lines():
    lines = sum(len(t.splitlines()) for t in guide_files().values())
    assert 40 <= lines <= 80, lines


@pytest.fixture(scope="module")
def toon_site(tmp_path_factory):
    src = tmp_path_factory.mktemp("glshade-toon")
    for name, text in guide_files().items():
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text(text)
    site = tmp_path_factory.mktemp("site")
    # as tests/test_packaging.py builds glshade's wheel: pip's own isolated build
    cmd = [sys.executable, "-m", "pip", "install", "--no-deps", "-q"]
    done = subprocess.run([*cmd, "--target", str(site), str(src)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert list(site.glob("glshade_toon-0.1.dist-info/entry_points.txt"))
    return site


def _run(site, *args, cwd=None):
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


@pytest.mark.subprocess
@pytest.mark.slow
def test_info_lists_the_installed_method_with_its_entry_point(toon_site):
    done = _run(toon_site, "-m", "glshade", "info", "--json")
    assert done.returncode == 0, done.stderr
    toon = json.loads(done.stdout)["methods"]["toon"]
    assert toon["origin"] == "entry point glshade_toon:METHOD (glshade-toon)"
    assert toon["glsl"] == "glshade_toon/toon.glsl" and toon["numpy_evaluation"]


@pytest.mark.subprocess
@pytest.mark.slow
def test_compare_and_quick_bench_run_it_through_the_entry_point(toon_site, tmp_path):
    grid = tmp_path / "grid.png"
    done = _run(toon_site, "-m", "glshade", "compare", "--builtin", "sphere", "--size", "64x64",
                "--methods", "phong,toon", "--against", "reference", "-o", str(grid))  # fmt: skip
    assert done.returncode == 0, done.stderr
    rmse = {
        ln.split()[0]: float(ln.split("RMSE")[1].split("/")[0]) for ln in done.stdout.splitlines()
    }
    assert rmse["toon"] > rmse["phong"] > 0  # bands: further from the exact shading
    assert grid.stat().st_size > 1000
    out = tmp_path / "bench"
    argv = ["bench", "--quick", "--methods", "toon,phong", "--only", "tessellation,setup"]
    done = _run(toon_site, "-m", "glshade", *argv, "--no-plots", "--no-progress", "-o", str(out))
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "bench.json").read_text())
    assert data["meta"]["methods"] == ["toon", "phong"]
    assert {r["method"] for r in data["tessellation"]} == {"toon", "phong", "reference"}
    assert {r["method"] for r in data["setup"]} == {"toon", "phong"}
    assert "| toon |" in (out / "summary.md").read_text()


ORACLE = """
import numpy as np, glshade
from glshade import cpu
scene = glshade.from_mesh(glshade.builtin("icosphere", level=2), method="toon",
                          size=(64, 64), samples=0)
gpu, ref = glshade.render(scene), cpu.render(scene)
both = gpu.mask & ref.covered & ~ref.ambiguous
err = np.abs(gpu.color[..., :3] - ref.color[..., :3]).max(axis=-1)[both]
print(both.sum(), float(np.mean(err < 1e-4)), len(np.unique(np.round(ref.color[both, 0], 6))))
"""


@pytest.mark.subprocess
@pytest.mark.slow
def test_the_installed_method_matches_its_numpy_evaluation(toon_site):
    done = _run(toon_site, "-c", ORACLE)
    assert done.returncode == 0, done.stderr
    pixels, share, levels = done.stdout.split()
    assert int(pixels) > 1000
    # within 1e-4 except where float32 and float64 N.L fall either side of a band edge
    assert float(share) > 0.98
    assert int(levels) > 20  # banded diffuse, yet the specular highlight still varies
