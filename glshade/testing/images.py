"""Image comparison for tests: 8-bit steps with a share of pixels, or SSIM; failure files.

Two ways to say "close enough":

* ``tol_8bit`` / ``max_share`` (the default): images compare as the 8-bit PNG they would be
  saved as; a pixel differs when any channel is more than ``tol_8bit`` steps off, and the
  check fails when more than ``max_share`` of the pixels differ. Exact and explainable —
  the right rule for renders from one driver (the same llvmpipe in CI and on your machine).
* ``ssim=S``: the mean structural similarity (scikit-image's
  :func:`skimage.metrics.structural_similarity`) of the colour composited over black must
  be at least ``S``. Tolerates small shifts of gradients and edges that 8-bit steps count
  as many differing pixels — for goldens that must hold across GPUs and drivers.
"""

from __future__ import annotations

import base64
import math
import os
import re
from pathlib import Path
from typing import NoReturn

import numpy as np

import glshade.testing.state as state
from glshade.errors import SceneError

FAILURE_DIR = state.FAILURE_DIR
KINDS = ("actual", "expected", "diff")
#: the diff picture's heat map is scaled up (nearest) to at least this many pixels high
MIN_HEAT_HEIGHT = 160


class ImageMismatch(AssertionError):
    """An image comparison failed; ``files`` maps actual/expected/diff to written paths."""

    def __init__(self, message: str, files: dict[str, Path], stats: dict | None = None) -> None:
        super().__init__(message)
        self.files = files
        self.stats = stats or {}


ImageMismatch.__module__ = "glshade.testing"  # where users import it from


def image_uint8(image, encoding: str = "srgb") -> np.ndarray:
    """Any image glshade deals in as (h, w, 4) uint8 RGBA, as a PNG write stores it.

    Parameters
    ----------
    image : RenderResult, CpuImage, ndarray or path
        An object with a ``color`` attribute (linear float RGBA); a float array (linear,
        quantized with :func:`glshade.imaging.srgb.to_uint8`); a uint8 array (taken as stored);
        or the path of an image file (read with pillow).
    encoding : {"srgb", "linear"}
        How float colour is encoded to 8 bits.

    Returns
    -------
    (h, w, 4) uint8
    """
    from glshade.imaging.srgb import to_uint8

    if isinstance(image, (str, os.PathLike)):
        from PIL import Image

        path = Path(image)
        if not path.is_file():
            raise SceneError(f"{path}: image file not found")
        try:
            with Image.open(path) as im:
                return np.asarray(im.convert("RGBA"))
        except (OSError, ValueError) as exc:  # PIL.UnidentifiedImageError is an OSError
            raise UnreadableImage(path, unreadable_reason(path, exc)) from None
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


#: how a Git LFS pointer file begins (the image itself was never fetched)
LFS_POINTER = b"version https://git-lfs.github.com/spec/"


class UnreadableImage(SceneError):
    """An image file that exists but is not an image pillow can read (a Git LFS pointer,
    a truncated or foreign file)."""

    def __init__(self, path: Path, reason: str) -> None:
        super().__init__(f"{path}: {reason}")
        self.path = path
        self.reason = reason


def unreadable_reason(path: Path, exc: Exception | None = None) -> str:
    """Why ``path`` is not a readable image, in words (a Git LFS pointer is named so)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(LFS_POINTER))
    except OSError as err:
        return f"cannot be read ({err})"
    if head == LFS_POINTER:
        return "is a Git LFS pointer, not the image (run `git lfs pull` to fetch it)"
    what = f" ({type(exc).__name__}: {exc})" if exc is not None else ""
    return f"is not a readable image{what}"


def slug(text: str) -> str:
    """``text`` as a file-name stem: letters, digits, ``._-[]`` kept, runs of others ``_``."""
    s = re.sub(r"[^A-Za-z0-9._\-\[\]]+", "_", text).strip("_.") or "image"
    if len(s) > 120:  # long parametrized ids: keep them apart by a hash of the whole id
        import hashlib

        s = f"{s[:100]}-{hashlib.sha1(text.encode()).hexdigest()[:10]}"
    return s


def node_stem(item) -> str:
    """The default file stem of a test: module, class and function, parameters included.

    ``tests/test_a.py::TestB::test_c[0.5-x]`` gives ``test_a.TestB.test_c[0.5-x]``.
    """
    parts = item.nodeid.split("::")
    module = Path(parts[0]).stem
    return slug(".".join([module, *parts[1:]]))


def default_dir(sub: str) -> Path:
    """``sub`` beside the running test's file (the working directory outside pytest)."""
    it = state.item()
    base = Path(it.path).parent if it is not None else Path.cwd()
    return base / sub


