"""Test helpers for projects that render with glshade, registered as a pytest plugin.

The plugin is registered through the ``pytest11`` entry point, so installing glshade is
enough: ``pytest`` then knows the fixtures and options below. Outside pytest the functions
work as plain asserts.

Fixtures
--------
glshade_renderer (session)
    One headless :class:`~glshade.gpu.renderer.Renderer` for the whole run. Where no GL
    backend works the tests that use it are *skipped with the reason and an install hint*
    — or fail, when the environment variable ``GLSHADE_REQUIRE_GL=1`` is set (CI sets it,
    so a broken GL can never pass as skipped).
glshade_gl (function)
    The same renderer, made current, with ``ctx.error == "GL_NO_ERROR"`` asserted before
    and after the test and the GL state reset.
glshade_golden (function)
    ``glshade_golden(image, "name", tol_8bit=1, max_share=0.0)``:
    :func:`assert_matches_golden` bound to the requesting test's file.

Options
-------
``--glshade-update``
    Write (or overwrite) the golden images that :func:`assert_matches_golden` compares
    against, instead of comparing; the run's summary lists what was written. Goldens live
    in a ``golden/`` directory beside the test file, as 8-bit PNG.

Images compare in 8-bit steps (:func:`assert_image_close`): a float image is quantized
exactly as a PNG write would (sRGB unless ``encoding="linear"``). On a mismatch the
actual image, the expected image and a heat map of the per-pixel difference are written to
``glshade-failures/`` beside the test file, and the assertion message names the three files.

The backend is ``auto`` unless ``GLSHADE_BACKEND`` names one (``egl`` or ``osmesa``).
:class:`GLObjectTracker` counts the GL objects a context creates and never releases (the
leak checks of ``benchmarks/memory.py`` and ``tests/test_batch.py``).
"""

from __future__ import annotations

import os
import re
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from glshade import env
from glshade.errors import BackendError, EnvError, SceneError
from glshade.gpu import context as _context

__all__ = [
    "GLObjectTracker",
    "ImageMismatch",
    "assert_image_close",
    "assert_matches_golden",
    "image_uint8",
    "make_renderer",
    "renderer_cache_sizes",
    "renderer_cached_objects",
    "rss_bytes",
]

REQUIRE_GL_ENV = "GLSHADE_REQUIRE_GL"
BACKEND_ENV = "GLSHADE_BACKEND"
UPDATE_ENV = "GLSHADE_UPDATE_GOLDENS"
GOLDEN_DIR = "golden"
FAILURE_DIR = "glshade-failures"

# Plugin state as stacks, so that a pytest run started inside a test (pytester, in
# process) neither sees nor clobbers the outer run's options and current test.
_CONFIGS: list = []
_ITEMS: list = []


# --- contexts ----------------------------------------------------------------------------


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
    ctx.disable(ctx.BLEND | ctx.CULL_FACE)
    assert err == "GL_NO_ERROR", f"the test left a GL error: {err}"


# --- images ------------------------------------------------------------------------------


class ImageMismatch(AssertionError):
    """An image comparison failed; ``files`` maps actual/expected/diff to written paths."""

    def __init__(self, message: str, files: dict[str, Path]) -> None:
        super().__init__(message)
        self.files = files


def image_uint8(image, encoding: str = "srgb") -> np.ndarray:
    """Any image glshade deals in as (h, w, 4) uint8 RGBA, as a PNG write stores it.

    Parameters
    ----------
    image : RenderResult, CpuImage, ndarray or path
        An object with a ``color`` attribute (linear float RGBA); a float array (linear,
        quantized with :func:`glshade.imaging.image.to_uint8`); a uint8 array (taken as stored);
        or the path of an image file (read with pillow).
    encoding : {"srgb", "linear"}
        How float colour is encoded to 8 bits.
    """
    from glshade.imaging.image import to_uint8

    if isinstance(image, (str, os.PathLike)):
        from PIL import Image

        path = Path(image)
        if not path.is_file():
            raise SceneError(f"{path}: image file not found")
        with Image.open(path) as im:
            a = np.asarray(im.convert("RGBA"))
        return a
    if hasattr(image, "color"):
        image = image.color
    a = np.asarray(image)
    if a.dtype != np.uint8:
        if not np.issubdtype(a.dtype, np.number):
            raise SceneError(f"cannot compare an image of dtype {a.dtype}")
        a = to_uint8(a, encoding)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4):
        raise SceneError(f"an image must be (h, w), (h, w, 1..4); got shape {a.shape}")
    c = a.shape[2]
    out = np.full((*a.shape[:2], 4), 255, dtype=np.uint8)
    if c in (1, 2):
        out[:, :, :3] = a[:, :, :1]
    else:
        out[:, :, :3] = a[:, :, :3]
    if c in (2, 4):
        out[:, :, 3] = a[:, :, -1]
    return out


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "image"


