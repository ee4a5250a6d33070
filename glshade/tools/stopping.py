"""Cleanup that a second Ctrl-C (or SIGTERM) must not cut short.

A batch that stops waits for its writes in flight and then settles its manifest; an
interrupt landing inside that work would leave a file written after the manifest was
settled, or the manifest half settled. :func:`uninterrupted` runs such work to its end.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable

from glshade.tools import guard
from glshade.tools.guard import Terminated

_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


def uninterrupted(fn: Callable[[], None], reraise: bool = True) -> None:
    """Call ``fn()`` to its end despite Ctrl-C, SIGTERM and SIGHUP.

    In the main thread those signals (where they would raise an interrupt) are only
    noted while ``fn`` runs; an interrupt that still lands inside it (before the handlers
    are in place, or raised by ``fn`` itself) makes ``fn`` run again, so ``fn`` must be
    safe to call again (it finishes what an
    earlier call left). Afterwards the first interrupt seen is raised
    (:class:`KeyboardInterrupt`, or :class:`~glshade.tools.guard.Terminated` for SIGTERM
    and SIGHUP) unless ``reraise`` is false: the caller is already stopping on one.
    """
    seen: list[BaseException] = []

    def note(signum: int, frame: object) -> None:
        seen.append(KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum))

    old: dict = {}
    try:
        if threading.current_thread() is threading.main_thread():
            for s in _SIGNALS:  # only those that would raise here (not SIG_IGN, not a
                # pool worker's own SIGTERM handler)
                if signal.getsignal(s) in (signal.default_int_handler, guard._raise_terminated):
                    old[s] = signal.signal(s, note)
        while True:
            try:
                fn()
                break
            except KeyboardInterrupt as exc:
                seen.append(exc)
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
    if seen and reraise:
        raise seen[0]