def check_tolerances(tol_8bit: int, max_share: float, ssim: float | None = None) -> None:
    """Refuse tolerances that are not numbers in range (a :class:`SceneError`)."""
    if isinstance(tol_8bit, bool) or not isinstance(tol_8bit, (int, np.integer)):
        raise SceneError(f"tol_8bit = {tol_8bit!r} must be a whole number of 8-bit steps")
    if not 0 <= tol_8bit <= 255:
        raise SceneError(f"tol_8bit = {tol_8bit!r} must be from 0 to 255")
    if (
        isinstance(max_share, bool)
        or not isinstance(max_share, (int, float, np.number))
        or not 0.0 <= float(max_share) <= 1.0
    ):
        raise SceneError(f"max_share = {max_share!r} must be a share of pixels from 0 to 1")
    if ssim is not None and (
        isinstance(ssim, bool)
        or not isinstance(ssim, (int, float, np.number))
        or not -1.0 <= float(ssim) <= 1.0
    ):
        raise SceneError(f"ssim = {ssim!r} must be a similarity from -1 to 1 (1: identical)")


def write_png_u8(path: Path, u8: np.ndarray) -> Path:
    """Write (h, w, 4) uint8 RGBA as a PNG (zlib level 6: golden files are kept), atomically."""
    from glshade.files import atomic_write
    from glshade.imaging import png

    data = png.encode(np.asarray(u8, dtype=np.uint8), 6)
    return atomic_write(path, lambda f: f.write(data))


def ssim_of(a: np.ndarray, e: np.ndarray) -> tuple[float, np.ndarray]:
    """Mean SSIM of two (h, w, 4) uint8 images' colour over black, and the per-pixel map.

    Returns
    -------
    (float, (h, w) float64)
        The mean structural similarity, and the mean over RGB of the SSIM map.
    """
    try:
        from skimage.metrics import structural_similarity
    except ImportError:
        raise SceneError(
            "ssim= needs scikit-image (structural_similarity): pip install 'glshade[ssim]'"
        ) from None
    if min(a.shape[:2]) < 7:
        raise SceneError(
            f"ssim= needs images of at least 7x7 pixels (its window); got {a.shape[1]}x{a.shape[0]}"
        )

    def over_black(u8: np.ndarray) -> np.ndarray:
        return u8[..., :3].astype(np.float64) * (u8[..., 3:4] / 255.0)

    score, full = structural_similarity(
        over_black(a), over_black(e), channel_axis=2, data_range=255.0, full=True
    )
    return float(score), full.mean(axis=2)


