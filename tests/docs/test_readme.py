"""The README and docs/ stay honest: their Python examples run, every ``glshade`` command and
flag they name exists, every relative link resolves, and they carry no development history.

A ```python block that is not meant to run on its own (a module of a package, a test file
that pytest runs) is marked, on one of the three lines before its fence, with
``<!-- not run: REASON -->``.
"""

from __future__ import annotations

import doctest
import functools
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import glshade
from glshade import parse_scene

ROOT = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
README = ROOT / "README.md"
DOCS = [README, *sorted((ROOT / "docs").glob("*.md"))]
CHANGELOG = ROOT / "CHANGELOG.md"

FENCE = re.compile(r"^```(\w*)\n(.*?)^```[ \t]*$", re.M | re.S)
NOT_RUN = re.compile(r"^<!--\s*not run:\s*(\S.*?)\s*-->$")
SHELL_LANGS = {"", "bash", "sh", "shell", "console", "text"}


def _text(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def _blocks(path: Path, lang: str) -> list[tuple[str, str | None]]:
    """(code, reason it is not run or None) of each fenced block in ``lang``."""
    text = _text(path)
    out = []
    for m in FENCE.finditer(text):
        if m.group(1) == lang:
            lead = text[: m.start()].rstrip().splitlines()[-3:]  # the lines before the fence
            marks = [NOT_RUN.search(line) for line in lead]
            reasons = [mark.group(1) for mark in marks if mark]
            out.append((m.group(2), reasons[-1] if reasons else None))
    return out


def _prose(path: Path) -> str:
    """The file without its fenced blocks (so links and code spans are read from prose)."""
    return FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), _text(path))


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


# --- the Python examples ----------------------------------------------------------------

ALL_PYTHON = [
    (path, i, code, reason)
    for path in DOCS
    for i, (code, reason) in enumerate(_blocks(path, "python"))
]
#: the two examples that have tests of their own below, which also check what they write
CHECKED_BELOW = {("README.md", 0), ("docs/api.md", 0)}
PYTHON_BLOCKS = [
    pytest.param(path, i, code, id=f"{_rel(path)}#{i}")
    for path, i, code, reason in ALL_PYTHON
    if reason is None and (_rel(path), i) not in CHECKED_BELOW
]


def _run_example(code: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """Run one example as a user would, from a folder holding a copy of examples/."""
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    return subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )


def test_the_python_examples_are_found_and_the_unrun_ones_say_why():
    assert len(PYTHON_BLOCKS) >= 3 and CHECKED_BELOW <= {(_rel(p), i) for p, i, _, _ in ALL_PYTHON}
    for path, i, _, reason in ALL_PYTHON:
        assert reason is None or len(reason) > 10, f"{_rel(path)} block {i}: say why it is not run"


@pytest.mark.subprocess
@pytest.mark.parametrize(("path", "index", "code"), PYTHON_BLOCKS)
def test_python_example_runs(path, index, code, glshade_gl, tmp_path):
    out = _run_example(code, tmp_path)
    assert out.returncode == 0, f"{_rel(path)} block {index}:\n{out.stderr}"


@pytest.mark.subprocess
def test_the_readme_api_example_does_what_it_says(glshade_gl, tmp_path):
    api = _blocks(README, "python")[0][0]
    out = _run_example(api, tmp_path)
    assert out.returncode == 0, out.stderr
    assert "method walia-singh" in out.stdout  # result.explain() was printed
    diff = float(out.stdout.rsplit("largest difference from phong:", 1)[1])
    assert 0.0 < diff < 1.0  # two methods, one scene: close but not the same image
    for name in ("sphere.png", "bunny.png"):
        assert (tmp_path / name).stat().st_size > 1000


@pytest.mark.subprocess
def test_the_api_tour_writes_its_files(glshade_gl, tmp_path):
    tour = _blocks(ROOT / "docs" / "api.md", "python")[0][0]
    assert "relight" in tour and "set_camera" in tour
    out = _run_example(tour, tmp_path)
    assert out.returncode == 0, out.stderr
    assert "method walia-singh" in out.stdout
    for name in ("out.png", "bunny-grid.png"):
        assert (tmp_path / name).stat().st_size > 1000


def test_the_scene_file_example_parses_to_the_values_it_shows():
    (toml,) = [c for c, _ in _blocks(ROOT / "docs" / "scenes.md", "toml")]
    scene = parse_scene(tomllib.loads(toml), ROOT / "examples", source="docs/scenes.md")
    assert scene.render.method == "walia-singh" and scene.render.size == (512, 512)
    assert scene.camera.eye == (0.0, 0.0, 4.0) and scene.lights[0].direction == (-1, -1, -1)
    assert len(scene.meshes[0].mesh.faces) == 3674  # bunny.obj, relative to the file
    assert scene.meshes[0].material.shininess == 40


