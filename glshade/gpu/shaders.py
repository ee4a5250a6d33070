"""Where the GLSL files live, and the cache of compiled programs.

The shared shaders are the top-level ``shaders/`` folder of the source tree, installed
into the wheel as ``glshade/glsl/``; each method's own file comes from the method object
(:meth:`glshade.methods.Method.glsl_source`) and is included as ``"method.glsl"``.
Programs are cached per context by (program name, sorted defines); the defines name the
method.
"""

from __future__ import annotations

import re
from functools import cache
from importlib import resources

from glshade.errors import RenderError
from glshade.gpu.preprocess import LINE_STRIDE, ShaderSourceError, stage_source
from glshade.methods import registry

#: the include name under which a program reads its method's GLSL
METHOD_INCLUDE = "method.glsl"
_LOCATION = re.compile(r"\b(\d+):(\d+)\((\d+)\)")


@cache
def read_shader(name: str) -> str:
    """Text of ``shaders/<name>``: the package ``glshade.glsl`` (the source tree's ``shaders/``
    folder, mapped by pyproject for editable and wheel installs alike)."""
    path = resources.files("glshade.glsl") / name
    if not path.is_file():
        raise FileNotFoundError(name)
    return path.read_text()


def _reader(defines: dict):
    """``read(name)`` for a variant: the shared files, and ``method.glsl`` as the GLSL of
    the method the defines select."""
    method = None

    def read(name: str) -> str:
        nonlocal method
        if name != METHOD_INCLUDE:
            return read_shader(name)
        method = registry.method_for_defines(defines)
        try:
            return method.glsl_source()
        except (FileNotFoundError, OSError, ModuleNotFoundError) as exc:
            raise ShaderSourceError(
                f"method {method.name!r} ({method.origin}): its GLSL file "
                f"{method.glsl_name} cannot be read ({exc})"
            ) from None

    return read


def program_sources(
    name: str,
    defines: dict,
    ids: dict[str, dict[str, int]] | None = None,
    encode_lines: bool = False,
) -> dict[str, str]:
    """Vertex and fragment source of a variant, preprocessed. ``ids``, when given,
    receives per stage keyword each file's source-string number; ``encode_lines`` folds
    it into the line numbers (see :func:`glshade.gpu.preprocess.resolve_includes`)."""
    read = _reader(defines)
    out = {}
    for key, stage in (("vertex_shader", "VERTEX_SHADER"), ("fragment_shader", "FRAGMENT_SHADER")):
        numbers: dict[str, int] = {}
        out[key] = stage_source(name, stage, defines, read, numbers, encode_lines)
        if ids is not None:
            ids[key] = numbers
    return out


def _located(log: str, names: dict[int, str]) -> str:
    """A compiler log of line-encoded sources with each ``N:LINE(COL)`` written as
    ``file:line(col)``."""

    def sub(m: re.Match) -> str:
        number, line = divmod(int(m.group(2)), LINE_STRIDE)
        name = names.get(number)
        return f"{name}:{line}({m.group(3)})" if name else m.group(0)

    return _LOCATION.sub(sub, log)


def compile_error(ctx, name: str, defines: dict) -> RenderError:
    """A RenderError for a program that failed to compile: it names the method and, for
    each compiler message, the file and line it points at (the method's own file for its
    own lines). Compiles once more from line-encoded sources to place every message."""
    try:
        method = registry.method_for_defines(defines)
        who = f"method {method.name!r} ({method.origin})"
        own = method.glsl_name
    except registry.MethodError:
        who, own = "the program", METHOD_INCLUDE
    ids: dict = {}
    src = program_sources(name, defines, ids, encode_lines=True)
    names: dict[int, str] = {}
    for numbers in ids.values():
        for file, number in numbers.items():
            names[number] = own if file == METHOD_INCLUDE else f"shaders/{file}"
    try:
        ctx.program(**src).release()
        log = "it compiles from the line-encoded sources; no location known"
    except Exception as exc:  # moderngl raises a bare Error with the GL log
        text = str(exc).replace("GLSL Compiler failed", "").replace("=" * 15, "")
        log = " ".join(text.split())
    return RenderError(f"{who}: GLSL compile failed: {_located(log, names)}")


class ProgramCache:
    """Compiled programs of one context keyed by (name, sorted defines)."""

    def __init__(self, ctx) -> None:
        self.ctx = ctx
        self._programs: dict = {}

    @staticmethod
    def key(name: str, defines: dict) -> tuple:
        return (name, tuple(sorted(defines.items())))

    def get(self, name: str, defines: dict):
        key = self.key(name, defines)
        prog = self._programs.get(key)
        if prog is None:
            src = program_sources(name, defines)
            try:
                prog = self.ctx.program(**src)
            except Exception:  # moderngl raises a bare Error with the GL log
                raise compile_error(self.ctx, name, defines) from None
            self._programs[key] = prog
        return prog

    def __len__(self) -> int:
        return len(self._programs)

    def release(self) -> None:
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