def diff_figure(values: np.ndarray, limit: float, vmax: float, title: str) -> np.ndarray:
    """A heat map of ``values`` with a colour bar on its right, ``limit`` marked on the bar.

    Parameters
    ----------
    values : (h, w) float
        The per-pixel difference (8-bit steps, or 1 - SSIM).
    limit : float
        The tolerance: a white line across the bar at this value, labelled.
    vmax : float
        The value of the bar's top (and of the colormap's last colour).
    title : str
        The bar's caption (the unit).

    Returns
    -------
    (H, W, 4) uint8
        sRGB RGBA: the heat map, scaled up ``s = ceil(160 / h)`` times (nearest) where the
        image is small, in the top-left ``(s*h, s*w)`` corner.
    """
    from PIL import Image, ImageDraw, ImageFont

    from glshade.imaging.colormap import colorbar, heatmap
    from glshade.imaging.srgb import to_uint8

    h, w = values.shape
    s = max(1, math.ceil(MIN_HEAT_HEIGHT / h))
    heat = to_uint8(heatmap(values.astype(np.float64), vmax=vmax))
    heat = np.repeat(np.repeat(heat, s, axis=0), s, axis=1)
    hh, ww = heat.shape[:2]
    pad, bar_w, text_w = 8, 16, 64
    width = ww + pad + bar_w + text_w
    height = max(hh, 140)
    canvas = Image.new("RGBA", (width, height), (255, 255, 255, 255))
    canvas.paste(Image.fromarray(heat, mode="RGBA"), (0, 0))
    top, bottom = 24, height - 10  # the bar spans rows top..bottom-1
    bar = to_uint8(colorbar(bottom - top, bar_w))
    x0 = ww + pad
    canvas.paste(Image.fromarray(bar, mode="RGBA"), (x0, top))
    draw = ImageDraw.Draw(canvas)
    font = ImageFont.load_default()

    def row(v: float) -> int:
        return round(bottom - 1 - (bottom - 1 - top) * min(max(v / vmax, 0.0), 1.0))

    def label(v: float) -> str:
        return f"{v:g}" if float(v).is_integer() else f"{v:.3g}"

    tx = x0 + bar_w + 4
    draw.text((tx, top - 5), label(vmax), fill=(0, 0, 0, 255), font=font)
    draw.text((tx, bottom - 8), "0", fill=(0, 0, 0, 255), font=font)
    y = row(limit)
    draw.line([(x0 - 3, y), (x0 + bar_w + 2, y)], fill=(255, 255, 255, 255), width=1)
    draw.line([(x0 - 3, y + 1), (x0 + bar_w + 2, y + 1)], fill=(0, 0, 0, 255), width=1)
    draw.text(
        (tx, min(max(y - 5, top + 8), bottom - 20)),
        f"tol {label(limit)}",
        fill=(0, 0, 0, 255),
        font=font,
    )
    draw.text((x0 - 4, 4), title, fill=(90, 90, 90, 255), font=font)
    return np.asarray(canvas)


def measure(
    a: np.ndarray, e: np.ndarray, tol_8bit: int, max_share: float, ssim: float | None
) -> tuple[bool, dict, np.ndarray, np.ndarray | None]:
    """Compare two same-shape (h, w, 4) uint8 images without writing anything.

    Returns
    -------
    ok : bool
        Whether they agree under the rule (see :func:`assert_image_close`).
    stats : dict
        ``differing``, ``share``, ``max_diff`` (and ``ssim``).
    diff : (h, w) int16
        The largest channel difference per pixel, in 8-bit steps.
    ssim_map : (h, w) float64 or None
        The per-pixel SSIM (mean over RGB) when ``ssim`` is given.
    """
    diff = np.abs(a.astype(np.int16) - e.astype(np.int16)).max(axis=2)
    nbad = int((diff > tol_8bit).sum())
    share = nbad / diff.size
    stats: dict = {"differing": nbad, "share": share, "max_diff": int(diff.max())}
    if ssim is None:
        return share <= max_share, stats, diff, None
    score, ssim_map = ssim_of(a, e)
    stats["ssim"] = score
    return score >= float(ssim), stats, diff, ssim_map


def remove_stale(folder: Path, stem: str) -> None:
    for kind in KINDS:
        try:
            (folder / f"{stem}.{kind}.png").unlink()
        except FileNotFoundError:
            pass
    try:
        folder.rmdir()  # only when now empty
    except OSError:
        pass


def _fail(name: str, message: str, files: dict[str, Path], stats: dict) -> NoReturn:
    __tracebackhide__ = True
    it, rec = state.item(), state.record()
    if it is not None and rec is not None:
        rec.pending.setdefault(it.nodeid, []).append(
            {
                "nodeid": it.nodeid,
                "name": name,
                "message": message,
                "files": {k: str(v) for k, v in files.items()},
                "stats": stats,
            }
        )
    raise ImageMismatch(message, files, stats)


