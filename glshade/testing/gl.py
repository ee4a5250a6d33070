"""GL for tests: the one function that makes a test context, the GL fixtures, and the
accounting of GL objects (:class:`GLObjectTracker`) and renderer caches."""

from __future__ import annotations

import os
from collections import Counter

import pytest

from glshade import env
from glshade.errors import BackendError
from glshade.gpu import context as _context

REQUIRE_GL_ENV = "GLSHADE_REQUIRE_GL"
BACKEND_ENV = "GLSHADE_BACKEND"


def make_renderer(backend: str | None = None):
    """The one place tests make a context: a Renderer, or a skip/fail with the reason.

    The context comes from :func:`glshade.gpu.context.create_context` (looked up at call time,
    so a test can monkeypatch it to simulate a machine without GL). Where it raises
    :class:`~glshade.errors.BackendError` the calling test is skipped with the reason and
    an install hint, or fails when ``GLSHADE_REQUIRE_GL=1``.
    """
    from glshade.gpu.renderer import Renderer

    backend = backend or env.get(BACKEND_ENV)
    try:
        gl = _context.create_context(backend)
    except BackendError as exc:
        reason = str(exc)
        if _context.INSTALL_HINT not in reason:
            reason += f". To fix: {_context.INSTALL_HINT}"
        if env.get(REQUIRE_GL_ENV):
            pytest.fail(f"{REQUIRE_GL_ENV}=1 but no GL context: {reason}", pytrace=False)
        pytest.skip(f"no headless OpenGL ({reason}); set {REQUIRE_GL_ENV}=1 to make this a failure")
    renderer = Renderer(context=gl)
    renderer._owns = True  # made here for this renderer alone: release() frees it
    return renderer


def _reset_state(ctx) -> None:
    """Every GL state a test can touch back to moderngl's defaults (as moderngl's own
    conftest does); the renderer sets what it needs at each draw."""
    import moderngl

    ctx.enable_only(moderngl.NOTHING)
    ctx.wireframe = False
    ctx.blend_func = moderngl.DEFAULT_BLENDING
    ctx.blend_equation = moderngl.FUNC_ADD
    ctx.depth_func = "<"
    ctx.point_size = 1.0


@pytest.fixture(scope="session")
def glshade_renderer():
    """A session-wide glshade Renderer (skips with an install hint where GL is missing)."""
    r = make_renderer()
    yield r
    if r.ctx is not None:
        r.ctx.__enter__()
    r.release()


@pytest.fixture
def glshade_gl(glshade_renderer):
    """The session renderer, made current and checked for GL errors before and after."""
    ctx = glshade_renderer.ctx
    ctx.__enter__()  # another Renderer made in this thread may have taken the thread
    assert ctx.error == "GL_NO_ERROR", "GL error left over before the test"
    yield glshade_renderer
    ctx.__enter__()
    err = ctx.error
    _reset_state(ctx)
    assert err == "GL_NO_ERROR", f"the test left a GL error: {err}"


# --- GL object accounting ---------------------------------------------------------------

_FACTORIES = (
    "buffer",
    "texture",
    "texture_array",
    "texture3d",
    "texture_cube",
    "depth_texture",
    "depth_texture_cube",
    "_vertex_array",
    "program",
    "framebuffer",
    "empty_framebuffer",
    "renderbuffer",
    "depth_renderbuffer",
    "sampler",
    "query",
    "compute_shader",
)


class GLObjectTracker:
    """Count the GL objects a moderngl context creates and has not released.

    While active (``with GLObjectTracker(ctx) as t:``), every object made through the
    context's factory methods (buffers, textures, renderbuffers, framebuffers, programs,
    vertex arrays, samplers, queries) is recorded; :meth:`live` is how many of them have
    not been released (moderngl marks a released object's ``mglo`` as ``InvalidObject``).
    Objects are held, so one whose Python wrapper was dropped without ``release()`` — a
    real GL leak under moderngl's default ``gc_mode=None`` — still counts.
    """

    def __init__(self, ctx) -> None:
        self.ctx = ctx
        self.created = 0
        self._objects: list = []
        self._patched: list[str] = []

    def __enter__(self) -> GLObjectTracker:
        for name in _FACTORIES:
            original = getattr(self.ctx, name, None)
            if original is None or name in vars(self.ctx):
                continue
            setattr(self.ctx, name, self._wrap(original))
            self._patched.append(name)
        return self

    def __exit__(self, *exc: object) -> None:
        for name in self._patched:
            delattr(self.ctx, name)
        self._patched.clear()

    def _wrap(self, factory):
        def make(*args, **kwargs):
            obj = factory(*args, **kwargs)
            self.created += 1
            self._objects.append(obj)
            if len(self._objects) >= 4096:
                self._prune()
            return obj

        return make

    def _prune(self) -> None:
        import moderngl

        self._objects = [o for o in self._objects if not isinstance(o.mglo, moderngl.InvalidObject)]

    def live(self) -> int:
        """Objects created while tracking and not released."""
        self._prune()
        return len(self._objects)

    def live_by_type(self) -> dict[str, int]:
        """:meth:`live`, per moderngl class name."""
        self._prune()
        return dict(Counter(type(o).__name__ for o in self._objects))

    def live_objects(self) -> list:
        """The objects :meth:`live` counts."""
        self._prune()
        return list(self._objects)


def renderer_cached_objects(renderer) -> list:
    """The GL objects a Renderer keeps on purpose: compiled programs, lookup-table
    textures, the current render target's renderbuffers and framebuffers, the 8-bit
    read-back's program, tables and target (:mod:`glshade.gpu.readback`), and the last
    released scene's large vertex buffers (:mod:`glshade.gpu.pool`)."""
    return [
        *renderer._pool.objects(),
        *renderer.programs._programs.values(),
        *renderer._luts.values(),
        *renderer._targets.objects(),
        *renderer._readback.objects(),
    ]


def renderer_cache_sizes(renderer) -> dict[str, int]:
    """How many objects each of a Renderer's caches holds (see
    :func:`renderer_cached_objects`)."""
    return {
        "programs": len(renderer.programs),
        "luts": len(renderer._luts),
        "target": len(renderer._targets.objects()),
        "readback": len(renderer._readback.objects()),
        "pool": len(renderer._pool),
    }


def rss_bytes() -> int:
    """This process's resident set size now, in bytes (``/proc/self/statm``, else psutil)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        import psutil

        return int(psutil.Process().memory_info().rss)
