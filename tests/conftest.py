"""The suite's layers and markers (docs/testing.md, "glshade's own test suite").

    tests/unit   numpy only: no GL context, no moderngl import; runs without Mesa
    tests/gpu    real rendering through a GL context              marked gl
    tests/cli    the command line and other child processes      marked subprocess
    tests/docs   the README's, docs' and guides' examples          marked by what they run

A test anywhere that asks for the plugin's GL fixtures (``glshade_gl``,
``glshade_renderer``) is marked ``gl`` too; the few tests that run a child process outside
tests/cli and tests/docs carry ``@pytest.mark.subprocess`` themselves, and the slowest
``@pytest.mark.slow``. The markers are registered in ``pyproject.toml`` (``--strict-markers``).

The Hypothesis tests run derandomized, without an example database (the profile
``glshade`` below): every run tries the same examples, so a run passes or fails by the
code, not by a draw. ``HYPOTHESIS_PROFILE=explore`` searches afresh each run (random
seeds, the local database), to look for new counterexamples; what such a search finds
goes into the suite as an explicit case.

This file also puts this folder on ``sys.path`` (pytest's "prepend" import mode, no
``__init__.py``), so that every layer imports the shared ``helpers`` and ``by_hand``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("glshade", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "glshade"))

TESTS = Path(__file__).resolve().parent
LAYER_MARKS = {"gpu": ("gl",), "cli": ("subprocess",)}
GL_FIXTURES = {"glshade_gl", "glshade_renderer"}


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        try:
            layer = item.path.resolve().relative_to(TESTS).parts[0]
        except ValueError:  # a test outside this folder (pytester's): not ours to mark
            continue
        for name in LAYER_MARKS.get(layer, ()):
            item.add_marker(name)
        if GL_FIXTURES & set(item.fixturenames) and "gl" not in item.keywords:
            item.add_marker("gl")


@pytest.fixture
def scratch_method():
    """A method registered at run time for one test (a copy of phong's setup with its own
    GLSL written to a temporary package), removed after."""
    import textwrap

    import glshade
    from glshade.methods import registry

    made = []

    def make(name, glsl_text, evaluate=True, tmp_path=None, **attrs):
        pkg = tmp_path / f"pkg_{name.replace('-', '_')}"
        pkg.mkdir()
        (pkg / "__init__.py").write_text("")
        (pkg / f"{name}.glsl").write_text(textwrap.dedent(glsl_text))

        class Scratch(glshade.Method):
            vertex_normal = True
            position = "lighting"

        Scratch.name = name
        Scratch.description = "a test method"
        Scratch.glsl = f"{name}.glsl"
        Scratch.package = pkg.name
        for k, v in attrs.items():
            setattr(Scratch, k, v)
        if evaluate:
            Scratch.evaluate = lambda self, px: px.lighting(px.phong_normals(), px.positions)
        import sys

        sys.path.insert(0, str(tmp_path))
        m = glshade.register_method(Scratch())
        made.append((m, str(tmp_path)))
        return m

    yield make
    import sys

    for m, path in made:
        registry.unregister_method(m.name)
        sys.path.remove(path)
        sys.modules.pop(m.package, None)


@pytest.fixture
def clean_testing_env(monkeypatch):
    """For the test plugin's own tests (``pytestmark = pytest.mark.usefixtures(...)``): CI
    sets GLSHADE_REQUIRE_GL=1; the inner runs choose it themselves."""
    for var in ("GLSHADE_REQUIRE_GL", "GLSHADE_UPDATE_GOLDENS", "GLSHADE_BACKEND"):
        monkeypatch.delenv(var, raising=False)


@pytest.fixture
def inputs(tmp_path):
    """A folder of batch inputs: two meshes (one in a subfolder), a broken one, a scene
    file and a file that is not a mesh; an empty folder beside it."""
    from helpers import SCENE, TETRA

    d = tmp_path / "in"
    (d / "sub").mkdir(parents=True)
    (d / "tetra.obj").write_text(TETRA)
    (d / "sub" / "deep.obj").write_text(TETRA)
    (d / "broken.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 9\n")
    (d / "scene.toml").write_text(SCENE)
    (d / "notes.txt").write_text("not a mesh")
    (tmp_path / "empty").mkdir()
    return d
