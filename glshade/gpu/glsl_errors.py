"""What a failed compile of a method's program says: plain strings, no GL.

A compiler log names lines of the preprocessed stage; :func:`located` writes each
``N:LINE(COL)`` of a line-encoded source (:data:`glshade.gpu.preprocess.LINE_STRIDE`) as
``file:line(col)`` of the file on disk. :func:`diagnose` then reads the log and the
method's own sources for the two mistakes a method author makes most, and names them on
the first line of the error, at the method's file and line, with what glshade expects:

- a hook whose signature is not the one the framework calls (``method_shade(vec3 b, vec3
  p)``: the compiler blames the call in ``shaders/shade.glsl``, not the definition);
- an input the variant does not declare because the method did not ask for it
  (``in_normal`` without ``needs = {"normal"}``, ``to_eye`` without ``{"eye"}``).

The compiler's own lines follow, each on its own line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from glshade.gpu.preprocess import LINE_STRIDE
from glshade.methods.lighting import GLSL_SIGNATURE

_LOCATION = re.compile(r"\b(\d+):(\d+)\((\d+)\)")
#: the functions a method's files define, as the framework calls them: name ->
#: (return type, parameter types, the declaration to write)
HOOKS: dict[str, tuple[str, tuple[str, ...], str]] = {
    "method_vertex": ("void", ("vec3", "float"), "void method_vertex(vec3 position, float W)"),
    "method_shade": (
        "vec3",
        ("vec3", "vec3", "float"),
        "vec3 method_shade(vec3 b, vec3 p, float inv_w)",
    ),
    "method_normal": (
        "vec3",
        ("vec3", "vec3", "float"),
        "vec3 method_normal(vec3 b, vec3 p, float inv_w)",
    ),
    "method_diffuse": ("float", ("float",), "float method_diffuse(float x)"),
    "method_specular": ("float", ("float",), "float method_specular(float x)"),
    "method_triangle": ("void", (), "void method_triangle()"),
    "method_flags": ("uint", (), "uint method_flags()"),
    "lighting_model": ("vec3", ("vec3", "vec3", "vec3", "int", "Material"), GLSL_SIGNATURE),
}
#: inputs a variant declares only for a method that needs them: name -> (need, what)
INPUTS: dict[str, tuple[str, str]] = {
    "in_normal": ("normal", "the vertex normal in_normal"),
    "to_eye": ("eye", "to_eye(p)"),
    "u_eye": ("eye", "the eye u_eye"),
    "u_view_dir": ("eye", "the view direction u_view_dir"),
    "in_uv": ("uv", "the texture coordinates in_uv"),
    "surface_uv": ("uv", "surface_uv()"),
}
_QUALIFIERS = {"in", "out", "inout", "const", "highp", "mediump", "lowp", "precise"}
_DEFINITION = re.compile(r"^[ \t]*(\w+)[ \t]+(" + "|".join(HOOKS) + r")[ \t]*\(([^)]*)\)", re.M)


@dataclass(frozen=True)
class Problem:
    """One mistake found: where (``file:line``) and what, with the hint."""

    where: str
    text: str


def located(log: str, names: dict[int, str]) -> str:
    """``log`` with each ``N:LINE(COL)`` of line-encoded sources written as
    ``file:line(col)`` (``names``: source-string number -> file name)."""

    def sub(m: re.Match) -> str:
        number, line = divmod(int(m.group(2)), LINE_STRIDE)
        name = names.get(number)
        return f"{name}:{line}({m.group(3)})" if name else m.group(0)

    return _LOCATION.sub(sub, log)


def log_lines(text: str) -> list[str]:
    """The lines of a moderngl compile error worth showing: the stage names and the
    compiler's messages, without its banner, rules and blank lines."""
    out = []
    for line in text.replace("GLSL Compiler failed", "").splitlines():
        line = line.strip()
        if line and not set(line) <= {"="}:
            out.append(line)
    return out


def _types(params: str) -> tuple[str, ...]:
    """The parameter types of a GLSL parameter list (``"vec3 b, in float w"``)."""
    out = []
    for param in params.split(","):
        words = [w for w in param.split() if w not in _QUALIFIERS]
        if words and words != ["void"]:
            out.append(words[0])
    return tuple(out)


def hook_mismatches(source: str, file: str) -> list[Problem]:
    """Hooks defined in ``source`` (a method's or a lighting model's file, named
    ``file``) whose return or parameter types are not those glshade calls."""
    out = []
    for m in _DEFINITION.finditer(source):
        ret, name, params = m.group(1), m.group(2), m.group(3)
        want_ret, want_types, declaration = HOOKS[name]
        if ret == want_ret and _types(params) == want_types:
            continue
        line = source.count("\n", 0, m.start(2)) + 1
        found = f"{ret} {name}({' '.join(params.split())})"
        out.append(
            Problem(f"{file}:{line}", f"{found} is not what glshade calls; define {declaration}")
        )
    return out


def missing_inputs(lines: list[str], needs_hint: str) -> list[Problem]:
    """Compiler messages about an input the method did not declare it needs (each
    input once); ``needs_hint`` tells how to declare one (``{need}`` is filled in)."""
    out, seen = [], set()
    for line in lines:
        if "error" not in line:
            continue
        for name, (need, what) in INPUTS.items():
            if name in seen or not re.search(rf"[`'\"]{name}\b|\b{name}\s*\(", line):
                continue
            seen.add(name)
            where = re.match(r"\s*(\S+:\d+)\(\d+\)", line)
            hint = needs_hint.format(need=need)
            out.append(
                Problem(
                    where.group(1) if where else "?",
                    f"{what} is not declared for this method; {hint}",
                )
            )
    return out


def diagnose(
    who: str, log: list[str], own: dict[str, str], needs_hint: str
) -> tuple[str, list[str]]:
    """The first line of a compile error (``who``: the method; ``own``: file name ->
    text of the method's own files) and the log lines to show under it."""
    problems = [p for file, text in own.items() for p in hook_mismatches(text, file)]
    problems += missing_inputs(log, needs_hint)
    if problems:
        first = problems[0]
        more = f" (and {len(problems) - 1} more below)" if len(problems) > 1 else ""
        head = f"{who}: GLSL compile failed: {first.where}: {first.text}{more}"
        notes = [f"{p.where}: {p.text}" for p in problems[1:]]
        return head, notes + ["compiler log:", *log]
    errors = [ln for ln in log if "error" in ln]
    head = f"{who}: GLSL compile failed: {errors[0] if errors else 'see the compiler log'}"
    return head, ["compiler log:", *log]
