"""Files in and out safely: input read from regular files only with a memory budget
checked first, and output written atomically.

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

Writes (:func:`atomic_write`, which every image and report writer uses) are atomic: the
bytes go to a hidden temporary file ``.NAME.XXXXXXXX.tmp`` in the destination directory,
which then replaces the destination with :func:`os.replace`. On Linux the bytes first go
to a file without a name (``O_TMPFILE``), which gets the temporary name only once they are
all written: a process killed while writing (SIGKILL too) leaves no file behind. On any
failure the temporary file is removed and an existing destination is left untouched. A
missing parent directory is created (``mkdir(parents=True)``); a path that cannot be
written raises
:class:`~glshade.errors.GlshadeError` naming it. :func:`tempfile.mkstemp` is not used: it
creates the file with mode 0600 (an output should get ``0o666`` minus the umask, as
``open(path, "wb")`` gives, and reading the umask is not thread-safe), and its names
neither keep within ``NAME_MAX`` for a long destination name nor follow the pattern that
:func:`remove_temporaries` recognises after a killed process.
"""

from __future__ import annotations

import errno
import os
import secrets
import stat
import threading
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import BinaryIO

from glshade.errors import GlshadeError

__all__ = [
    "atomic_write",
    "check_budget",
    "discard_pending_writes",
    "file_kind",
    "format_bytes",
    "memory_budget",
    "read_regular_file",
    "regular_file",
    "remove_temporaries",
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


# --- atomic writes -----------------------------------------------------------------------


def atomic_write(path: str | Path, write: Callable[[BinaryIO], object]) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then move it into place.

    Parameters
    ----------
    path : str or Path
        The destination; missing parent directories are made.
    write : callable
        Writes the file's bytes to the binary file object it is given.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    GlshadeError
        ``path`` is not a file name, or its directory or the file cannot be written (an
        existing file is then left as it was).
    """
    path = Path(path)
    if path.name in ("", ".", ".."):
        raise GlshadeError(f"cannot write {str(path)!r}: not a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as e:
        raise GlshadeError(
            f"cannot create the directory {path.parent} for {path}: "
            f"{getattr(e, 'strerror', None) or e}"
        ) from None
    fd = _unnamed(path.parent)
    if fd is not None:  # nothing of it is left on disk if this process dies while writing
        return _write_unnamed(fd, path, write)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = path.with_name(_temp_name(path.name))
        try:
            with _PENDING_LOCK:  # a stopping process (discard_pending_writes) makes no more
                _PENDING.add(tmp)
                fd = os.open(tmp, flags, 0o666)  # 0o666 minus umask, like open(path, "wb")
            break
        except FileExistsError:
            _PENDING.discard(tmp)
            continue
        except OSError as e:
            _PENDING.discard(tmp)
            raise GlshadeError(f"cannot write {path}: {e.strerror or e}") from None
    else:  # pragma: no cover - 100 random name collisions
        raise GlshadeError(f"cannot write {path}: no free temporary file name")
    done = False
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
        done = True
    except OSError as e:
        raise GlshadeError(f"cannot write {path}: {e.strerror or e}") from None
    finally:
        if not done:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        _PENDING.discard(tmp)
    return path


def _unnamed(folder: Path) -> int | None:
    """A file without a name in ``folder`` (Linux's ``O_TMPFILE``), open for writing with
    mode 0o666 minus the umask; None where the system, the file system or ``/proc`` (which
    gives it its name at the end) lacks it: the caller then writes a named temporary."""
    flag = getattr(os, "O_TMPFILE", 0)
    if not flag or not os.path.isdir("/proc/self/fd"):
        return None
    try:
        return os.open(folder, os.O_WRONLY | flag, 0o666)
    except OSError:  # not supported here, or not allowed: the named way says which
        return None


def _link(fd: int, name: Path) -> None:
    """Give the unnamed file ``fd`` the name ``name``: ``linkat`` of its ``/proc/self/fd``
    entry with ``AT_SYMLINK_FOLLOW`` (a directory descriptor makes :func:`os.link` call
    ``linkat``; without one it calls ``link``, which does not follow the entry)."""
    folder = os.open(name.parent, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.link(f"/proc/self/fd/{fd}", name.name, dst_dir_fd=folder, follow_symlinks=True)
    finally:
        os.close(folder)


def _write_unnamed(fd: int, path: Path, write: Callable[[BinaryIO], object]) -> Path:
    """:func:`atomic_write` through the unnamed file ``fd``: the bytes are written, then
    the file is given its hidden temporary name (``linkat`` through ``/proc/self/fd``)
    and moved into place, so a named temporary exists only between those two calls and a
    process killed while writing (SIGKILL included) leaves nothing behind."""
    tmp = path.with_name(_temp_name(path.name))
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            with _PENDING_LOCK:  # a stopping process (discard_pending_writes) makes no more
                _PENDING.add(tmp)
                for attempt in range(3):
                    try:
                        _link(f.fileno(), tmp)
                        break
                    except FileNotFoundError:
                        # an unnamed file leaves its folder empty, so another process
                        # may remove the folder while this one writes: make it again
                        if attempt == 2:
                            raise
                        path.parent.mkdir(parents=True, exist_ok=True)
        os.replace(tmp, path)
    except OSError as e:
        if tmp in _PENDING:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        raise GlshadeError(f"cannot write {path}: {e.strerror or e}") from None
    finally:
        _PENDING.discard(tmp)
    return path


#: Temporary files of the writes in progress in this process (see discard_pending_writes).
_PENDING: set[Path] = set()
_PENDING_LOCK = threading.RLock()

#: The longest file name most file systems take (bytes); the temporary name stays within.
NAME_MAX = 255


def _temp_name(name: str) -> str:
    """A hidden, random temporary name beside ``name``: ``.NAME.XXXXXXXX.tmp``, with NAME
    cut (at a character) so that the whole stays within :data:`NAME_MAX` bytes even when
    ``name`` itself is near the limit."""
    tag = f".{secrets.token_hex(4)}.tmp"
    while len(os.fsencode("." + name + tag)) > NAME_MAX and name:
        name = name[:-1]
    return "." + name + tag


def remove_temporaries(outputs: Iterable[str | os.PathLike]) -> list[Path]:
    """Remove the temporary files that atomic writes of ``outputs`` (paths) left behind
    in another process that died mid-write (SIGKILL leaves no time to clean up): the
    ``.NAME.XXXXXXXX.tmp`` files beside each output whose NAME starts with the output's
    stem (so a job's extra outputs, ``stem_depth.png``, are covered too). Call it only once
    no process can still be writing them. Returns what was removed."""
    removed = []
    by_dir: dict[Path, set[str]] = {}
    for out in outputs:
        out = Path(out)
        by_dir.setdefault(out.parent, set()).add(out.stem)
    for folder, stems in by_dir.items():
        try:
            names = os.listdir(folder)
        except OSError:
            continue
        for n in names:
            tag = n[-13:]
            if not (n.startswith(".") and len(n) > 14 and tag.endswith(".tmp")):
                continue
            if not (tag[0] == "." and all(c in "0123456789abcdef" for c in tag[1:9])):
                continue
            base = n[1:-13]
            if any(base.startswith(st) or st.startswith(base) for st in stems):
                try:
                    os.unlink(folder / n)
                    removed.append(folder / n)
                except OSError:
                    pass
    return removed


def discard_pending_writes() -> None:
    """Remove the temporary files of the atomic writes in progress in this process.

    For a signal handler that ends the process with :func:`os._exit` (which skips the
    ``finally`` clauses that normally remove them), as batch's pool workers do on SIGTERM.
    The lock stays held: no other thread of this process starts a temporary file after.
    """
    _PENDING_LOCK.acquire(timeout=2.0)
    for tmp in list(_PENDING):
        try:
            os.unlink(tmp)
        except OSError:
            pass
