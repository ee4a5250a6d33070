"""The GLSL preprocessor as plain strings (no GL)."""

import pytest

from glshade.gpu.preprocess import (
    ShaderSourceError,
    format_defines,
    resolve_includes,
    specialize,
    stage_source,
)

FILES = {
    "main.glsl": '#version 330 core\n// main\n#include "a.glsl"\nvoid main() {}\n',
    "a.glsl": 'float a() { return 1.0; }\n#include "b.glsl"\n',
    "b.glsl": "float b() { return 2.0; }\n",
    "cycle1.glsl": '#version 330 core\n#include "cycle2.glsl"\n',
    "cycle2.glsl": '#include "cycle1.glsl"\n',
    "noversion.glsl": "void main() {}\n",
}


def read(name):
    return FILES[name]


def test_version_stays_line_one_then_stage_and_sorted_defines_then_line_2():
    src = stage_source("main.glsl", "FRAGMENT_SHADER", {"ZED": 3, "ALPHA": True}, read)
    lines = src.splitlines()
    assert lines[0] == "#version 330 core"
    assert lines[1:5] == ["#define FRAGMENT_SHADER", "#define ALPHA", "#define ZED 3", "#line 2 0"]
    assert lines[5] == "// main"  # file line 2 is reported as line 2


def test_includes_are_expanded_with_line_directives_per_source_string():
    text = resolve_includes("main.glsl", read)
    lines = text.splitlines()
    assert lines[2] == "#line 1 1" and lines[3] == "float a() { return 1.0; }"
    assert "#line 1 2" in lines and "float b() { return 2.0; }" in lines
    # after a.glsl's include of b.glsl, a.glsl resumes at its line 3; main at its line 4
    assert "#line 3 1" in lines
    assert lines[lines.index("void main() {}") - 1] == "#line 4 0"


def test_include_cycle_is_refused_with_the_chain():
    with pytest.raises(ShaderSourceError, match="cycle1.glsl -> cycle2.glsl -> cycle1.glsl"):
        resolve_includes("cycle1.glsl", read)


def test_missing_include_and_missing_version_are_errors():
    with pytest.raises(ShaderSourceError, match="'nope.glsl' not found"):
        resolve_includes("nope.glsl", read)
    with pytest.raises(ShaderSourceError, match="line 1 must be the #version"):
        stage_source("noversion.glsl", "VERTEX_SHADER", {}, read)


def test_define_values_and_bad_names():
    assert format_defines({"B": False, "A": 1.5, "C": None, "D": 2}) == [
        "#define A 1.5",
        "#define C",
        "#define D 2",
    ]
    with pytest.raises(ShaderSourceError):
        format_defines({"1BAD": True})
    with pytest.raises(ShaderSourceError):
        format_defines({"X": "text"})
    with pytest.raises(ShaderSourceError, match="reserved"):
        stage_source("main.glsl", "VERTEX_SHADER", {"VERTEX_SHADER": True}, read)


def test_specialize_keeps_only_active_blocks():
    src = "\n".join(
        [
            "#version 330 core",
            "#define N 2",
            "#define ON",
            "#if N > 1 && defined(ON)",
            "a",
            "#elif N > 0",
            "b",
            "#else",
            "c",
            "#endif",
            "#ifdef OFF",
            "d",
            "#else",
            "e",
            "#endif",
            "#ifndef OFF",
            "#define LATE",
            "#endif",
            "#if defined LATE || 0",
            "f",
            "#endif",
            "#if !defined(ON)",
            "g",
            "#endif",
            "#if (N - 2) * 5 == 0",
            "h",
            "#endif",
        ]
    )
    body = [ln for ln in specialize(src).splitlines() if not ln.startswith("#")]
    assert body == ["a", "e", "f", "h"]


def test_specialize_rejects_unterminated_blocks():
    with pytest.raises(ShaderSourceError):
        specialize("#version 330\n#ifdef A\nx\n")