def assert_image_close(
    actual,
    expected,
    *,
    tol_8bit: int = 1,
    max_share: float = 0.0,
    ssim: float | None = None,
    name: str | None = None,
    encoding: str = "srgb",
    out_dir: str | os.PathLike | None = None,
) -> dict:
    """Assert two images agree: in 8-bit steps up to a share of pixels, or by SSIM.

    A pixel *differs* when any channel (RGBA) of the two 8-bit images is more than
    ``tol_8bit`` steps apart; the assertion fails when the share of differing pixels
    exceeds ``max_share`` (0 = none may differ), or when the sizes differ. With ``ssim``
    the rule is instead: the mean SSIM of the colour over black is at least ``ssim``.

    Parameters
    ----------
    actual, expected : RenderResult, CpuImage, ndarray or path
        See :func:`image_uint8`.
    tol_8bit : int
        Allowed difference per channel, in 8-bit steps (0..255).
    max_share : float
        Allowed share (0..1) of pixels beyond ``tol_8bit``.
    ssim : float, optional
        The lowest allowed mean SSIM (scikit-image's ``structural_similarity``, 7x7
        window); replaces the ``tol_8bit`` / ``max_share`` rule. Needs scikit-image.
    name : str, optional
        Stem of the failure files; default: the running test's id (module, class, function
        and parameters).
    encoding : {"srgb", "linear"}
        How float images are quantized.
    out_dir : path, optional
        Where failure files go; default ``glshade-failures/`` beside the test file (the
        working directory outside pytest).

    Returns
    -------
    dict
        ``differing`` (pixels), ``share``, ``max_diff`` (8-bit steps), and ``ssim`` when
        it was asked for.

    Raises
    ------
    ImageMismatch
        An AssertionError naming the written ``<name>.actual.png``, ``<name>.expected.png``
        and ``<name>.diff.png`` (a heat map of the difference with a colour bar, the
        tolerance marked on it). Passing removes those files of an earlier failure.
    """
    __tracebackhide__ = True  # a failure shows the test's line, not this function
    check_tolerances(tol_8bit, max_share, ssim)
    a = image_uint8(actual, encoding)
    e = image_uint8(expected, encoding)
    if name is None:
        it = state.item()
        name = node_stem(it) if it is not None else "image"
    stem = slug(name)
    folder = Path(out_dir) if out_dir is not None else default_dir(FAILURE_DIR)
    files = {kind: folder / f"{stem}.{kind}.png" for kind in KINDS}
    if a.shape != e.shape:
        files.pop("diff").unlink(missing_ok=True)  # an earlier run's, of another size
        write_png_u8(files["actual"], a)
        write_png_u8(files["expected"], e)
        _fail(
            name,
            f"{name}: image sizes differ: actual {a.shape[1]}x{a.shape[0]}, expected "
            f"{e.shape[1]}x{e.shape[0]} (width x height). Wrote: actual {files['actual']}, "
            f"expected {files['expected']}",
            files,
            {},
        )
    ok, stats, diff, ssim_map = measure(a, e, tol_8bit, max_share, ssim)
    nbad, share = stats["differing"], stats["share"]
    if ok:
        if folder.is_dir():
            remove_stale(folder, stem)
        return stats
    write_png_u8(files["actual"], a)
    write_png_u8(files["expected"], e)
    if ssim is not None:
        assert ssim_map is not None, "measure() returns the SSIM map when ssim is given"
        dissim = np.clip(1.0 - ssim_map, 0.0, None)
        limit = 1.0 - float(ssim)
        vmax = max(float(dissim.max()), limit * 1.25, 1e-6)
        write_png_u8(files["diff"], diff_figure(dissim, limit, vmax, "1 - SSIM"))
        ys, xs = np.unravel_index(int(np.argmax(dissim)), dissim.shape)
        score = stats["ssim"]
        rule = (
            f"SSIM {score:.4f} is below the allowed {float(ssim):.4f} (least similar "
            f"at x={xs} y={ys}; {nbad} pixels differ by more than {tol_8bit} 8-bit steps, "
            f"largest {stats['max_diff']})"
        )
    else:
        vmax = float(max(stats["max_diff"], tol_8bit + 1))
        write_png_u8(files["diff"], diff_figure(diff, tol_8bit, vmax, "8-bit steps"))
        bad_ys, bad_xs = np.nonzero(diff > tol_8bit)
        rule = (
            f"{nbad} of {diff.size} pixels ({share:.3%}) differ by more than "
            f"{tol_8bit} 8-bit steps (largest {stats['max_diff']}, first at x={bad_xs[0]} "
            f"y={bad_ys[0]}); allowed share {max_share:.3%}"
        )
    return _fail(
        name,
        f"{name}: {rule}. Wrote: actual {files['actual']}, expected {files['expected']}, "
        f"diff {files['diff']}",
        files,
        stats,
    )


def png_data_uri(path: str | os.PathLike) -> str | None:
    """A ``data:image/png;base64,...`` URI of a PNG file, or None when it is gone."""
    try:
        data = Path(path).read_bytes()
    except OSError:
        return None
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")
