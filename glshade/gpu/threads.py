"""Which thread a GL context belongs to, and one process-wide renderer per thread.

An OpenGL context is current on one thread at a time, and EGL refuses to make a context
current on a second thread while the first still holds it (``EGL_BAD_ACCESS``); two threads
driving one context at once fail inside moderngl ("cannot create buffer"). So:

- an explicit :class:`~glshade.gpu.renderer.Renderer` belongs to the thread that made it,
  and a call from any other thread raises a :class:`~glshade.errors.RenderError` saying so
  (a lock and a make-current per call would serialise every render anyway, so threads
  would gain nothing over one renderer each, and each call would pay the switch);
- :func:`glshade.render` keeps one renderer per thread (:class:`PerThread`), so it works
  from any thread, and threads render at the same time (Mesa llvmpipe runs contexts in
  parallel).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Generic, TypeVar

from glshade.errors import RenderError

T = TypeVar("T")
K = TypeVar("K")


class Owner:
    """The thread an object was made on; :meth:`check` refuses every other thread."""

    def __init__(self) -> None:
        self.ident = threading.get_ident()
        self.name = threading.current_thread().name

    def check(self, what: str = "a Renderer") -> None:
        """Raise RenderError when called from a thread other than the owner's."""
        if threading.get_ident() != self.ident:
            here = threading.current_thread().name
            raise RenderError(
                f"{what} belongs to the thread that made it ({self.name!r}), not "
                f"{here!r}; make one Renderer per thread (glshade.render does that for you)"
            )


class PerThread(Generic[T, K]):
    """One object per thread, made on first use there by ``factory(key)`` and made again
    when ``stale(obj, key)`` says the one held no longer serves (released, or another
    backend asked for)."""

    def __init__(self, factory: Callable[[K], T], stale: Callable[[T, K], bool]) -> None:
        self._factory = factory
        self._stale = stale
        self._local = threading.local()

    def get(self, key: K) -> T:
        obj = getattr(self._local, "obj", None)
        if obj is None or self._stale(obj, key):
            old, self._local.obj = obj, None
            if old is not None:
                old.release()
            self._local.obj = obj = self._factory(key)
        return obj

    def peek(self) -> T | None:
        """This thread's object, or None when it has made none."""
        return getattr(self._local, "obj", None)
