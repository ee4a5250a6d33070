"""Messages on stderr that never stop the work.

A batch must not die because its progress line or a warning cannot be shown: stderr may
be closed (``2>&-``: ``sys.stderr`` is then ``None``), a full device (``2>/dev/full``) or
a pipe whose reader left. :func:`say` writes one line and, where that fails, drops it.
"""

from __future__ import annotations

import sys


def say(line: str, stream=None) -> bool:
    """Write ``line`` and a newline to ``stream`` (default ``sys.stderr``) and flush.

    Returns
    -------
    bool
        Whether it was written; ``False`` where the stream is missing, closed or full.
    """
    stream = sys.stderr if stream is None else stream
    if stream is None:
        return False
    try:
        stream.write(line + "\n")
        stream.flush()
    except (OSError, ValueError, AttributeError):  # full, closed, or not a stream
        return False
    return True


def flush_streams() -> bool:
    """Flush ``sys.stdout`` and ``sys.stderr`` (before a process ends with ``os._exit``,
    which flushes nothing); whether both were flushed (``False`` where one is closed or
    its device full: what it still held is lost, as at any exit)."""
    ok = True
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):  # full, or closed
            ok = False
    return ok
