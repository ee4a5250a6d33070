"""Where the GLSL files live, and the cache of compiled programs.

The shaders are the top-level ``shaders/`` folder of the source tree, installed into the
wheel as ``glshade/glsl/``. Programs are cached per context by
(program name, sorted defines).
"""

from __future__ import annotations

from functools import cache
from importlib import resources

from glshade.errors import RenderError
from glshade.gpu.preprocess import stage_source


@cache
def read_shader(name: str) -> str:
    """Text of ``shaders/<name>``: the package ``glshade.glsl`` (the source tree's ``shaders/``
    folder, mapped by pyproject for editable and wheel installs alike)."""
    path = resources.files("glshade.glsl") / name
    if not path.is_file():
        raise FileNotFoundError(name)
    return path.read_text()


def program_sources(name: str, defines: dict) -> dict[str, str]:
    """Vertex and fragment source of a variant, preprocessed."""
    return {
        "vertex_shader": stage_source(name, "VERTEX_SHADER", defines, read_shader),
        "fragment_shader": stage_source(name, "FRAGMENT_SHADER", defines, read_shader),
    }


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
            except Exception as exc:  # moderngl raises a bare Error with the GL log
                raise RenderError(
                    f"shader {name} failed to compile for defines {dict(key[1])}: {exc}"
                ) from exc
            self._programs[key] = prog
        return prog

    def __len__(self) -> int:
        return len(self._programs)

    def release(self) -> None:
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
