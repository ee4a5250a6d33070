"""Upload arrays formed in place: numpy writes straight into a GL buffer's storage.

moderngl writes a buffer by copying a host array into it, with Python's GIL held; the
setup has formed that array first (a fresh or zeroed host allocation). On a software
rasterizer (Mesa llvmpipe, softpipe) a buffer's storage is ordinary host memory, and
``glMapBufferRange`` hands out a pointer to it: the setup's threads can write the records
there directly, with the GIL released, and the copy and the host array go. That is what
:class:`BufferMapper` does (``glBindBuffer``, ``glMapBufferRange``, ``glUnmapBuffer``
through :mod:`ctypes`, found as :mod:`glshade.gpu.nogil` finds ``glFinish``).

It is for software rasterizers only (:class:`InPlace` decides which arrays, for
:func:`glshade.gpu.upload.make_draw`): a GPU driver may hand out uncached or
write-combined memory, where numpy's scattered writes and reads would be slow, and it
uploads a host array by DMA anyway.

An array from :meth:`BufferMapper.map` is valid until :meth:`BufferMapper.unmap`; the
caller drops every view of it then (nothing may read the GL's memory afterwards).
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from glshade.errors import RenderError
from glshade.gpu.layout import spare_corner_bytes
from glshade.gpu.nogil import proc_address
from glshade.gpu.pool import MIN_BYTES

if TYPE_CHECKING:
    import moderngl

    from glshade.geometry.setup import DrawPlan
    from glshade.gpu.limits import GLLimits

#: Form the upload arrays in the GL buffers on a software rasterizer (:class:`InPlace`);
#: False copies host arrays everywhere (the same pictures, bit for bit).
IN_PLACE = True

GL_ARRAY_BUFFER = 0x8892
GL_MAP_WRITE_BIT = 0x0002

_BIND = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint)
_MAP = ctypes.CFUNCTYPE(
    ctypes.c_void_p, ctypes.c_uint, ctypes.c_ssize_t, ctypes.c_ssize_t, ctypes.c_uint
)
_UNMAP = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)
_ERROR = ctypes.CFUNCTYPE(ctypes.c_uint)

_mappers: dict[str, BufferMapper | None] = {}


class BufferMapper:
    """``glMapBufferRange`` for writing, and its unmap, on the current context."""

    def __init__(self, bind, map_range, unmap, get_error) -> None:
        self._bind, self._map, self._unmap, self._error = bind, map_range, unmap, get_error

    def map(self, buf: moderngl.Buffer, nbytes: int) -> np.ndarray | None:
        """The first ``nbytes`` of ``buf`` as a writable uint8 array (their values as the
        buffer held them), or None where the GL refuses the mapping (its error is
        cleared: the caller uploads a host array instead)."""
        if nbytes <= 0 or nbytes > buf.size:
            return None
        self._bind(GL_ARRAY_BUFFER, buf.glo)
        ptr = self._map(GL_ARRAY_BUFFER, 0, nbytes, GL_MAP_WRITE_BIT)
        self._bind(GL_ARRAY_BUFFER, 0)
        if not ptr:
            self._error()  # GL_INVALID_OPERATION or GL_OUT_OF_MEMORY, not left for moderngl
            return None
        _huge_pages(ptr, nbytes)
        return np.ctypeslib.as_array((ctypes.c_ubyte * nbytes).from_address(ptr))

    def unmap(self, buf: moderngl.Buffer) -> None:
        """Unmap ``buf`` (mapped by :meth:`map`).

        Raises
        ------
        RenderError
            The GL reports that the buffer's contents were lost while mapped.
        """
        self._bind(GL_ARRAY_BUFFER, buf.glo)
        ok = self._unmap(GL_ARRAY_BUFFER)
        self._bind(GL_ARRAY_BUFFER, 0)
        if not ok:
            raise RenderError("the GL lost a vertex buffer's contents while it was written")


def mapper(backend: str) -> BufferMapper | None:
    """The :class:`BufferMapper` of ``backend`` (``"egl"`` or ``"osmesa"``), or None where
    its functions cannot be found (the uploads then copy host arrays)."""
    if backend not in _mappers:
        names = ("glBindBuffer", "glMapBufferRange", "glUnmapBuffer", "glGetError")
        addresses = [proc_address(backend, n) for n in names]
        if all(addresses):
            kinds = (_BIND, _MAP, _UNMAP, _ERROR)
            _mappers[backend] = BufferMapper(*(k(a) for k, a in zip(kinds, addresses, strict=True)))
        else:
            _mappers[backend] = None
    return _mappers[backend]


_MADV_HUGEPAGE = 14
_HUGE = 2 << 20
#: libc's madvise, once looked up; False where there is none
_madvise: Callable[[int, int, int], int] | bool | None = None


def _huge_pages(ptr: int, nbytes: int) -> None:
    """Ask the kernel for transparent huge pages over the 2 MiB-aligned inside of a mapped
    range (``madvise(MADV_HUGEPAGE)``, as numpy asks for its own large arrays): the setup
    writes the records there a row at a time, and with 4 KiB pages its TLB misses cost it
    more than the copy it replaces. Pages already present keep their size until the kernel
    merges them; where the call fails (not Linux, THP off) nothing changes."""
    global _madvise
    start = -(-ptr // _HUGE) * _HUGE
    stop = (ptr + nbytes) // _HUGE * _HUGE
    if stop <= start:
        return
    if _madvise is None:
        try:
            found = ctypes.CDLL(None, use_errno=True).madvise
        except (OSError, AttributeError):
            _madvise = False
        else:
            found.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
            found.restype = ctypes.c_int
            _madvise = found
    if callable(_madvise):
        _madvise(start, stop - start, _MADV_HUGEPAGE)


class InPlace:
    """Where a draw's setup forms its upload arrays on a software rasterizer: in the GL
    buffers themselves, mapped (:mod:`glshade.gpu.mapping`), an :data:`~glshade.gpu.layout.Alloc`.

    The per-corner records (never read again once drawn) always, and the per-triangle
    records where nothing rewrites them (``controls = "gpu"``: a camera move or relight is
    uniforms only), each where it is at least the pool's :data:`~glshade.gpu.pool.MIN_BYTES`
    (below that the copy costs nothing worth saving). Anything else, or a mapping the GL
    refuses, is a host array uploaded as before. The buffers come from ``pool``.
    """

    def __init__(self, ctx, mapper: BufferMapper | None, draw: DrawPlan, pool) -> None:
        self._ctx, self._mapper, self._draw, self._pool = ctx, mapper, draw, pool
        #: name -> (buffer, bytes of it the records fill, spare bytes after them)
        self.buffers: dict[str, tuple[moderngl.Buffer, int, int]] = {}
        #: the names of the arrays formed in place
        self.formed: set[str] = set()
        #: the buffers are mapped (from the first array formed until :meth:`unmap`)
        self._mapped = False

    @classmethod
    def of(cls, ctx, limits: GLLimits, draw: DrawPlan, pool) -> InPlace:
        """The in-place allocator of ``draw``: one that forms nothing in place where the
        uploads copy (a GPU, no mapping functions, :data:`IN_PLACE` off)."""
        found = mapper(limits.backend) if IN_PLACE and limits.software else None
        return cls(ctx, found, draw, pool)

    def _wanted(self, name: str) -> bool:
        if self._mapper is None:
            return False
        v, method = self._draw.variant, self._draw.method
        if name == "corners":
            return True
        rewritten = method.depends_on_eye(v) or method.depends_on_lights(v)
        return name == "records" and v.gpu_controls and not v.texture and not rewritten

    def __call__(self, name: str, shape: tuple[int, ...]) -> np.ndarray | None:
        if not self._wanted(name):
            return None
        nbytes = int(np.prod(shape, dtype=np.int64)) * 4
        spare = spare_corner_bytes(self._draw.variant, shape[-1]) if name == "corners" else 0
        if nbytes + spare < MIN_BYTES:
            return None
        total = nbytes + spare
        vbo = self._ctx.buffer(reserve=total) if self._pool is None else self._pool.reserve(total)
        assert self._mapper is not None, "_wanted: only with a mapper"
        raw = self._mapper.map(vbo, total)
        if raw is None:  # refused: this array is a host one after all
            vbo.release()
            return None
        self._mapped = True
        self.buffers[name] = (vbo, nbytes, spare)
        self.formed.add(name)
        raw[nbytes:] = 0
        return raw[:nbytes].view(np.float32).reshape(shape)

    def unmap(self) -> None:
        """Unmap every buffer: the arrays formed in them are invalid from here.

        Raises
        ------
        RenderError
            The GL lost a buffer's contents (every buffer is unmapped all the same).
        """
        if not self._mapped:
            return
        self._mapped = False  # the buffers are all still here: none is taken while mapped
        failed: RenderError | None = None
        for vbo, _, _ in self.buffers.values():
            assert self._mapper is not None, "mapped by it"
            try:
                self._mapper.unmap(vbo)
            except RenderError as exc:
                failed = failed or exc
        if failed is not None:
            raise failed

    def discard(self) -> None:
        """After a failure: unmap what is still mapped and release the buffers not taken
        by the upload."""
        with contextlib.suppress(RenderError):
            self.unmap()
        for vbo, _, _ in self.buffers.values():
            vbo.release()
        self.buffers.clear()
