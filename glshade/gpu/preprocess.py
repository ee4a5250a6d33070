"""GLSL preprocessing: includes, variant defines and stage selection, as plain strings.

One ``.glsl`` file per program holds every stage behind ``#if defined VERTEX_SHADER`` /
``#elif defined FRAGMENT_SHADER`` (the moderngl-window layout). For a stage this module

1. expands each file's template loops (:func:`expand_template`: ``$$ for i in
   range(N_LIGHTS)`` ... ``$$ endfor`` repeats the lines between, ``{{ i }}`` writes a
   value), the loop bounds taken from the variant's integer defines;
2. resolves ``#include "name.glsl"`` lines recursively, refusing cycles, and brackets each
   included text with ``#line 1 <n>`` / ``#line <k> <parent>``; a ``#line`` is also
   written wherever a loop's repeated lines jump back, so compiler errors point at the
   right file (source-string number) and line of the file on disk;
3. keeps ``#version`` as line 1 and inserts the stage define and the variant defines right
   after it, followed by ``#line 2 0`` so line numbers match the file on disk.

Defines are written as ``#define NAME VALUE`` lines; nothing is substituted by text
replacement. The template language is glshade's own, a few lines here rather than jinja2:
it must report each output line's source line (jinja2 drops the statement lines and
repeats loop bodies without saying where they came from, which would break the ``#line``
mapping), and a loop with integer arithmetic is all the shaders need (docs/design.md).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping

from glshade.errors import RenderError

STAGES = ("VERTEX_SHADER", "FRAGMENT_SHADER")
_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_VERSION = re.compile(r"^\s*#\s*version\s+\d+")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class ShaderSourceError(RenderError):
    """A shader file is malformed: missing #version, include cycle, unknown include."""


def format_defines(defines: Mapping[str, object]) -> list[str]:
    """``#define`` lines for a variant, sorted by name so the text is canonical.

    Values: ``True`` or ``None`` define the bare name, ``False`` leaves it out, ints and
    floats are written as GLSL literals.
    """
    lines = []
    for name in sorted(defines):
        value = defines[name]
        if not _NAME.match(name):
            raise ShaderSourceError(f"bad define name {name!r}")
        if value is False:
            continue
        if value is True or value is None:
            lines.append(f"#define {name}")
        elif isinstance(value, int):
            lines.append(f"#define {name} {value}")
        elif isinstance(value, float):
            lines.append(f"#define {name} {value!r}")
        else:
            raise ShaderSourceError(f"define {name} = {value!r}: use bool, int or float")
    return lines


_STATEMENT = re.compile(r"^\s*\$\$\s*(.*?)\s*$")
_FOR = re.compile(r"^for\s+([A-Za-z_]\w*)\s+in\s+range\s*\((.*)\)$")
_VALUE = re.compile(r"\{\{(.*?)\}\}")
_ARITH = re.compile(r"\s*(?:(\d+)|([A-Za-z_]\w*)|(//|[-+*%(),]))")


