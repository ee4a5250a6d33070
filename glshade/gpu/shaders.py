"""Where the GLSL files live, and the cache of compiled programs.

The shared shaders are the top-level ``shaders/`` folder of the source tree, installed
into the wheel as ``glshade/glsl/``; each method's own file comes from the method object
(:meth:`glshade.methods.Method.glsl_source`) and is included as ``"method.glsl"``; the
interface of the variant (its declarations and accessors) is written by
:class:`glshade.gpu.layout.Interface` and included as ``"interface.glsl"``.
Programs are cached per context by (program name, sorted defines); the defines name the
method.
"""

from __future__ import annotations

import re
from functools import cache
from importlib import resources

from glshade.errors import RenderError
from glshade.gpu import glsl_errors
from glshade.gpu.layout import INTERFACE_INCLUDE, Interface
from glshade.gpu.preprocess import ShaderSourceError, stage_source
from glshade.methods import registry

#: the include name under which a program reads its method's GLSL
METHOD_INCLUDE = "method.glsl"
#: the include name under which a program reads its method's lighting model
#: (``shaders/model.glsl`` includes it)
MODEL_INCLUDE = "lighting_model.glsl"


@cache
def read_shader(name: str) -> str:
    """Text of ``shaders/<name>``: the package ``glshade.glsl`` (the source tree's ``shaders/``
    folder, mapped by pyproject for editable and wheel installs alike)."""
    path = resources.files("glshade.glsl") / name
    if not path.is_file():
        raise FileNotFoundError(name)
    return path.read_text()


def _reader(defines: dict, stage: str):
    """``read(name)`` for one stage of a variant: the shared files, ``method.glsl`` as the
    GLSL of the method the defines select, and ``interface.glsl`` as the interface
    written for the defines."""
    method = None

    def read(name: str) -> str:
        nonlocal method
        if name == INTERFACE_INCLUDE:
            return Interface.of(defines).glsl(stage)
        if name not in (METHOD_INCLUDE, MODEL_INCLUDE):
            return read_shader(name)
        method = registry.method_for_defines(defines)
        own = name == METHOD_INCLUDE
        try:
            return method.glsl_source() if own else method.lighting_source()
        except (FileNotFoundError, OSError, ModuleNotFoundError) as exc:
            what = method.glsl_name if own else method.lighting_model.glsl_name
            kind = "GLSL file" if own else "lighting model's GLSL file"
            raise ShaderSourceError(
                f"method {method.name!r} ({method.origin}): its {kind} {what} cannot be "
                f"read ({exc})"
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
    out = {}
    for key, stage in (("vertex_shader", "VERTEX_SHADER"), ("fragment_shader", "FRAGMENT_SHADER")):
        numbers: dict[str, int] = {}
        read = _reader(defines, stage)
        try:
            out[key] = stage_source(name, stage, defines, read, numbers, encode_lines)
        except ShaderSourceError as exc:
            raise _placed(exc, defines) from None
        if ids is not None:
            ids[key] = numbers
    return out


def _own_files(method) -> dict[str, str]:
    """The include names of a method's own files -> how messages name them."""
    return {METHOD_INCLUDE: method.glsl_name, MODEL_INCLUDE: method.lighting_model.glsl_name}


def _placed(exc: ShaderSourceError, defines: dict) -> ShaderSourceError:
    """A preprocessing error (a template mistake) in a method's own file, naming the method
    and the file instead of its include name."""
    text = str(exc)
    try:
        method = registry.method_for_defines(defines)
    except registry.MethodError:
        return exc
    if text.startswith(f"method {method.name!r}"):
        return exc
    for include, file in _own_files(method).items():
        text = re.sub(rf"(?<![\w/.]){re.escape(include)}:", f"{file}:", text)
    return ShaderSourceError(f"method {method.name!r} ({method.origin}): {text}")


def compile_error(ctx, name: str, defines: dict) -> RenderError:
    """A RenderError for a program that failed to compile. Its first line names the
    method and the problem: at the method's own file and line where the mistake is a
    hook's signature or an input the method did not declare it needs, with what glshade
    expects (:mod:`glshade.gpu.glsl_errors`), else the compiler's first error; the
    compiler's messages follow on their own lines, each placed in its file (the method's
    own files for their lines). Compiles once more from line-encoded sources to place
    every message."""
    own: dict[str, str] = {}
    try:
        method = registry.method_for_defines(defines)
        who = f"method {method.name!r} ({method.origin})"
        files = _own_files(method)
        try:
            own[method.glsl_name] = method.glsl_source()
            if not method.lighting_model.stock:
                own[method.lighting_model.glsl_name] = method.lighting_source()
        except (FileNotFoundError, OSError, ModuleNotFoundError):
            pass  # it compiled far enough to fail: the reader had them
    except registry.MethodError:
        who, files = "the program", {}
    ids: dict = {}
    src = program_sources(name, defines, ids, encode_lines=True)
    names: dict[int, str] = {}
    for numbers in ids.values():
        for file, number in numbers.items():
            if file in files:
                names[number] = files[file]
            elif file == INTERFACE_INCLUDE:
                names[number] = f"{file} (generated by glshade/gpu/layout.py)"
            else:
                names[number] = f"shaders/{file}"
    try:
        ctx.program(**src).release()
        log = ["it compiles from the line-encoded sources; no location known"]
    except Exception as exc:  # moderngl raises a bare Error with the GL log
        log = glsl_errors.log_lines(glsl_errors.located(str(exc), names))
    hint = (
        "declare needs = frozenset({{'{need}'}}) on the method: glshade then declares it "
        "in every variant"
    )
    head, lines = glsl_errors.diagnose(who, log, own, hint)
    return RenderError("\n".join([head, *("  " + ln for ln in lines)]))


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
