"""Where the GLSL files live, and the cache of compiled programs.

The shaders are the top-level ``shaders/`` folder of the source tree, installed into the
wheel as ``glshade/glsl/``. Programs are cached per context by
(program name, sorted defines).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from .errors import RenderError
from .preprocess import stage_source

_SOURCE_TREE = Path(__file__).resolve().parent.parent / "shaders"
_INSTALLED = Path(__file__).resolve().parent / "glsl"


@cache
def read_shader(name: str) -> str:
    """Text of ``shaders/<name>`` from the source tree or the installed package."""
    folder = _SOURCE_TREE if (_SOURCE_TREE / "shade.glsl").is_file() else _INSTALLED
    path = folder / name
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
