"""docs/methods.md's out-of-tree method, a view-dependent diffuse with a lighting model of
its own, installed as a package and used through its entry point (never imported by the
test): info, compare and bench --quick against its own reference, the oracle."""

import json
import os
import re
import subprocess
import sys

import pytest
from helpers import ROOT

GUIDE = ROOT / "docs" / "methods.md"
FILES = (
    "pyproject.toml",
    "glshade_minnaert/__init__.py",
    "glshade_minnaert/minnaert.glsl",
    "glshade_minnaert/model.glsl",
)


def guide_files() -> dict[str, str]:
    """The example's files: the code block after each "`<path>`:" line of the guide."""
    text = GUIDE.read_text()
    out = {}
    for name in FILES:
        m = re.search(rf"^`{re.escape(name)}`:\n\n```\w*\n(.*?)^```", text, re.M | re.S)
        assert m, f"docs/methods.md has no code block for {name}"
        out[name] = m.group(1)
    return out


def test_the_guides_example_is_about_eighty_lines():
    lines = sum(len(t.splitlines()) for t in guide_files().values())
    assert 50 <= lines <= 90, lines


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    src = tmp_path_factory.mktemp("glshade-minnaert")
    for name, text in guide_files().items():
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text(text)
    site = tmp_path_factory.mktemp("site")
    # as tests/test_packaging.py builds glshade's wheel: pip's own isolated build
    cmd = [sys.executable, "-m", "pip", "install", "--no-deps", "-q"]
    done = subprocess.run([*cmd, "--target", str(site), str(src)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert list(site.glob("glshade_minnaert-0.1.dist-info/entry_points.txt"))
    return site


def _run(site, *args, cwd=None):
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


@pytest.mark.subprocess
@pytest.mark.slow
def test_info_lists_the_installed_method_with_its_entry_point(site):
    done = _run(site, "-m", "glshade", "info", "--json")
    assert done.returncode == 0, done.stderr
    method = json.loads(done.stdout)["methods"]["minnaert"]
    assert method["origin"] == "entry point glshade_minnaert:METHOD (glshade-minnaert)"
    assert method["glsl"] == "glshade_minnaert/minnaert.glsl" and method["numpy_evaluation"]
    assert method["lighting_model"] == "minnaert" and method["needs"] == ["eye", "normal"]


METHODS = ("minnaert", "phong")


def _rmse(stdout: str) -> dict[str, tuple[str, float, float]]:
    """compare's lines: method -> (against, RMSE, max), in 8-bit steps."""
    out = {}
    for ln in stdout.splitlines():
        m = re.match(r"(\S+)\s+vs (\S+): RMSE\s+(\S+)/255\s+max\s+(\S+)/255", ln)
        if m:
            out[m.group(1)] = (m.group(2), float(m.group(3)), float(m.group(4)))
    return out


@pytest.mark.subprocess
@pytest.mark.slow
def test_compare_and_quick_bench_measure_it_against_its_own_model(site, tmp_path):
    grid = tmp_path / "grid.png"
    argv = ["compare", "--builtin", "sphere", "--size", "96x96", "--methods", "phong,minnaert"]
    done = _run(site, "-m", "glshade", *argv, "--against", "reference", "-o", str(grid))
    assert done.returncode == 0, done.stderr
    got = _rmse(done.stdout)
    assert got["minnaert"][0] == "reference-minnaert" and got["phong"][0] == "reference"
    # against its own model on the exact normals: the interpolated normal's error, as
    # phong's (a few steps at most), not the difference of two lighting models
    assert 0 < got["minnaert"][1] < 2 * got["phong"][1]
    assert 0 < got["minnaert"][2] < 2 * got["phong"][2]
    assert grid.stat().st_size > 1000
    out = tmp_path / "bench"
    argv = ["bench", "--quick", "--methods", "minnaert,phong", "--only", "tessellation,setup"]
    done = _run(site, "-m", "glshade", *argv, "--no-plots", "--no-progress", "-o", str(out))
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "bench.json").read_text())
    assert data["meta"]["methods"] == ["minnaert", "phong"]
    rows = {m: [r for r in data["tessellation"] if r["method"] == m] for m in METHODS}
    assert {r["against"] for r in rows["minnaert"]} == {"reference-minnaert"}
    # against its own reference, level by level, phong's error against its own (the
    # interpolated normal's), within a factor that N.V^(k-1) at the silhouette takes
    for own, phong in zip(rows["minnaert"], rows["phong"], strict=True):
        assert own["triangles"] == phong["triangles"]
        assert 0 < own["err_rmse"] < 1.5 * phong["err_rmse"] + 0.1 / 255
        assert own["err_max"] < 2 * phong["err_max"] + 8 / 255
    assert {r["method"] for r in data["setup"]} == {"minnaert", "phong"}
    assert "| minnaert |" in (out / "summary.md").read_text()


ORACLE = """
import numpy as np, glshade
from glshade import cpu
scene = glshade.from_mesh(glshade.builtin("icosphere", level=3), method="minnaert",
                          size=(96, 96), samples=0)
gpu = glshade.render(scene)
def worst(a, b):
    both = a.mask & b.mask
    return float(np.abs(a.color[both, :3] - b.color[both, :3]).max())
for method in ("minnaert", "reference-minnaert"):
    one = scene.with_render(method=method)
    g, c = glshade.render(one), cpu.render(one)
    both = g.mask & c.covered & ~c.ambiguous
    print(method, both.sum(), float(np.abs(g.color[both, :3] - c.color[both, :3]).max()))
own = glshade.render(scene.with_render(method="reference-minnaert"))
stock = glshade.render(scene.with_render(method="reference"))
print("errors", worst(gpu, own), worst(gpu, stock))
"""


@pytest.mark.subprocess
@pytest.mark.slow
def test_the_installed_method_and_its_reference_match_their_numpy_evaluation(site):
    done = _run(site, "-c", ORACLE)
    assert done.returncode == 0, done.stderr
    lines = [ln.split() for ln in done.stdout.splitlines()]
    for name, pixels, err in lines[:2]:
        assert int(pixels) > 2000 and float(err) < 1e-4, name
    assert lines[2][0] == "errors"
    own, stock = float(lines[2][1]), float(lines[2][2])
    assert 0 < own < 8 / 255  # against its own model on the exact normals: small
    assert stock > 40 / 255  # against the stock model it would be the models' difference