# --- the quick start ----------------------------------------------------------------------


def test_the_quick_start_is_what_ci_runs():
    ci = _text(ROOT / ".ci" / "run").strip().splitlines()[-1]
    bash = [c.strip() for c, _ in _blocks(README, "bash")]
    assert ci in bash
    assert "scripts/setup.sh && .venv/bin/glshade demo -o demo" in bash


def test_the_readme_is_a_front_page():
    lines = _text(README).count("\n")
    assert lines <= 300, f"README.md has {lines} lines; move detail to docs/"


# --- commands and flags -------------------------------------------------------------------


@functools.cache
def _help(command: str | None) -> str:
    args = [sys.executable, "-m", "glshade", *([command] if command else []), "--help"]
    out = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, f"glshade {command or ''} --help failed:\n{out.stderr}"
    return out.stdout


def _commands(text: str) -> list[tuple[str | None, list[str]]]:
    """Each ``glshade [--top-flag] COMMAND [args]`` in ``text``: (command, flags)."""
    text = re.sub(r"\\\n", " ", text)  # shell line continuations
    found = []
    for line in re.split(r"\n|&&|\|\||;|\|", text):
        tokens = line.replace("$ ", " ").split()
        for k, tok in enumerate(tokens):
            if tok != "glshade" and not tok.endswith("/glshade"):
                continue
            if not all(re.fullmatch(r"\w+=\S*", t) for t in tokens[:k]):
                continue  # an argument (pip install glshade), not the command run
            rest = []
            for t in tokens[k + 1 :]:
                if t.startswith("#"):
                    break
                rest.append(t)
            top = []
            while rest and rest[0].startswith("-"):
                top.append(rest.pop(0))
            command = rest[0] if rest else None
            if command is not None and (command.isupper() or not command[0].isalpha()):
                command = None  # a placeholder such as COMMAND
            flags = [t.split("=", 1)[0] for t in rest[1:] if re.match(r"--?[a-z]", t)]
            if top:
                found.append((None, [t.split("=", 1)[0] for t in top]))
            if command is not None:
                found.append((command, flags))
    return found


def _mentions():
    """(file, command, flags) for every command in code spans and shell blocks."""
    out = []
    for path in DOCS:
        sources = [c for lang in SHELL_LANGS for c, _ in _blocks(path, lang)]
        sources += re.findall(r"(?<!`)`([^`]+)`(?!`)", _prose(path))
        for source in sources:
            for command, flags in _commands(source):
                out.append((path, command, flags))
    return out


MENTIONS = _mentions()


def test_the_docs_name_the_commands():
    named = {c for _, c, _ in MENTIONS}
    assert {"render", "compare", "demo", "bench", "batch", "info"} <= named


@pytest.mark.subprocess
@pytest.mark.parametrize(
    "command", sorted({c for _, c, _ in MENTIONS if c is not None}), ids=lambda c: c
)
def test_every_named_command_and_flag_exists(command):
    helptext = _help(command)  # the subcommand exists: its --help works
    for path, cmd, flags in MENTIONS:
        if cmd != command:
            continue
        for flag in flags:
            assert re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", helptext), (
                f"{_rel(path)}: `glshade {command} {flag}`: no such option"
            )


@pytest.mark.subprocess
def test_the_top_level_flags_exist():
    helptext = _help(None)
    for path, cmd, flags in MENTIONS:
        if cmd is None:
            for flag in flags:
                assert re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", helptext), (
                    f"{_rel(path)}: `glshade {flag}`: no such option"
                )


def test_the_command_scanner_reads_a_shell_line():
    text = (
        "$ glshade --debug render x.toml --size=8x8 -o a.png  # --nothing\n"
        "pip install glshade && GLSHADE_DEBUG=1 .venv/bin/glshade info \\\n --json"
    )
    assert _commands(text) == [
        (None, ["--debug"]),
        ("render", ["--size", "-o"]),
        ("info", ["--json"]),
    ]


# --- links --------------------------------------------------------------------------------


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


@functools.cache
def _anchors(path: Path) -> frozenset[str]:
    seen: dict[str, int] = {}
    out = set()
    for m in re.finditer(r"^#{1,6}\s+(.*?)\s*#*\s*$", _prose(path), re.M):
        slug = _slug(m.group(1))
        n = seen.get(slug, 0)
        out.add(slug if n == 0 else f"{slug}-{n}")
        seen[slug] = n + 1
    return frozenset(out)


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


