"""What a mesh file may refer to, and what happens when something it names is unusable.

**Lenient by default, strict on request.** A material library (``mtllib``) or a texture
that is missing, cannot be decoded, or lies outside the model's folder is, by default,
*dropped*: one warning line (a :class:`MeshWarning`, which the command line prints as
``glshade: warning: ...``) names the file and what is used instead (the material's
colour), and the part's report lists it under "ignored" with the reason. Under
``strict`` each of these is a one-line :class:`~glshade.errors.MeshError` instead.
``strict`` comes from, in order: the caller (``load_meshes(..., strict=True)``, a scene's
``strict = true``), :func:`active` (the command line's ``--strict``), ``GLSHADE_STRICT``.

**Files outside the model's folder.** A model file is read together with the files it
names, and only those inside the folder the model file lies in (or its subfolders),
after resolving ``..``, absolute paths and symbolic links (``os.path.realpath``). A
service rendering uploaded models can then let users upload a folder and know that no
model reads ``/etc/passwd`` or a neighbour's upload, whatever its ``mtllib`` or glTF
``uri`` says. ``allow_outside`` (``--allow-outside``) lifts the rule for trusted files.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from glshade.errors import MeshError


class MeshWarning(UserWarning):
    """Something a mesh file names was dropped (lenient loading); the message is one line."""


@dataclass(frozen=True)
class Policy:
    """How a mesh file's references are treated (see the module notes).

    Attributes
    ----------
    strict : bool
        A dropped reference is an error instead of a warning.
    allow_outside : bool
        Files outside the model's folder may be read.
    """

    strict: bool = False
    allow_outside: bool = False


_ACTIVE: contextvars.ContextVar[Policy | None] = contextvars.ContextVar(
    "glshade_policy", default=None
)


@contextlib.contextmanager
def active(strict: bool | None = None, allow_outside: bool | None = None) -> Iterator[None]:
    """Within the ``with`` block, loads that are not told otherwise use these settings
    (None keeps the current one)."""
    base = current()
    token = _ACTIVE.set(
        Policy(
            base.strict if strict is None else bool(strict),
            base.allow_outside if allow_outside is None else bool(allow_outside),
        )
    )
    try:
        yield
    finally:
        _ACTIVE.reset(token)


def current(strict: bool | None = None, allow_outside: bool | None = None) -> Policy:
    """The policy in force: the arguments where given, else :func:`active`'s, else
    ``GLSHADE_STRICT`` (and files outside the folder refused)."""
    got = _ACTIVE.get()
    if got is None:
        from glshade import env

        got = Policy(strict=bool(env.get("GLSHADE_STRICT")))
    return Policy(
        got.strict if strict is None else bool(strict),
        got.allow_outside if allow_outside is None else bool(allow_outside),
    )


def printable(text: str) -> str:
    """``text`` with control characters, newlines and escape codes written as Python
    escapes (``\\n``, ``\\x1b``), so a name taken from a file prints on one line and
    cannot drive the terminal."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class Loader:
    """The references one model file makes: resolves them under the policy and collects
    what was dropped.

    Parameters
    ----------
    path : Path
        The model file.
    policy : Policy
    """

    def __init__(self, path: Path, policy: Policy) -> None:
        self.path = path
        self.policy = policy
        self.folder = Path(os.path.realpath(path.parent))
        self.dropped: list[str] = []  # "what (why)", for the report's "ignored"

    def drop(self, what: str, why: str, instead: str) -> None:
        """A reference is unusable: MeshError under ``strict``, else a warning and a note.

        ``what`` names it (``"map_Kd tex.png"``), ``why`` says what is wrong, ``instead``
        what is used in its place."""
        if self.policy.strict:
            raise MeshError(f"{self.path}: {what}: {why}")
        self.dropped.append(f"{what} ({why}; {instead})")
        warnings.warn(f"{self.path}: {what}: {why}; {instead}", MeshWarning, stacklevel=3)

    def resolve(self, name: str, base: Path | None = None) -> tuple[Path | None, str]:
        """The path a reference ``name`` (relative to ``base``, default the model's
        folder) names, and "" — or None and why it may not be read."""
        base = self.path.parent if base is None else base
        target = Path(name) if os.path.isabs(name) else base / name
        if self.policy.allow_outside:
            return target, ""
        try:
            real = Path(os.path.realpath(target))
        except (OSError, ValueError) as exc:
            return None, f"cannot resolve the path ({exc})"
        if real != self.folder and self.folder not in real.parents:
            return None, (
                f"{target} is outside the model's folder {self.folder} (allow it with "
                "--allow-outside)"
            )
        return target, ""
