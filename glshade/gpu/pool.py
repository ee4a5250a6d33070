"""Buffers kept for the next prepare: a released scene's large vertex buffers, written
into again instead of allocated anew.

A fresh buffer costs the driver's allocation and the first touch of every page of it:
about 1 ms a MiB on a virtual machine where a page fault is slow (``docs/performance.md``,
"Setup"), against about 0.15 ms a MiB to write into a buffer that has its pages already.
A renderer that prepares scene after scene of a similar size (a dataset loop, a sweep of
methods over one mesh, :meth:`~glshade.Renderer.render` called in turn) writes each into
the buffers of the one before, as PyTorch's caching allocator keeps freed device memory.

What is kept is bounded: only buffers of at least :data:`MIN_BYTES` (smaller ones cost
little to make), reused only for data of at least half their size, and held from a
scene's release until the end of the next prepare, which releases what it did not take
(and a prepare that finds none that fits releases them all before it allocates, so that
two scenes' buffers are never alive at once where one would do).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import moderngl
    import numpy as np

#: Buffers smaller than this are made and released as they come (their pages cost little).
MIN_BYTES = 4 << 20


class BufferPool:
    """Released vertex buffers of one context, kept for the next prepare to write into."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self._ctx = ctx
        self._free: list[moderngl.Buffer] = []
        self._closed = False

    def __len__(self) -> int:
        return len(self._free)

    @property
    def nbytes(self) -> int:
        """Bytes held."""
        return sum(b.size for b in self._free)

    def objects(self) -> list[moderngl.Buffer]:
        """The buffers held."""
        return list(self._free)

    def buffer(self, data: np.ndarray) -> moderngl.Buffer:
        """A buffer holding ``data`` at its start: a kept one of at least its size and at
        most twice it (the smallest such), written into; else a new one made with it,
        after every kept buffer was released (none fits: they belong to another scene)."""
        buf = self._take(int(data.nbytes))
        if buf is None:
            return self._ctx.buffer(data)  # made with its data: no second copy
        buf.write(data)
        return buf

    def reserve(self, n: int) -> moderngl.Buffer:
        """A buffer of at least ``n`` bytes for the caller to write (its values undefined):
        a kept one as :meth:`buffer` chooses, else a new one."""
        buf = self._take(n)
        return self._ctx.buffer(reserve=n) if buf is None else buf

    def _take(self, n: int) -> moderngl.Buffer | None:
        """The smallest kept buffer of ``n`` to ``2 n`` bytes, out of the pool; None when
        there is none (every kept one is then released) or ``n`` is under MIN_BYTES."""
        if n < MIN_BYTES:
            return None
        fits = [b for b in self._free if n <= b.size <= 2 * n]
        if not fits:
            self.clear()
            return None
        buf = min(fits, key=lambda b: b.size)
        self._free.remove(buf)
        return buf

    def give(self, buf: moderngl.Buffer) -> None:
        """Take back a buffer its draw no longer needs (kept when it is large enough, else
        released; always released once the pool is closed)."""
        if buf.size >= MIN_BYTES and not self._closed:
            self._free.append(buf)
        else:
            buf.release()

    def clear(self) -> None:
        """Release every buffer held."""
        free, self._free = self._free, []
        for buf in free:
            buf.release()

    def close(self) -> None:
        """Release every buffer held, and every one given back from now on (the renderer
        was released; its prepared scenes may outlive it on a shared context)."""
        self._closed = True
        self.clear()
