"""GL objects kept for the next prepare: a released scene's large vertex buffers (and
the per-triangle textures of the texture path), written into again instead of made anew.

A fresh buffer costs the driver's allocation and the first touch of every page of it:
about 1 ms a MiB on a virtual machine where a page fault is slow (``docs/performance.md``,
"Setup"), against about 0.15 ms a MiB to write into a buffer that has its pages already.
A renderer that prepares scene after scene of a similar size (a dataset loop, a sweep of
methods over one mesh, :meth:`~glshade.Renderer.render` called in turn) writes each into
the buffers of the one before, as PyTorch's caching allocator keeps freed device memory.

What is kept is bounded: only buffers and textures of at least :data:`MIN_BYTES`
(smaller ones cost little to make), a buffer reused only for data of at least half its
size and a texture only for one of its own size and format, and held from a scene's
release until the end of the next prepare, which releases what it did not take (and a
prepare that finds none of a kind that fits releases all of that kind before it
allocates, so that two scenes' copies are never alive at once where one would do).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import moderngl
    import numpy as np

#: Buffers smaller than this are made and released as they come (their pages cost little).
MIN_BYTES = 4 << 20


class BufferPool:
    """Released vertex buffers and textures of one context, kept for the next prepare to
    write into."""

    def __init__(self, ctx: moderngl.Context) -> None:
        self._ctx = ctx
        self._free: list[moderngl.Buffer] = []
        self._textures: list[moderngl.Texture] = []
        self._closed = False

    def __len__(self) -> int:
        return len(self._free) + len(self._textures)

    @property
    def nbytes(self) -> int:
        """Bytes held."""
        return sum(b.size for b in self._free) + sum(map(_texture_bytes, self._textures))

    def objects(self) -> list[moderngl.Buffer | moderngl.Texture]:
        """The buffers and textures held."""
        return [*self._free, *self._textures]

    def texture(
        self, size: tuple[int, int], components: int, data: np.ndarray, dtype: str
    ) -> moderngl.Texture:
        """A texture of ``size``, ``components`` and ``dtype`` holding ``data``: a kept one
        of the same, written into; else a new one, after every kept texture was released."""
        n = size[0] * size[1] * components * int(data.itemsize)
        if n >= MIN_BYTES:
            for tex in self._textures:
                if (tex.size, tex.components, tex.dtype) == (tuple(size), components, dtype):
                    self._textures.remove(tex)
                    tex.write(data)
                    return tex
            _release(self._textures)
        return self._ctx.texture(size, components, data, dtype=dtype)

    def give_texture(self, tex: moderngl.Texture) -> None:
        """Take back a texture its draw no longer needs (as :meth:`give`)."""
        self._keep(tex, _texture_bytes(tex), self._textures)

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
            _release(self._free)
            return None
        buf = min(fits, key=lambda b: b.size)
        self._free.remove(buf)
        return buf

    def give(self, buf: moderngl.Buffer) -> None:
        """Take back a buffer its draw no longer needs (kept when it is large enough, else
        released; always released once the pool is closed)."""
        self._keep(buf, buf.size, self._free)

    def _keep(self, obj: moderngl.Buffer | moderngl.Texture, nbytes: int, kept: list) -> None:
        if nbytes >= MIN_BYTES and not self._closed:
            kept.append(obj)
        else:
            obj.release()

    def clear(self) -> None:
        """Release every buffer and texture held."""
        _release(self._free)
        _release(self._textures)

    def close(self) -> None:
        """Release every buffer held, and every one given back from now on (the renderer
        was released; its prepared scenes may outlive it on a shared context)."""
        self._closed = True
        self.clear()


def _release(kept: list) -> None:
    """Release every object of ``kept`` and empty it."""
    for obj in kept:
        obj.release()
    kept.clear()


def _texture_bytes(tex: moderngl.Texture) -> int:
    """Bytes of a texture's level 0."""
    width, height = tex.size
    return width * height * tex.components * int(tex.dtype[-1])
