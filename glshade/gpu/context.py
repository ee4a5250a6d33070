"""Headless OpenGL contexts: EGL through glcontext, OSMesa through a ctypes loader.

Nothing here runs at import. :func:`create_context` is the one function that makes a
context; ``backend="auto"`` tries EGL, then OSMesa, and when neither works raises one
:class:`~glshade.errors.BackendError` listing what each attempt said and what to install.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from dataclasses import dataclass
from typing import TYPE_CHECKING

from glshade.errors import BackendError

if TYPE_CHECKING:  # gpu/limits imports numpy; loading the pytest plugin must not
    from glshade.gpu.limits import GLLimits

BACKENDS = ("auto", "egl", "osmesa")
GL_REQUIRE = 330

INSTALL_HINT = (
    "install a headless GL: on Debian/Ubuntu `apt-get install libegl1 libegl-mesa0 "
    "libgl1-mesa-dri` (EGL, Mesa llvmpipe when there is no GPU) or `apt-get install "
    "libosmesa6` (OSMesa)"
)

# OSMesa constants (GL/osmesa.h)
_OSMESA_FORMAT = 0x22
_OSMESA_RGBA = 0x1908
_OSMESA_DEPTH_BITS = 0x30
_OSMESA_STENCIL_BITS = 0x31
_OSMESA_PROFILE = 0x33
_OSMESA_CORE_PROFILE = 0x34
_OSMESA_CONTEXT_MAJOR_VERSION = 0x36
_OSMESA_CONTEXT_MINOR_VERSION = 0x37
_GL_UNSIGNED_BYTE = 0x1401


class OSMesaLoader:
    """A moderngl context loader backed by Mesa's OSMesa (``libOSMesa.so``).

    It creates an OpenGL 3.3 core context drawing into a 1x1 client buffer (glshade
    renders into its own framebuffer objects) and hands moderngl ``OSMesaGetProcAddress``.
    """

    def __init__(self, libname: str | None = None) -> None:
        names = [libname] if libname else ["libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"]
        found = ctypes.util.find_library("OSMesa")
        if found and not libname:
            names.append(found)
        errors = []
        self.lib = None
        for name in names:
            try:
                self.lib = ctypes.CDLL(name)
                break
            except OSError as exc:
                errors.append(str(exc))
        if self.lib is None:
            raise BackendError("libOSMesa not found (" + "; ".join(errors) + ")")
        lib = self.lib
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
        lib.OSMesaMakeCurrent.restype = ctypes.c_ubyte
        lib.OSMesaMakeCurrent.argtypes = [
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_uint,
            ctypes.c_int,
            ctypes.c_int,
        ]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
        attrs = (ctypes.c_int * 13)(
            _OSMESA_FORMAT,
            _OSMESA_RGBA,
            _OSMESA_DEPTH_BITS,
            24,
            _OSMESA_STENCIL_BITS,
            8,
            _OSMESA_PROFILE,
            _OSMESA_CORE_PROFILE,
            _OSMESA_CONTEXT_MAJOR_VERSION,
            3,
            _OSMESA_CONTEXT_MINOR_VERSION,
            3,
            0,
        )
        self.handle = lib.OSMesaCreateContextAttribs(attrs, None)
        if not self.handle:
            raise BackendError("OSMesaCreateContextAttribs returned NULL for a 3.3 core context")
        self._buffer = (ctypes.c_ubyte * 4)()
        self.make_current()

    def make_current(self) -> None:
        if not self.lib.OSMesaMakeCurrent(self.handle, self._buffer, _GL_UNSIGNED_BYTE, 1, 1):
            raise BackendError("OSMesaMakeCurrent failed")

    # the loader protocol moderngl calls
    def load_opengl_function(self, name: str) -> int:
        return self.lib.OSMesaGetProcAddress(name.encode()) or 0

    def load(self, name: str) -> int:
        return self.load_opengl_function(name)

    def __enter__(self) -> None:
        self.make_current()

    def __exit__(self, *exc: object) -> None:
        pass

    def release(self) -> None:
        if self.handle:
            self.lib.OSMesaDestroyContext(self.handle)
            self.handle = None


def glsl_version(version_code: int) -> str:
    """The GLSL version of an OpenGL >= 3.3 context, ``"4.50"`` for ``version_code`` 450.

    From 3.3 on, each OpenGL version comes with the GLSL version of the same number (the
    GL specification's table of shading-language versions); moderngl does not expose
    ``GL_SHADING_LANGUAGE_VERSION`` itself.
    """
    return f"{version_code // 100}.{version_code % 100:02d}"


@dataclass
class GLContext:
    """A moderngl context and which backend made it."""

    ctx: object  # moderngl.Context
    backend: str

    @property
    def limits(self) -> GLLimits:
        """Renderer, version and the limits glshade cares about."""
        from glshade.gpu.limits import GLLimits

        return GLLimits.of(self.ctx, self.backend, glsl_version(self.ctx.version_code))

    @property
    def info(self) -> dict:
        """:attr:`limits` as a dict (``glshade info``)."""
        return self.limits.as_dict()

    def release(self) -> None:
        self.ctx.release()


def _create(backend: str):
    import moderngl

    if backend == "egl":
        return moderngl.create_context(standalone=True, backend="egl", require=GL_REQUIRE)
    loader = OSMesaLoader()
    try:
        return moderngl.create_context(standalone=True, require=GL_REQUIRE, context=loader)
    except Exception:
        loader.release()
        raise


def create_context(backend: str = "auto") -> GLContext:
    """Make a headless OpenGL 3.3 core context.

    Parameters
    ----------
    backend : {"auto", "egl", "osmesa"}
        ``auto`` tries EGL (a GPU where a driver exists, Mesa llvmpipe otherwise), then
        OSMesa.

    Raises
    ------
    BackendError
        Naming each backend tried, what it said, and what to install.
    """
    if backend not in BACKENDS:
        raise BackendError(
            f"backend = {backend!r} is not allowed; use one of: " + ", ".join(BACKENDS)
        )
    order = ("egl", "osmesa") if backend == "auto" else (backend,)
    failures = []
    for name in order:
        try:
            return GLContext(_create(name), name)
        except ImportError as exc:
            failures.append(f"{name}: {exc}")
        except Exception as exc:  # moderngl/glcontext raise bare Exception subclasses
            failures.append(f"{name}: {type(exc).__name__}: {exc}".strip())
    raise BackendError(
        "no headless OpenGL context could be created: "
        + " | ".join(failures)
        + f". To fix: {INSTALL_HINT}"
    )
