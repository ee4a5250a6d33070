"""The README's examples run as written."""

import re
import shutil
import subprocess
import sys
import tomllib

import pytest
from helpers import ROOT

from glshade import parse_scene

README = (ROOT / "README.md").read_text()


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


@pytest.mark.subprocess
@pytest.mark.slow
def test_the_api_example_runs(glshade_gl, tmp_path):
    (api,) = [b for b in _blocks("python") if "glshade.Renderer(backend" in b]
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    out = subprocess.run(
        [sys.executable, "-c", api], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert "method walia-singh" in out.stdout  # result.explain() was printed
    for name in ("out.png", "bunny-grid.png"):
        assert (tmp_path / name).stat().st_size > 1000


def test_the_scene_file_example_parses_to_the_values_it_shows():
    (toml,) = [b for b in _blocks("toml") if "[meshes.material]" in b]
    scene = parse_scene(tomllib.loads(toml), ROOT / "examples", source="README")
    assert scene.render.method == "walia-singh" and scene.render.size == (512, 512)
    assert scene.camera.eye == (0.0, 0.0, 4.0) and scene.lights[0].direction == (-1, -1, -1)
    assert len(scene.meshes[0].mesh.faces) == 3674  # bunny.obj, relative to the file
    assert scene.meshes[0].material.shininess == 40


def test_the_quick_start_is_what_ci_runs():
    ci = (ROOT / ".ci" / "run").read_text().strip().splitlines()[-1]
    assert f"```bash\\n{ci}\\n```" in README.replace("\n", "\\n")
