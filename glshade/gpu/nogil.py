"""``glFinish`` without holding Python's GIL.

moderngl keeps the GIL through every GL call, ``Context.finish`` included, so while the
driver rasterizes (Mesa llvmpipe does it on its own threads; a GPU does it on the card) no
other Python thread of the process runs: the batch's writer thread, encoding the last
view's PNG, waited for the draw of the next. A ``glFinish`` called through :mod:`ctypes`
releases the GIL for the wait (ctypes does so for every foreign call). :func:`finisher`
finds the function of the context's backend — EGL's ``eglGetProcAddress("glFinish")``,
OSMesa's own export — and :meth:`glshade.gpu.context.GLContext.finish` calls it (after a
draw, and after the 8-bit pass before its read, :class:`glshade.gpu.readback.Encoder8`,
whose ``read_into`` would otherwise wait with the GIL held), then moderngl's ``finish``
(nothing is left to wait for by then: it only keeps moderngl's view of the context in
step).

Where the function cannot be found (no ``libEGL.so.1`` to ask), the finish is moderngl's
alone: the same result, with the GIL held.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable

_EGL_NAMES = ("libEGL.so.1", "libEGL.so")
_OSMESA_NAMES = ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so")
_VOID = ctypes.CFUNCTYPE(None)  # CFUNCTYPE, not PYFUNCTYPE: the call releases the GIL


def _address(names: tuple[str, ...], getter: str, function: str) -> int:
    """``function``'s address from the first of the libraries ``names`` that loads, asked
    through its function ``getter`` (``eglGetProcAddress``, ``OSMesaGetProcAddress``); 0
    when none loads or it does not know the function."""
    for name in names:
        try:
            lib = ctypes.CDLL(name)
        except OSError:
            continue
        get = getattr(lib, getter)
        get.restype = ctypes.c_void_p
        get.argtypes = [ctypes.c_char_p]
        return get(function.encode()) or 0
    return 0


def proc_address(backend: str, function: str) -> int:
    """The address of the GL ``function`` (``"glFinish"``) for ``backend`` (``"egl"`` or
    ``"osmesa"``), 0 where it cannot be found. Called through :mod:`ctypes`, it acts on the
    context current on the calling thread, as every GL call does."""
    if backend == "egl":
        return _address(_EGL_NAMES, "eglGetProcAddress", function)
    return _address(_OSMESA_NAMES, "OSMesaGetProcAddress", function)


def finisher(backend: str) -> Callable[[], None] | None:
    """The ``glFinish`` of ``backend`` (``"egl"`` or ``"osmesa"``) as a callable that
    releases the GIL while it waits, or None where it cannot be found."""
    address = proc_address(backend, "glFinish")
    return _VOID(address) if address else None