def _arith(expr: str, names: Mapping[str, int], where: str) -> list[int]:
    """The comma-separated integer values of ``expr``: integers, names, ``+ - * // %``
    and parentheses (a small recursive-descent parser, no ``eval``)."""
    tokens: list[tuple[str, str]] = []
    pos = 0
    text = expr.strip()
    while pos < len(text):
        m = _ARITH.match(text, pos)
        if not m or m.end() == pos:
            raise ShaderSourceError(f"{where}: cannot read {text!r} at {text[pos:]!r}")
        kind = "int" if m.group(1) else ("name" if m.group(2) else "op")
        tokens.append((kind, m.group(1) or m.group(2) or m.group(3)))  # the one that matched
        pos = m.end()
    i = 0

    def peek() -> str | None:
        return tokens[i][1] if i < len(tokens) else None

    def atom() -> int:
        nonlocal i
        if i >= len(tokens):
            raise ShaderSourceError(f"{where}: {text!r} ends early")
        kind, tok = tokens[i]
        i += 1
        if kind == "int":
            return int(tok)
        if kind == "name":
            if tok not in names:
                raise ShaderSourceError(f"{where}: {tok!r} is not defined here")
            return int(names[tok])
        if tok == "-":
            return -atom()
        if tok == "(":
            value = sum_()
            if peek() != ")":
                raise ShaderSourceError(f"{where}: unbalanced parentheses in {text!r}")
            i += 1
            return value
        raise ShaderSourceError(f"{where}: unexpected {tok!r} in {text!r}")

    def product() -> int:
        nonlocal i
        value = atom()
        while peek() in ("*", "//", "%"):
            op = tokens[i][1]
            i += 1
            rhs = atom()
            value = value * rhs if op == "*" else (value // rhs if op == "//" else value % rhs)
        return value

    def sum_() -> int:
        nonlocal i
        value = product()
        while peek() in ("+", "-"):
            op = tokens[i][1]
            i += 1
            value = value + product() if op == "+" else value - product()
        return value

    values = [sum_()]
    while peek() == ",":
        i += 1
        values.append(sum_())
    if i != len(tokens):
        raise ShaderSourceError(f"{where}: unexpected {tokens[i][1]!r} in {text!r}")
    return values


def template_names(defines: Mapping[str, object]) -> dict[str, int]:
    """What a template may read: the variant's integer defines (a bare define is 1) and
    ``N_LIGHTS`` = ``N_DIR + N_POINT + N_SPOT`` (``N_SHADOW``, the shadow maps, 0 where
    absent)."""
    names = {
        k: int(v)
        for k, v in defines.items()
        if isinstance(v, (bool, int)) and not isinstance(v, float) and v is not False
    }
    names.setdefault("N_DIR", 0)
    names.setdefault("N_POINT", 0)
    names.setdefault("N_SPOT", 0)
    names.setdefault("N_SHADOW", 0)
    names["N_LIGHTS"] = names["N_DIR"] + names["N_POINT"] + names["N_SPOT"]
    return names


def expand_template(
    text: str, names: Mapping[str, int], name: str = "<text>"
) -> list[tuple[int, str]]:
    """The lines of ``text`` with its template loops unrolled, each with the number of the
    line of ``text`` it came from.

    A line whose first characters are ``$$`` is a statement: ``$$ for i in range(N)``
    (or ``range(a, b)``) repeats the lines up to its ``$$ endfor`` once per value of
    ``i``; loops nest. ``{{ expr }}`` in any other line is replaced by the value of an
    integer expression of the loop variables and ``names`` (``+ - * // %``, parentheses).
    Text with no ``$$`` line and no ``{{`` comes back unchanged.
    """
    lines = text.splitlines()
    # parse into nested blocks: a block is a list of (number, line) and (number, var, expr, block)
    root: list = []
    stack: list[tuple[list, int]] = [(root, 0)]
    for number, line in enumerate(lines, start=1):
        m = _STATEMENT.match(line)
        if not m:
            stack[-1][0].append((number, line))
            continue
        statement = m.group(1)
        where = f"{name}:{number}"
        loop = _FOR.match(statement)
        if loop:
            body: list = []
            stack[-1][0].append((number, loop.group(1), loop.group(2), body))
            stack.append((body, number))
        elif statement == "endfor":
            if len(stack) == 1:
                raise ShaderSourceError(f"{where}: $$ endfor without a $$ for")
            stack.pop()
        else:
            raise ShaderSourceError(
                f"{where}: unknown template statement {statement!r}; use "
                "'$$ for NAME in range(...)' and '$$ endfor'"
            )
    if len(stack) > 1:
        raise ShaderSourceError(f"{name}:{stack[-1][1]}: $$ for without a $$ endfor")

    out: list[tuple[int, str]] = []

    def emit(block: list, scope: Mapping[str, int]) -> None:
        for node in block:
            if len(node) == 2:
                number, line = node
                if "{{" in line:
                    where = f"{name}:{number}"

                    def value(m: re.Match, where: str = where) -> str:
                        (v,) = _arith(m.group(1), scope, where)
                        return str(v)

                    line = _VALUE.sub(value, line)
                out.append((number, line))
            else:
                number, var, expr, body = node
                bounds = _arith(expr, scope, f"{name}:{number}")
                if len(bounds) not in (1, 2):
                    raise ShaderSourceError(f"{name}:{number}: range takes one or two bounds")
                for k in range(*bounds):
                    emit(body, {**scope, var: k})

    emit(root, names)
    return out


#: with ``encode_lines``, file k's line n is written as line ``k * LINE_STRIDE + n``
LINE_STRIDE = 100000


def resolve_includes(
    name: str,
    read: Callable[[str], str],
    _stack: tuple[str, ...] = (),
    _ids: dict | None = None,
    encode_lines: bool = False,
    names: Mapping[str, int] | None = None,
) -> str:
    """Source of ``name`` with every ``#include`` expanded (and every file's template
    loops, :func:`expand_template`, with ``names``).

    ``read(name)`` returns a file's text (raise KeyError/FileNotFoundError when missing).
    Each file gets a source-string number in order of first inclusion (the main file 0);
    ``#line`` directives use it. ``encode_lines`` also folds that number into the line
    numbers (:data:`LINE_STRIDE`): Mesa reports some errors with source string 0 whatever
    file they are in, but always with the right line.
    """
    ids = {} if _ids is None else _ids
    if name in _stack:
        chain = " -> ".join((*_stack, name))
        raise ShaderSourceError(f"include cycle: {chain}")
    ids.setdefault(name, len(ids))
    try:
        text = read(name)
    except (KeyError, FileNotFoundError, OSError) as exc:
        where = f" (included from {_stack[-1]})" if _stack else ""
        raise ShaderSourceError(f"shader file {name!r} not found{where}") from exc
    base = LINE_STRIDE if encode_lines else 0
    out = []
    expected = 1  # the line number the compiler gives the next line
    for number, line in expand_template(text, names or {}, name):
        if number != expected:  # a loop's lines repeated: say where they come from
            out.append(f"#line {base * ids[name] + number} {ids[name]}")
        expected = number + 1
        m = _INCLUDE.match(line)
        if m:
            child = m.group(1)
            body = resolve_includes(child, read, (*_stack, name), ids, encode_lines, names)
            out.append(f"#line {base * ids[child] + 1} {ids[child]}")
            out.append(body)
            out.append(f"#line {base * ids[name] + number + 1} {ids[name]}")
        else:
            out.append(line)
    return "\n".join(out)


def stage_source(
    name: str,
    stage: str,
    defines: Mapping[str, object],
    read: Callable[[str], str],
    ids: dict[str, int] | None = None,
    encode_lines: bool = False,
) -> str:
    """The full source of one stage of program ``name`` for a variant.

    Line 1 is the file's ``#version``; then ``#define <stage>``, the variant defines, and
    ``#line 2 0``. ``ids``, when given, receives each file's source-string number (the
    first number of a compiler message's ``N:LINE``); ``encode_lines``: see
    :func:`resolve_includes`.
    """
    if stage not in STAGES:
        raise ShaderSourceError(f"unknown stage {stage!r}; use one of {STAGES}")
    text = resolve_includes(
        name, read, _ids=ids, encode_lines=encode_lines, names=template_names(defines)
    )
    first, _, rest = text.partition("\n")
    if not _VERSION.match(first):
        raise ShaderSourceError(f"{name}: line 1 must be the #version directive, got {first!r}")
    if stage in defines:
        raise ShaderSourceError(f"define {stage} is reserved for stage selection")
    head = [first.strip(), f"#define {stage}", *format_defines(defines), "#line 2 0"]
    return "\n".join(head) + "\n" + rest + "\n"


_DIRECTIVE = re.compile(r"^\s*#\s*(\w+)\s*(.*?)\s*$")
_TOKEN = re.compile(
    r"defined\s*\(\s*(\w+)\s*\)|defined\s+(\w+)|&&|\|\||!=|==|<=|>=|[<>!()+\-*]|\d+"
    r"|\w+"
)


def _evaluate(expr: str, macros: dict[str, str]) -> bool:
    """Value of a ``#if``/``#elif`` expression (defined(), integers, ! && || comparisons)."""
    out = []
    for m in _TOKEN.finditer(expr):
        tok = m.group(0)
        name = m.group(1) or m.group(2)
        if name:
            out.append("1" if name in macros else "0")
        elif tok == "&&":
            out.append(" and ")
        elif tok == "||":
            out.append(" or ")
        elif tok == "!":
            out.append(" not ")
        elif tok.isdigit() or tok in "()<>+-*" or tok in ("==", "!=", "<=", ">="):
            out.append(tok)
        else:  # a macro name: its value, recursively; undefined names are 0
            value = macros.get(tok, "0") or "1"
            out.append(f"({int(_evaluate(value, macros)) if not value.isdigit() else value})")
    try:
        return bool(eval("".join(out), {"__builtins__": {}}, {}))  # noqa: S307 - tokens only
    except SyntaxError as exc:
        raise ShaderSourceError(f"cannot evaluate #if {expr!r}") from exc


def specialize(source: str) -> str:
    """The source a compiler sees after conditionals: inactive ``#if`` blocks removed.

    Handles ``#if/#ifdef/#ifndef/#elif/#else/#endif`` and object-like ``#define``/``#undef``
    — what glshade's shaders use — so tests and ``glshade render --dump-shaders`` can show
    exactly which paths a variant compiles. ``#version``, ``#line`` and ``#define`` lines of
    active blocks are kept; the output still compiles.
    """
    macros: dict[str, str] = {}
    stack: list[list[bool]] = []  # [this branch active, some branch taken, parent active]
    active = True
    out = []
    for line in source.splitlines():
        m = _DIRECTIVE.match(line)
        if not m:
            if active:
                out.append(line)
            continue
        word, rest = m.group(1), m.group(2)
        if word in ("if", "ifdef", "ifndef"):
            if word == "if":
                cond = active and _evaluate(rest, macros)
            else:
                cond = active and ((rest.split()[0] in macros) == (word == "ifdef"))
            stack.append([cond, cond, active])
            active = cond
        elif word == "elif":
            top = stack[-1]
            cond = top[2] and not top[1] and _evaluate(rest, macros)
            top[0] = cond
            top[1] = top[1] or cond
            active = cond
        elif word == "else":
            top = stack[-1]
            top[0] = top[2] and not top[1]
            top[1] = True
            active = top[0]
        elif word == "endif":
            stack.pop()
            active = stack[-1][0] if stack else True
        elif active:
            if word == "define":
                name, _, value = rest.partition(" ")
                macros[name] = value.strip()
            elif word == "undef":
                macros.pop(rest.strip(), None)
            out.append(line)
    if stack:
        raise ShaderSourceError("unterminated #if block")
    return "\n".join(out) + "\n"
