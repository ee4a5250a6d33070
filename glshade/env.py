"""Every ``GLSHADE_*`` environment variable, read and validated in one place.

Each variable is declared once in :data:`VARIABLES` with its parser, its default and a
sentence naming the allowed values. Code reads a variable with :func:`get` (the value as
its type, validated at each call, so a test's ``monkeypatch.setenv`` takes effect) and
never through ``os.environ`` directly. A value that is not allowed raises
:class:`~glshade.errors.EnvError` with one line that names the variable, the value and the
allowed values. :func:`check` validates every set ``GLSHADE_*`` variable at once, and
refuses names that are not declared (a typo such as ``GLSHADE_BAKEND``), listing the known
ones.

An unset variable and one set to the empty string (or only blanks) both mean its default.

To add a variable, add one :func:`declare` call below (keep them sorted by name) and a row
to the table of :func:`describe`'s users (``docs/testing.md``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from glshade.errors import EnvError

__all__ = ["VARIABLES", "Variable", "check", "declare", "describe", "get"]

PREFIX = "GLSHADE_"

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


@dataclass(frozen=True)
class Variable:
    """One environment variable: how to read it and what it may be.

    Attributes
    ----------
    name : str
        The full name, ``GLSHADE_...``.
    parse : callable
        ``parse(text) -> value``: the stripped, non-empty text to the value; raises
        ``ValueError`` for a value that is not allowed.
    default : Any
        The value when the variable is unset or empty.
    allowed : str
        The allowed values, as the error message lists them.
    doc : str
        What the variable does (one sentence).
    """

    name: str
    parse: Callable[[str], Any]
    default: Any
    allowed: str
    doc: str

    def read(self, environ: Mapping[str, str] | None = None) -> Any:
        """The variable's value in ``environ`` (default ``os.environ``), validated."""
        environ = os.environ if environ is None else environ
        raw = environ.get(self.name)
        if raw is None or not raw.strip():
            return self.default
        try:
            return self.parse(raw.strip())
        except ValueError:
            raise EnvError(f"{self.name}={raw!r} is not allowed; use {self.allowed}") from None


VARIABLES: dict[str, Variable] = {}


def declare(
    name: str, parse: Callable[[str], Any], default: Any, allowed: str, doc: str
) -> Variable:
    """Declare a ``GLSHADE_*`` variable (see :class:`Variable`); returns it."""
    if not name.startswith(PREFIX):
        raise ValueError(f"{name}: glshade's environment variables start with {PREFIX}")
    if name in VARIABLES:
        raise ValueError(f"{name} is declared twice")
    var = Variable(name, parse, default, allowed, doc)
    VARIABLES[name] = var
    return var


def get(name: str, environ: Mapping[str, str] | None = None) -> Any:
    """The validated value of the declared variable ``name``.

    Parameters
    ----------
    name : str
        A name declared in :data:`VARIABLES`.
    environ : mapping, optional
        Where to read it; default ``os.environ`` (read at each call).

    Raises
    ------
    EnvError
        The value is not one of the allowed values.
    """
    try:
        var = VARIABLES[name]
    except KeyError:
        raise KeyError(f"{name} is not a declared glshade environment variable") from None
    return var.read(environ)


