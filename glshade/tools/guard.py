"""How the command line ends: one line on stderr and an exit status, never a traceback.

:func:`run_guarded` runs a command and turns everything a user or the environment can
cause into one line ``glshade: error: ...`` (or ``glshade: interrupted``) and a status:

====================================================  ======  ===========================
what happened                                         status  line
====================================================  ======  ===========================
success                                               0
a :class:`~glshade.errors.GlshadeError` (bad input)   2       ``glshade: error: <msg>``
an :class:`OSError` (a file, a full disk, stdout)     2       ``glshade: error: <file>: <why>``
out of memory (:class:`MemoryError`)                  2       ``glshade: error: out of memory ...``
Ctrl-C (SIGINT)                                       130     ``glshade: interrupted``
SIGTERM, SIGHUP                                       143/129 ``glshade: terminated (SIGTERM)``
the reader of stdout left (``| head``)                0       (nothing)
a bug (any other exception)                           70      ``glshade: internal error: ...``
====================================================  ======  ===========================

``--debug`` or ``GLSHADE_DEBUG=1`` prints the traceback above the line. SIGTERM and SIGHUP
are turned into :class:`Terminated` (a :class:`KeyboardInterrupt`), so a batch stops its
workers, removes its temporary files and finishes its manifest exactly as on Ctrl-C.
Standard output is wrapped so that its write errors say so (``cannot write to standard
output: No space left on device`` for ``--explain > /dev/full``) and flushed inside the
guard, not by the interpreter at exit; names that are not UTF-8 are written back as the
bytes they were (``surrogateescape``), as ``ls`` does.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator

from glshade.errors import GlshadeError
from glshade.tools.console import say

EXIT_ERROR = 2
EXIT_INTERNAL = 70  # EX_SOFTWARE (sysexits.h)


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised in the main thread so that cleanup runs as on Ctrl-C."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def signals_as_exceptions() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`Terminated` while inside (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    wanted = [signal.SIGTERM] + ([signal.SIGHUP] if hasattr(signal, "SIGHUP") else [])
    old = {s: signal.signal(s, _raise_terminated) for s in wanted}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _quiet_stdout() -> None:
    """Point fd 1 at /dev/null so the interpreter's last flush of stdout cannot fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _flush_stdout() -> None:
    if sys.stdout is not None:
        sys.stdout.flush()


def describe_os_error(exc: OSError) -> str:
    """``"<file>: <reason>"`` (both files of a rename), or the reason alone."""
    why = exc.strerror or str(exc)
    names = [os.fsdecode(n) for n in (exc.filename, exc.filename2) if n is not None]
    return f"{' -> '.join(names)}: {why}" if names else why


def prepare_streams() -> None:
    """Write file names that are not UTF-8 back as their bytes instead of failing."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)  # None, or not a TextIOWrapper
        if reconfigure is None:
            continue
        try:
            reconfigure(errors="surrogateescape")
        except (ValueError, OSError):  # closed
            pass


class OutputError(GlshadeError):
    """Standard output cannot be written (a full disk, a closed or broken descriptor)."""


class _Stdout:
    """``sys.stdout`` whose write errors say that they are standard output's (an OSError of
    a write has no file name); a reader that left (EPIPE) stays a BrokenPipeError."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def _call(self, name: str, *args):
        try:
            return getattr(self._stream, name)(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            why = describe_os_error(exc)
            raise OutputError(f"cannot write to standard output: {why}") from None

    def write(self, text: str) -> int:
        return self._call("write", text)

    def flush(self) -> None:
        self._call("flush")

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def run_guarded(command: Callable[[], int], debug: bool = False) -> int:
    """Run ``command()`` and return the process exit status (see the module's table)."""
    prepare_streams()
    real = sys.stdout
    if real is not None:
        sys.stdout = _Stdout(real)
    try:
        with signals_as_exceptions():
            code = int(command() or 0)
            _flush_stdout()  # a full or closed stdout is reported here, not at exit
        return code
    except BaseException as exc:  # noqa: BLE001 - the one place every end is decided
        if isinstance(exc, OutputError):
            _quiet_stdout()  # what is still buffered must not fail again at exit
        return _report(exc, debug)
    finally:
        sys.stdout = real


def _report(exc: BaseException, debug: bool) -> int:
    if isinstance(exc, SystemExit):
        raise exc
    if debug:
        with contextlib.suppress(Exception):
            traceback.print_exception(exc, file=sys.stderr)
    if isinstance(exc, Terminated):
        name = signal.Signals(exc.signum).name
        say(f"glshade: terminated ({name})")
        return 128 + exc.signum
    if isinstance(exc, KeyboardInterrupt):
        say("glshade: interrupted")
        return 128 + signal.SIGINT
    if isinstance(exc, BrokenPipeError) and exc.filename is None:
        _quiet_stdout()  # `glshade info | head`: the reader left; not an error of ours
        return 0
    if isinstance(exc, GlshadeError):
        say(f"glshade: error: {exc}")
        return EXIT_ERROR
    if isinstance(exc, OSError):
        say(f"glshade: error: {describe_os_error(exc)}")
        return EXIT_ERROR
    if isinstance(exc, MemoryError):
        say(
            "glshade: error: out of memory; use a smaller input, size or batch "
            "(GLSHADE_MAX_MEMORY sets the budget that input files are checked against)"
        )
        return EXIT_ERROR
    hint = "" if debug else " (run with --debug or GLSHADE_DEBUG=1 for the traceback)"
    say(f"glshade: internal error: {type(exc).__name__}: {exc}{hint}; please report it")
    return EXIT_INTERNAL