def _current_item():
    return _ITEMS[-1] if _ITEMS else None


def _default_dir(sub: str) -> Path:
    item = _current_item()
    base = Path(item.path).parent if item is not None else Path.cwd()
    return base / sub


def _check_tolerances(tol_8bit: int, max_share: float) -> None:
    if isinstance(tol_8bit, bool) or not isinstance(tol_8bit, (int, np.integer)):
        raise SceneError(f"tol_8bit = {tol_8bit!r} must be a whole number of 8-bit steps")
    if not 0 <= tol_8bit <= 255:
        raise SceneError(f"tol_8bit = {tol_8bit!r} must be from 0 to 255")
    if isinstance(max_share, bool) or not 0.0 <= float(max_share) <= 1.0:
        raise SceneError(f"max_share = {max_share!r} must be a share of pixels from 0 to 1")


def _write_png_u8(path: Path, u8: np.ndarray) -> Path:
    from PIL import Image

    from glshade.imaging.image import _atomic_write

    image = Image.fromarray(np.ascontiguousarray(u8), mode="RGBA")
    return _atomic_write(path, lambda f: image.save(f, format="PNG"))


def assert_image_close(
    actual,
    expected,
    *,
    tol_8bit: int = 1,
    max_share: float = 0.0,
    name: str | None = None,
    encoding: str = "srgb",
    out_dir: str | os.PathLike | None = None,
) -> dict:
    """Assert two images agree in 8-bit steps, up to a share of pixels.

    A pixel *differs* when any channel (RGBA) of the two 8-bit images is more than
    ``tol_8bit`` steps apart; the assertion fails when the share of differing pixels
    exceeds ``max_share`` (0 = none may differ), or when the sizes differ.

    Parameters
    ----------
    actual, expected : RenderResult, CpuImage, ndarray or path
        See :func:`image_uint8`.
    tol_8bit : int
        Allowed difference per channel, in 8-bit steps (0..255).
    max_share : float
        Allowed share (0..1) of pixels beyond ``tol_8bit``.
    name : str, optional
        Stem of the failure files; default: the current test's name.
    encoding : {"srgb", "linear"}
        How float images are quantized.
    out_dir : path, optional
        Where failure files go; default ``glshade-failures/`` beside the test file (the
        working directory outside pytest).

    Returns
    -------
    dict
        ``differing`` (pixels), ``share``, ``max_diff`` (8-bit steps) of the comparison.

    Raises
    ------
    ImageMismatch
        An AssertionError naming the written ``<name>.actual.png``, ``<name>.expected.png``
        and ``<name>.diff.png`` (heat map of the largest channel difference per pixel).
    """
    _check_tolerances(tol_8bit, max_share)
    a = image_uint8(actual, encoding)
    e = image_uint8(expected, encoding)
    if name is None:
        item = _current_item()
        name = item.name if item is not None else "image"
    stem = _slug(name)
    folder = Path(out_dir) if out_dir is not None else _default_dir(FAILURE_DIR)
    if a.shape != e.shape:
        files = {
            "actual": folder / f"{stem}.actual.png",
            "expected": folder / f"{stem}.expected.png",
        }
        _write_png_u8(files["actual"], a)
        _write_png_u8(files["expected"], e)
        raise ImageMismatch(
            f"{name}: image sizes differ: actual {a.shape[1]}x{a.shape[0]}, expected "
            f"{e.shape[1]}x{e.shape[0]} (width x height). Wrote: actual {files['actual']}, "
            f"expected {files['expected']}",
            files,
        )
    diff = np.abs(a.astype(np.int16) - e.astype(np.int16)).max(axis=2)
    bad = diff > tol_8bit
    nbad = int(bad.sum())
    share = nbad / diff.size
    stats = {"differing": nbad, "share": share, "max_diff": int(diff.max())}
    if share <= max_share:
        return stats
    from glshade.imaging.image import heatmap, to_uint8

    files = {
        "actual": folder / f"{stem}.actual.png",
        "expected": folder / f"{stem}.expected.png",
        "diff": folder / f"{stem}.diff.png",
    }
    _write_png_u8(files["actual"], a)
    _write_png_u8(files["expected"], e)
    heat = heatmap(diff.astype(np.float64), vmax=float(max(stats["max_diff"], 1)))
    heat[:, :, 3] = 1.0
    _write_png_u8(files["diff"], image_uint8(to_uint8(heat)))
    ys, xs = np.nonzero(bad)
    raise ImageMismatch(
        f"{name}: {nbad} of {diff.size} pixels ({share:.3%}) differ by more than "
        f"{tol_8bit} 8-bit steps (largest {stats['max_diff']}, first at x={xs[0]} y={ys[0]}); "
        f"allowed share {max_share:.3%}. Wrote: actual {files['actual']}, expected "
        f"{files['expected']}, diff {files['diff']}",
        files,
    )