def check(environ: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Validate every ``GLSHADE_*`` variable that is set.

    Returns
    -------
    dict
        Name to validated value, for each declared variable (defaults included).

    Raises
    ------
    EnvError
        A set variable that is not declared (naming the declared ones), or a value that is
        not allowed.
    """
    environ = os.environ if environ is None else environ
    unknown = sorted(k for k in environ if k.startswith(PREFIX) and k not in VARIABLES)
    if unknown:
        raise EnvError(
            f"unknown environment variable {unknown[0]}; glshade reads "
            + ", ".join(sorted(VARIABLES))
        )
    return {name: var.read(environ) for name, var in sorted(VARIABLES.items())}


def describe() -> list[tuple[str, str, str]]:
    """``(name, allowed values, what it does)`` of every declared variable, sorted."""
    return [(v.name, v.allowed, v.doc) for _, v in sorted(VARIABLES.items())]


# --- parsers -------------------------------------------------------------------------------


def _choice(*values: str) -> Callable[[str], str]:
    def parse(text: str) -> str:
        low = text.lower()
        if low not in values:
            raise ValueError(text)
        return low

    return parse


def _flag(text: str) -> bool:
    low = text.lower()
    if low in _TRUE:
        return True
    if low in _FALSE:
        return False
    raise ValueError(text)


def _positive_int(text: str) -> int:
    value = int(text)  # ValueError for "many", "2.5"
    if value < 1:
        raise ValueError(text)
    return value


def _index(text: str) -> int:
    value = int(text)  # ValueError for "one", "1.5"
    if value < 0:
        raise ValueError(text)
    return value


def _update_mode(text: str) -> str | None:
    modes = {"1": "all", "all": "all", "missing": "missing", "0": None}
    try:
        return modes[text.lower()]
    except KeyError:
        raise ValueError(text) from None


_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def _bytes(text: str) -> int:
    """``"8G"``, ``"512M"``, ``"4GiB"``, ``"1e9"``, ``"1000000"`` -> bytes (> 0)."""
    t = text.strip().upper().removesuffix("IB").removesuffix("B")
    unit = t[-1:] if t[-1:] in _UNITS and t[-1:] else ""
    number = float(t[: len(t) - len(unit)] if unit else t)  # ValueError for "lots"
    value = number * _UNITS[unit]
    if not (value >= 1 and value < 1 << 62):  # also refuses NaN
        raise ValueError(text)
    return int(value)


_FLAG_ALLOWED = "1 or 0 (also true/false, yes/no, on/off)"

# --- the variables (sorted by name) ---------------------------------------------------------

declare(
    "GLSHADE_BACKEND",
    _choice("auto", "egl", "osmesa"),
    "auto",
    "one of: auto, egl, osmesa",
    "The headless GL backend the pytest plugin's renderer uses (auto: EGL, then OSMesa).",
)
declare(
    "GLSHADE_DEBUG",
    _flag,
    False,
    _FLAG_ALLOWED,
    "1: the command line prints the Python traceback of an error (as --debug does).",
)
declare(
    "GLSHADE_EGL_DEVICE",
    _index,
    None,
    "a whole number from 0 up (unset: the EGL driver's first device)",
    "The EGL device (GPU) glshade renders on, as --device N; `glshade info` lists them.",
)
declare(
    "GLSHADE_MAX_MEMORY",
    _bytes,
    None,
    "a number of bytes, optionally with K, M, G or T (powers of 1024), e.g. 8G",
    "The memory budget of one input file (unset: half the physical memory, at least 1 GiB);"
    " a file whose declared contents need more is refused before anything is allocated.",
)
declare(
    "GLSHADE_MESH_READER",
    _choice("auto", "trimesh"),
    "auto",
    "one of: auto, trimesh",
    "Who parses OBJ and PLY files: auto (glshade's numpy reader where it reads the file"
    " exactly as trimesh would, else trimesh) or trimesh (always).",
)
declare(
    "GLSHADE_REQUIRE_GL",
    _flag,
    False,
    _FLAG_ALLOWED,
    "1: tests that need GL fail, instead of being skipped, where no GL context can be made.",
)
declare(
    "GLSHADE_STRICT",
    _flag,
    False,
    _FLAG_ALLOWED,
    "1: a missing material library or texture, or one outside the model's folder, is an"
    " error (as --strict does) instead of a warning and the material's colour.",
)
declare(
    "GLSHADE_THREADS",
    _positive_int,
    None,
    "a whole number from 1 up (unset: the usable CPUs, at most 8)",
    "Threads of the CPU-side setup (1 runs it in the calling thread).",
)
declare(
    "GLSHADE_UPDATE_GOLDENS",
    _update_mode,
    None,
    "1 or all (write every golden), missing (write only absent ones), or 0",
    "As pytest --glshade-update[=missing]: write goldens instead of comparing.",
)
