"""Reading input files safely: regular files only, and a memory budget checked first.

Every reader of a user's file (meshes, scene files, and whatever reads a path the user
gives) goes through :func:`read_regular_file` or :func:`regular_file`, so that:

- a FIFO, a device (``/dev/zero``, a symlink to it), a socket or a directory is refused
  with one line naming what it is, instead of hanging or reading without end; the file is
  opened with ``O_NONBLOCK`` and checked on the open descriptor (``fstat``), so a FIFO
  swapped in after a check cannot block either;
- a missing file, a broken symbolic link, a symbolic link loop and a permission problem
  are each reported as what they are (``os.path.exists`` says "no such file" for all);
- the bytes a reader is about to allocate are checked against the **memory budget**
  before allocating: :func:`memory_budget` is ``GLSHADE_MAX_MEMORY`` when set (bytes, or
  with a K/M/G/T suffix, powers of 1024), else half the machine's physical memory (at
  least 1 GiB). The error names both numbers and how to raise the budget.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Callable
from pathlib import Path

from glshade.errors import GlshadeError

__all__ = [
    "check_budget",
    "file_kind",
    "format_bytes",
    "memory_budget",
    "read_regular_file",
    "regular_file",
]

#: How much of a file :func:`read_regular_file` shows ``head_check``.
HEAD_BYTES = 1 << 16

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str:
    """What ``st_mode`` describes, in words ("a regular file", "a named pipe (FIFO)", ...)."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return "a regular file" if stat.S_ISREG(mode) else "not a regular file"


def _missing(path: Path, exc: OSError) -> str:
    """Why ``path`` cannot be opened, in words, from the OSError of ``stat``/``open``."""
    if exc.errno == errno.ELOOP:
        return "is a symbolic link loop (too many levels of symbolic links)"
    if exc.errno == errno.ENOENT and os.path.islink(path):
        try:
            target = os.readlink(path)
        except OSError:
            target = "?"
        return f"is a broken symbolic link (to {target}, which does not exist)"
    if exc.errno in (errno.ENOENT, errno.ENOTDIR):
        return "no such file"
    if exc.errno == errno.ENAMETOOLONG:
        return "the file name is too long"
    if exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    return f"cannot open it ({exc.strerror or exc})"


def regular_file(
    path: str | os.PathLike, what: str = "file", error: type[GlshadeError] = GlshadeError
) -> Path:
    """``path`` if it names a regular file (after symbolic links), else ``error``.

    Parameters
    ----------
    path : str or path-like
    what : str
        What the file is for, in messages ("mesh file", "scene file").
    error : GlshadeError subclass
        The class raised (e.g. MeshError, SceneError).

    Raises
    ------
    GlshadeError
        ``"<path>: no such file"``, ``"... is a symbolic link loop ..."``, ``"... is a
        named pipe (FIFO), not a regular mesh file"``, and so on.
    """
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise error(f"{path}: {_missing(path, exc)}") from None
    except ValueError as exc:  # an embedded NUL byte
        raise error(f"{path}: not a valid file name ({exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{path}: is {file_kind(st.st_mode)}, not a regular {what}")
    return path


def read_regular_file(
    path: str | os.PathLike,
    what: str = "file",
    error: type[GlshadeError] = GlshadeError,
    budget: int | None = None,
    head_check: Callable[[bytes, int], None] | None = None,
) -> bytes:
    """The bytes of the regular file ``path``, checked on the open descriptor.

    Parameters
    ----------
    path, what, error
        As for :func:`regular_file`.
    budget : int, optional
        Refuse a file larger than this many bytes (default: :func:`memory_budget`).
    head_check : callable, optional
        ``head_check(head, size)`` with the first :data:`HEAD_BYTES` bytes and the file's
        size, called before the rest is read: a header's declared counts can be priced
        before the file is in memory (it raises to refuse).

    Raises
    ------
    GlshadeError
        Not a regular file, cannot be opened or read, or larger than the budget.
    """
    path = Path(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    flags |= getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise error(f"{path}: {_missing(path, exc)}") from None
    except ValueError as exc:
        raise error(f"{path}: not a valid file name ({exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{path}: is {file_kind(st.st_mode)}, not a regular {what}")
        size = format_bytes(st.st_size)
        check_budget(st.st_size, f"{path}: reading the file ({size})", error, budget)
        if head_check is not None:
            head_check(os.pread(fd, HEAD_BYTES, 0), st.st_size)
    except BaseException:
        os.close(fd)
        raise
    with os.fdopen(fd, "rb") as f:
        try:
            return f.read()
        except OSError as exc:
            raise error(f"{path}: cannot read the file ({exc.strerror or exc})") from None


# --- the memory budget ---------------------------------------------------------------------


def _physical_memory() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return None


def memory_budget() -> int:
    """The bytes one input may make glshade allocate: ``GLSHADE_MAX_MEMORY`` when set,
    else half the physical memory (at least 1 GiB; 4 GiB where it cannot be asked)."""
    from glshade import env

    value = env.get("GLSHADE_MAX_MEMORY")
    if value is not None:
        return int(value)
    phys = _physical_memory()
    return max(1 << 30, phys // 2) if phys else 4 << 30


def format_bytes(n: float) -> str:
    """``1536`` -> ``"1.5 KiB"``; powers of 1024, three significant digits."""
    n = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} EiB"  # pragma: no cover


def check_budget(
    need: float,
    what: str,
    error: type[GlshadeError] = GlshadeError,
    budget: int | None = None,
) -> None:
    """Raise ``error`` if ``need`` bytes exceed the budget (default :func:`memory_budget`).

    ``what`` says what needs them (it starts the message, e.g. ``"big.ply: 20000000
    declared vertices"``); the message names both numbers and ``GLSHADE_MAX_MEMORY``.
    """
    limit = memory_budget() if budget is None else budget
    if need > limit:
        raise error(
            f"{what} needs about {format_bytes(need)}, more than the memory budget of "
            f"{format_bytes(limit)}; set GLSHADE_MAX_MEMORY (e.g. GLSHADE_MAX_MEMORY=64G) "
            "to allow more"
        )


# --- output folders --------------------------------------------------------------------------


def writable_folder(path: str | os.PathLike, option: str) -> Path:
    """Check, before any work, that ``path`` is (or can be made) a writable folder.

    Nothing is created: a missing folder is fine when its nearest existing parent is a
    writable folder (the writer creates it later).

    Raises
    ------
    GlshadeError
        ``"<option> <path>: exists and is not a directory"``, or the folder (or the parent
        it would be made in) is not writable.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise GlshadeError(f"{option} {path}: exists and is not a directory")
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise GlshadeError(f"{option} {path}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise GlshadeError(f"{option} {path}: {probe} is not writable")
    return path