@pytest.mark.parametrize("path", [*DOCS, CHANGELOG], ids=_rel)
def test_every_relative_link_resolves(path):
    for target in LINK.findall(_prose(path)):
        if re.match(r"[a-z]+:", target):
            continue  # https:, mailto:
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        assert dest.exists(), f"{_rel(path)}: link to {target}: no such file"
        if anchor and dest.suffix == ".md":
            assert anchor in _anchors(dest), f"{_rel(path)}: link to {target}: no such heading"


def test_the_slugs_are_githubs():
    assert _slug("Setup throughput and memory (1M-triangle sphere)") == (
        "setup-throughput-and-memory-1m-triangle-sphere"
    )
    assert _slug("§1. The six keypoint normals") == "1-the-six-keypoint-normals"
    assert _slug("Errors, exit statuses and signals") == "errors-exit-statuses-and-signals"


# --- no development history in user docs --------------------------------------------------

HISTORY = [
    (re.compile(r"\b(?:this|last|previous|next|earlier) round\b", re.I), "round history"),
    (re.compile(r"\bturn \d+\b", re.I), "a session's turn"),
    (re.compile(r"\bthis task\b|\bdevice draw\b", re.I), "a session's words"),
    (re.compile(r"\b(?:issue|PR|pull request)s? #?\d+", re.I), "an issue number"),
    (re.compile(r"\(#\d+\)"), "an issue number"),
    (re.compile(r"\b(?=[0-9a-f]*[abcdf])(?=[0-9a-f]*\d)[0-9a-f]{7,40}\b"), "a commit hash"),
]


@pytest.mark.parametrize("path", [*DOCS, CHANGELOG], ids=_rel)
def test_no_development_history(path):
    text = _text(path)
    for pattern, what in HISTORY:
        m = pattern.search(text)
        assert m is None, f"{_rel(path)}: {what}: {m.group(0)!r}"


def test_the_history_patterns_catch_what_they_are_for():
    caught = "before this round's fix, against 3651bdd~1 (issue 12; turn 2)"
    for sample in caught.split(", "):
        assert any(p.search(sample) for p, _ in HISTORY), sample
    for fine in ("3.4028e38", "5 rounds of 3 frames", "[[meshes]] #2", "1046528 triangles"):
        assert not any(p.search(fine) for p, _ in HISTORY), fine


def test_the_changelog_keeps_a_changelog():
    text = _text(CHANGELOG)
    head, _, rest = text.partition("## [Unreleased]\n")
    assert rest, "CHANGELOG.md needs an [Unreleased] section"
    unreleased, _, released = rest.partition(f"## [{glshade.__version__}]")
    assert released, f"CHANGELOG.md needs a [{glshade.__version__}] section after [Unreleased]"
    # what changed since, in headed groups of bullets (Keep a Changelog), none of them empty
    groups = re.split(r"^### .+$", unreleased, flags=re.M)
    assert groups[0].strip() == "" and len(groups) > 1, "group [Unreleased] under ### headings"
    for group in groups[1:]:
        assert re.search(r"^- \S", group, re.M), "an empty ### group under [Unreleased]"


# --- the public API's docstrings ----------------------------------------------------------

PUBLIC = [
    "load_scene",
    "parse_scene",
    "from_mesh",
    "builtin",
    "load_mesh",
    "load_meshes",
    "register_method",
    "Mesh",
    "Scene",
    "SceneMesh",
    "Camera",
    "Light",
    "Material",
    "RenderSettings",
]


@pytest.mark.parametrize("name", PUBLIC)
def test_public_docstrings_are_numpydoc(name):
    obj = getattr(glshade, name)
    doc = obj.__doc__ or ""
    sections = ["Parameters", "Examples"]
    sections += ["Returns", "Raises"] if callable(obj) and not isinstance(obj, type) else []
    for section in sections:
        assert re.search(rf"^\s*{section}\n\s*-{{{len(section)}}}\n", doc, re.M), (
            f"glshade.{name}: no {section} section"
        )


@pytest.mark.parametrize("name", PUBLIC)
def test_public_docstring_examples_run(name, monkeypatch):
    monkeypatch.chdir(ROOT)  # examples read examples/bunny.obj as a user's clone would
    obj = getattr(glshade, name)
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(obj, name, globs={"glshade": glshade}) if t.examples]
    assert tests, f"glshade.{name} has no example"
    for t in tests:
        runner.run(t)
    assert runner.failures == 0, f"glshade.{name}: {runner.failures} example(s) failed"