def _update_requested() -> bool:
    if env.get(UPDATE_ENV):
        return True
    return bool(_CONFIGS and _CONFIGS[-1].getoption("glshade_update", False))


def assert_matches_golden(
    image,
    name: str,
    *,
    tol_8bit: int = 1,
    max_share: float = 0.0,
    encoding: str = "srgb",
    golden_dir: str | os.PathLike | None = None,
    update: bool | None = None,
) -> dict:
    """Compare an image with the golden ``golden/<name>.png`` beside the test file.

    With ``pytest --glshade-update`` (or ``GLSHADE_UPDATE_GOLDENS=1``, or ``update=True``)
    the golden is written from ``image`` instead and the check passes; commit it. A
    missing golden fails with the command that creates it.

    Parameters
    ----------
    image : RenderResult, CpuImage, ndarray or path
        See :func:`image_uint8`.
    name : str
        The golden's file stem.
    tol_8bit, max_share, encoding
        As :func:`assert_image_close`.
    golden_dir : path, optional
        Default: ``golden/`` beside the current test file (required outside pytest).
    update : bool, optional
        Default: whether ``--glshade-update`` was given.

    Returns
    -------
    dict
        The comparison's statistics, or ``{"written": path}`` in update mode.
    """
    _check_tolerances(tol_8bit, max_share)
    if golden_dir is None:
        if _current_item() is None:
            raise SceneError("assert_matches_golden outside pytest needs golden_dir=")
        golden_dir = _default_dir(GOLDEN_DIR)
    path = Path(golden_dir) / f"{_slug(name)}.png"
    if update is None:
        update = _update_requested()
    if update:
        _write_png_u8(path, image_uint8(image, encoding))
        if _CONFIGS:
            _CONFIGS[-1].stash.setdefault(_WRITTEN_KEY, []).append(path)
        return {"written": path}
    if not path.is_file():
        raise AssertionError(
            f"golden image {path} does not exist; run `pytest --glshade-update` to write "
            "it from the current output, check it, then commit it"
        )
    return assert_image_close(
        image,
        path,
        tol_8bit=tol_8bit,
        max_share=max_share,
        name=name,
        encoding=encoding,
        out_dir=path.parent.parent / FAILURE_DIR,
    )


@pytest.fixture
def glshade_golden(request):
    """``glshade_golden(image, name, **tolerances)``: the golden check for this test file."""
    folder = Path(request.path).parent / GOLDEN_DIR

    def check(image, name: str, **kwargs) -> dict:
        kwargs.setdefault("golden_dir", folder)
        return assert_matches_golden(image, name, **kwargs)

    return check


# --- GL object accounting ------------------------------------------------------------------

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
    textures and the current render target's renderbuffers and framebuffers."""
    return [
        *renderer.programs._programs.values(),
        *renderer._luts.values(),
        *(renderer._target or ()),
    ]


def renderer_cache_sizes(renderer) -> dict[str, int]:
    """How many objects each of a Renderer's caches holds (see
    :func:`renderer_cached_objects`)."""
    return {
        "programs": len(renderer.programs),
        "luts": len(renderer._luts),
        "target": len(renderer._target or ()),
    }


# --- pytest hooks ------------------------------------------------------------------------

_WRITTEN_KEY = pytest.StashKey[list]()


def pytest_addoption(parser) -> None:
    group = parser.getgroup("glshade")
    group.addoption(
        "--glshade-update",
        action="store_true",
        dest="glshade_update",
        default=False,
        help="write the golden images of assert_matches_golden instead of comparing",
    )


def pytest_configure(config) -> None:
    try:
        env.check()
    except EnvError as exc:
        raise pytest.UsageError(f"glshade: {exc}") from None
    _CONFIGS.append(config)


def pytest_unconfigure(config) -> None:
    if config in _CONFIGS:
        _CONFIGS.remove(config)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    _ITEMS.append(item)
    try:
        return (yield)
    finally:
        _ITEMS.pop()


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    written = config.stash.get(_WRITTEN_KEY, [])
    if written:
        terminalreporter.section("glshade goldens")
        terminalreporter.write_line(f"glshade: wrote {len(written)} golden image(s):")
        for path in written:
            terminalreporter.write_line(f"  {path}")


def rss_bytes() -> int:
    """This process's resident set size now, in bytes (``/proc/self/statm``, else psutil)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        import psutil

        return int(psutil.Process().memory_info().rss)
