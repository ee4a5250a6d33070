"""Headless OpenGL contexts: EGL through glcontext, OSMesa through a ctypes loader.

Nothing here runs at import. :func:`create_context` is the one function that makes a
context; ``backend="auto"`` tries EGL, then OSMesa, and when neither works raises one
:class:`~glshade.errors.BackendError` listing what each attempt said and what to install.

The EGL device (a GPU of a node with several, pyrender's ``EGL_DEVICE_ID``) is picked by
``device=N`` or, when not given, the environment variable ``GLSHADE_EGL_DEVICE`` read at
the call (never at import); :func:`egl_devices` lists them with their renderer strings.
An index that does not exist is one BackendError naming how many there are.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from glshade.errors import BackendError

if TYPE_CHECKING:  # gpu/limits imports numpy; loading the pytest plugin must not
    import moderngl

    from glshade.gpu.limits import GLLimits

BACKENDS = ("auto", "egl", "osmesa")
#: The environment variable that picks the EGL device when no ``device`` is given.
DEVICE_ENV = "GLSHADE_EGL_DEVICE"
#: The most EGL devices :func:`egl_devices` looks for.
MAX_DEVICES = 64
_NO_DEVICE = re.compile(r"requested device index (\d+), but found (\d+) devices")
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
        found_lib: ctypes.CDLL | None = None
        for name in names:
            try:
                found_lib = ctypes.CDLL(name)
                break
            except OSError as exc:
                errors.append(str(exc))
        if found_lib is None:
            raise BackendError("libOSMesa not found (" + "; ".join(errors) + ")")
        self.lib = lib = found_lib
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

    ctx: moderngl.Context
    backend: str
    device: int | None = None  # the EGL device index asked for (None: the driver's first)
    #: glFinish through ctypes, which waits without the GIL (:mod:`glshade.gpu.nogil`)
    _finish: Callable[[], None] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self._finish is None:
            from glshade.gpu.nogil import finisher

            self._finish = finisher(self.backend)

    def finish(self) -> None:
        """Wait until the GL has done every command given to this (current) context, with
        the GIL released for the wait, so that the process's other threads run meanwhile
        (:mod:`glshade.gpu.nogil`)."""
        if self._finish is not None:
            self._finish()
        self.ctx.finish()

    @property
    def limits(self) -> GLLimits:
        """Renderer, version and the limits glshade cares about."""
        from glshade.gpu.limits import GLLimits

        return GLLimits.of(self.ctx, self.backend, glsl_version(self.ctx.version_code))

    @property
    def info(self) -> dict:
        """:attr:`limits` as a dict, with the EGL device asked for (``glshade info``)."""
        return {**self.limits.as_dict(), "device": self.device}

    def release(self) -> None:
        self.ctx.release()


def device_index(device: int | str | None = None) -> int | None:
    """The EGL device to use: ``device``, else ``$GLSHADE_EGL_DEVICE``, else None (the
    driver's first); a BackendError for anything but a whole number >= 0."""
    if device is None:
        from glshade import env

        return env.get(DEVICE_ENV)  # read now; an EnvError for a value that is not an index
    where = "device"
    try:
        n = int(device)
        ok = n >= 0 and not isinstance(device, bool) and str(device).strip().lstrip("+") == str(n)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise BackendError(f"{where} = {device!r} must be an EGL device index 0, 1, ...")
    return n


def _create(backend: str, device: int | None = None) -> moderngl.Context:
    import moderngl

    # moderngl's stubs declare every keyword setting of create_context as a dict; the
    # settings are glcontext's (a backend name, a device index, a loader object)
    settings: dict[str, Any]
    if backend == "egl":
        settings = {"backend": "egl"}
        if device is not None:
            settings["device_index"] = device
        try:
            return moderngl.create_context(standalone=True, require=GL_REQUIRE, **settings)
        except Exception as exc:
            m = _NO_DEVICE.search(str(exc))
            if m is None:
                raise
            n = int(m.group(2))
            which = "device 0" if n == 1 else f"0 to {n - 1}"
            raise _DeviceMissing(
                f"EGL device {m.group(1)} does not exist: this machine has {n} EGL "
                f"device{'s' * (n != 1)} ({which}); `glshade info` lists them"
            ) from None
    loader = OSMesaLoader()
    try:
        settings = {"context": loader}
        return moderngl.create_context(standalone=True, require=GL_REQUIRE, **settings)
    except Exception:
        loader.release()
        raise


class _DeviceMissing(Exception):
    """An EGL device index beyond the devices there are (said as is, not as a backend
    failure with an install hint)."""


def create_context(backend: str = "auto", device: int | None = None) -> GLContext:
    """Make a headless OpenGL 3.3 core context.

    Parameters
    ----------
    backend : {"auto", "egl", "osmesa"}
        ``auto`` tries EGL (a GPU where a driver exists, Mesa llvmpipe otherwise), then
        OSMesa.
    device : int, optional
        The EGL device (default ``$GLSHADE_EGL_DEVICE``, else the driver's first); a
        device is EGL's alone, so ``auto`` then tries EGL only.

    Raises
    ------
    BackendError
        Naming each backend tried, what it said, and what to install; or the device index
        that does not exist and how many there are.
    """
    if backend not in BACKENDS:
        raise BackendError(
            f"backend = {backend!r} is not allowed; use one of: " + ", ".join(BACKENDS)
        )
    index = device_index(device)
    if index is not None and backend == "osmesa":
        raise BackendError(
            f"EGL device {index} asked for (device or {DEVICE_ENV}) with backend osmesa, "
            "which has no devices; use backend egl or auto"
        )
    order = ("egl", "osmesa") if backend == "auto" and index is None else (backend,)
    if index is not None:
        order = ("egl",)
    failures = []
    for name in order:
        try:
            made = _create(name) if index is None else _create(name, index)
            return GLContext(made, name, index)
        except _DeviceMissing as exc:
            raise BackendError(str(exc)) from None
        except ImportError as exc:
            failures.append(f"{name}: {exc}")
        except Exception as exc:  # moderngl/glcontext raise bare Exception subclasses
            failures.append(f"{name}: {type(exc).__name__}: {exc}".strip())
    raise BackendError(
        "no headless OpenGL context could be created: "
        + " | ".join(failures)
        + f". To fix: {INSTALL_HINT}"
    )


def egl_devices() -> list[dict]:
    """The EGL devices of this machine, each ``{"device", "vendor", "renderer", "version"}``
    as a context on it reports (one context made and released per device); ``[]`` without
    EGL."""
    out: list[dict] = []
    for k in range(MAX_DEVICES):
        try:
            gl = GLContext(_create("egl", k), "egl", k)
        except _DeviceMissing:
            return out
        except Exception:  # no EGL at all, or a device that cannot make a 3.3 context
            if k == 0:
                return out
            out.append({"device": k, "vendor": "", "renderer": "(no 3.3 context)", "version": ""})
            continue
        try:
            info = gl.info
        finally:
            gl.release()
        out.append({key: info[key] for key in ("device", "vendor", "renderer", "version")})
    return out
