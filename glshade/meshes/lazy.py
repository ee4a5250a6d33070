"""trimesh, imported only when a mesh file is read or a mesh built with it.

trimesh brings scipy and networkx (seconds on a loaded machine), which ``glshade --help``
and a builtin render do not need. Imported late, the import can meet a Ctrl-C or a
SIGTERM, and trimesh wraps its optional imports in ``except BaseException``, which would
swallow the ``KeyboardInterrupt`` or the command line's ``Terminated``: the signals are
therefore held for the import (a handler that only records them) and raised again right
after it, where the command line's own handlers see them.
"""

from __future__ import annotations

import importlib
import signal
import sys
import threading
from types import ModuleType

_HELD = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


def import_trimesh(module: str = "trimesh") -> ModuleType:
    """``importlib.import_module(module)`` (``"trimesh"``, ``"trimesh.creation"``) with
    SIGINT, SIGTERM and SIGHUP held until it returns, then raised again, so that none is
    lost inside trimesh's import (see the module notes)."""
    if module in sys.modules or threading.current_thread() is not threading.main_thread():
        return importlib.import_module(module)  # Python runs handlers in the main thread
    got: list[int] = []
    old = {}
    for sig in _HELD:
        current = signal.getsignal(sig)
        if current is not None:  # None: a handler not set from Python, left alone
            old[sig] = signal.signal(sig, lambda signum, frame: got.append(signum))
    try:
        return importlib.import_module(module)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        for sig in dict.fromkeys(got):
            signal.raise_signal(sig)
