"""Images in and out: sRGB encoding, atomic PNG / ``.npy`` writes, heatmaps and grids.

Pure numpy and pillow; nothing here touches OpenGL. Every image a function here takes or
returns is **linear** float RGBA, shape (h, w, 4), row 0 at the top, straight (not
premultiplied) alpha, as the renderer produces (SPEC §4). Encoding to 8-bit sRGB happens
once, in :func:`to_uint8`, when an image is written or shown — or on the GPU with the same
tables (:mod:`glshade.gpu.readback`), whose bytes :func:`save_png8` writes as they are.

Choices:

- Rounding to 8 bits is ``floor(255 x + 0.5)`` after clipping to [0, 1]; NaN becomes 0.
  Only colour channels are sRGB-encoded; alpha is always linear.
- Writes are atomic: the bytes go to a hidden temporary file in the destination directory,
  which then replaces the destination with :func:`os.replace`. On any failure the
  temporary file is removed and an existing destination is left untouched. A missing
  parent directory is created (``mkdir(parents=True)``); a path that cannot be written
  raises :class:`~glshade.errors.GlshadeError` naming it.
- :func:`heatmap` colour tables are matplotlib's published sRGB colours (16 keys,
  interpolated in sRGB) converted to linear, so a heatmap saved with the default sRGB
  encoding shows the colormap's real colours.
- :func:`grid` draws its background and labels on an 8-bit sRGB layer with pillow (so text
  antialiasing looks as it does everywhere else), converts that layer to linear with
  :func:`srgb_to_linear` and composites the tiles over it in linear light. The result is
  linear like any other image, and encoding it reproduces the drawn 8-bit layer exactly.
"""

from __future__ import annotations

import io
import math
import os
import secrets
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import BinaryIO

import numpy as np

from glshade.errors import GlshadeError, SceneError
from glshade.imaging.encode import encode_uint8

__all__ = [
    "COLORMAPS",
    "colorbar",
    "grid",
    "heatmap",
    "linear_to_srgb",
    "png_bytes",
    "save_image",
    "save_npy",
    "save_png",
    "save_png8",
    "srgb_to_linear",
    "to_uint8",
]

ENCODINGS = ("srgb", "linear")
IMAGE_EXTENSIONS = (".png", ".npy")


# --- the sRGB curve ----------------------------------------------------------------------


def _float_array(x: object) -> np.ndarray:
    a = np.asarray(x)
    if not (
        np.issubdtype(a.dtype, np.floating)
        or np.issubdtype(a.dtype, np.integer)
        or a.dtype == np.bool_
    ):
        raise SceneError(f"expected a numeric array, got dtype {a.dtype}")
    return a.astype(np.float64, copy=False)


def _same_float(result: np.ndarray, like: object) -> np.ndarray:
    """Return ``result`` in the float dtype of ``like`` (float64 for non-float input)."""
    dtype = np.asarray(like).dtype
    return result.astype(dtype if np.issubdtype(dtype, np.floating) else np.float64, copy=False)


def linear_to_srgb(x: np.ndarray | float) -> np.ndarray:
    """Encode linear values with the sRGB transfer curve (IEC 61966-2-1).

    ``12.92 x`` for ``x <= 0.0031308``, else ``1.055 x**(1/2.4) - 0.055``.

    Parameters
    ----------
    x : array_like of float, any shape
        Linear values; not clipped (negative values follow the linear segment).

    Returns
    -------
    ndarray, same shape, the float dtype of ``x`` (float64 for integer input)
    """
    a = _float_array(x)
    hi = 1.055 * np.power(np.maximum(a, 0.0031308), 1.0 / 2.4) - 0.055
    return _same_float(np.where(a <= 0.0031308, 12.92 * a, hi), x)


def srgb_to_linear(x: np.ndarray | float) -> np.ndarray:
    """Decode sRGB-encoded values to linear; the exact inverse of :func:`linear_to_srgb`.

    ``x / 12.92`` for ``x <= 0.04045``, else ``((x + 0.055) / 1.055)**2.4``.

    Parameters
    ----------
    x : array_like of float, any shape
        sRGB-encoded values in [0, 1] (not clipped).

    Returns
    -------
    ndarray, same shape, the float dtype of ``x`` (float64 for integer input)
    """
    a = _float_array(x)
    hi = np.power((np.maximum(a, 0.04045) + 0.055) / 1.055, 2.4)
    return _same_float(np.where(a <= 0.04045, a / 12.92, hi), x)


def _check_encoding(encoding: str) -> str:
    if encoding not in ENCODINGS:
        raise SceneError(
            f"encoding = {encoding!r} is not allowed; use one of: {', '.join(ENCODINGS)}"
        )
    return encoding


def _channels_last(a: np.ndarray, given: object) -> np.ndarray:
    """``a`` as (h, w, c) with c in 1..4, from (h, w) or (h, w, c); a SceneError naming the
    shape of ``given`` otherwise."""
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4) or a.shape[0] < 1 or a.shape[1] < 1:
        raise SceneError(
            f"an image must have shape (h, w), (h, w, 3) or (h, w, 4), got {np.shape(given)}"
        )
    return a


def _image_array(rgba: object, keep_float32: bool = False) -> np.ndarray:
    """(h, w, c) float64 (or float32 kept as it is) with c in 1..4, from (h, w) or (h, w, c)."""
    a = np.asarray(rgba)
    if not (keep_float32 and a.dtype == np.float32):
        a = _float_array(rgba)
    return _channels_last(a, rgba)


def to_uint8(rgba: np.ndarray, encoding: str = "srgb") -> np.ndarray:
    """Quantize a linear float image to 8 bits.

    Parameters
    ----------
    rgba : (h, w, 4) float
        Linear RGBA; (h, w, 3) RGB, (h, w, 2) grey + alpha and (h, w) grey also work.
    encoding : {"srgb", "linear"}
        ``"srgb"`` applies :func:`linear_to_srgb` to the colour channels; alpha is always
        stored linear.

    Returns
    -------
    (h, w, c) uint8
        ``floor(255 * clip(v, 0, 1) + 0.5)``, NaN taken as 0; ``c`` as given, and 1 for
        (h, w) input.
    """
    _check_encoding(encoding)
    # by table (glshade.imaging.encode): the same bytes as the formula, without a pow
    curve = linear_to_srgb if encoding == "srgb" else None
    return encode_uint8(_image_array(rgba, keep_float32=True), curve)


# --- atomic writes -----------------------------------------------------------------------


def _atomic_write(path: str | Path, write: Callable[[BinaryIO], None]) -> Path:
    """Call ``write(file)`` on a temporary file beside ``path``, then move it into place."""
    path = Path(path)
    if path.name in ("", ".", ".."):
        raise GlshadeError(f"cannot write {str(path)!r}: not a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as e:
        raise GlshadeError(
            f"cannot create the directory {path.parent} for {path}: "
            f"{getattr(e, 'strerror', None) or e}"
        ) from None
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = path.with_name(_temp_name(path.name))
        try:
            with _PENDING_LOCK:  # a stopping process (discard_pending_writes) makes no more
                _PENDING.add(tmp)
                fd = os.open(tmp, flags, 0o666)  # 0o666 minus umask, like open(path, "wb")
            break
        except FileExistsError:
            _PENDING.discard(tmp)
            continue
        except OSError as e:
            _PENDING.discard(tmp)
            raise GlshadeError(f"cannot write {path}: {e.strerror or e}") from None
    else:  # pragma: no cover - 100 random name collisions
        raise GlshadeError(f"cannot write {path}: no free temporary file name")
    done = False
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
        done = True
    except OSError as e:
        raise GlshadeError(f"cannot write {path}: {e.strerror or e}") from None
    finally:
        if not done:
            try:
                os.unlink(tmp)
            except OSError:
                pass
        _PENDING.discard(tmp)
    return path


#: Temporary files of the writes in progress in this process (see discard_pending_writes).
_PENDING: set[Path] = set()
_PENDING_LOCK = threading.RLock()

#: The longest file name most file systems take (bytes); the temporary name stays within.
NAME_MAX = 255


def _temp_name(name: str) -> str:
    """A hidden, random temporary name beside ``name``: ``.NAME.XXXXXXXX.tmp``, with NAME
    cut (at a character) so that the whole stays within :data:`NAME_MAX` bytes even when
    ``name`` itself is near the limit."""
    tag = f".{secrets.token_hex(4)}.tmp"
    while len(os.fsencode("." + name + tag)) > NAME_MAX and name:
        name = name[:-1]
    return "." + name + tag


def remove_temporaries(outputs) -> list[Path]:
    """Remove the temporary files that atomic writes of ``outputs`` (paths) left behind
    in another process that died mid-write (SIGKILL leaves no time to clean up): the
    ``.NAME.XXXXXXXX.tmp`` files beside each output whose NAME starts with the output's
    stem (so a job's extra outputs, ``stem_depth.png``, are covered too). Call it only once
    no process can still be writing them. Returns what was removed."""
    removed = []
    by_dir: dict[Path, set[str]] = {}
    for out in outputs:
        out = Path(out)
        by_dir.setdefault(out.parent, set()).add(out.stem)
    for folder, stems in by_dir.items():
        try:
            names = os.listdir(folder)
        except OSError:
            continue
        for n in names:
            tag = n[-13:]
            if not (n.startswith(".") and len(n) > 14 and tag.endswith(".tmp")):
                continue
            if not (tag[0] == "." and all(c in "0123456789abcdef" for c in tag[1:9])):
                continue
            base = n[1:-13]
            if any(base.startswith(st) or st.startswith(base) for st in stems):
                try:
                    os.unlink(folder / n)
                    removed.append(folder / n)
                except OSError:
                    pass
    return removed


def discard_pending_writes() -> None:
    """Remove the temporary files of the atomic writes in progress in this process.

    For a signal handler that ends the process with :func:`os._exit` (which skips the
    ``finally`` clauses that normally remove them), as batch's pool workers do on SIGTERM.
    The lock stays held: no other thread of this process starts a temporary file after.
    """
    _PENDING_LOCK.acquire(timeout=2.0)
    for tmp in list(_PENDING):
        try:
            os.unlink(tmp)
        except OSError:
            pass


def _pil_image(rgba: np.ndarray, encoding: str):
    return _pil_uint8(to_uint8(rgba, encoding))


def _pil_uint8(u8: np.ndarray):
    from PIL import Image

    mode = {1: "L", 2: "LA", 3: "RGB", 4: "RGBA"}[u8.shape[2]]
    return Image.fromarray(u8[:, :, 0] if mode == "L" else u8, mode=mode)


def _encoded_array(u8: object) -> np.ndarray:
    """(h, w, c) uint8 with c in 1..4 (from (h, w) or (h, w, c) uint8), else a SceneError."""
    a = np.asarray(u8)
    if a.dtype != np.uint8:
        raise SceneError(f"an 8-bit image must be uint8, got dtype {a.dtype}")
    return _channels_last(a, u8)


def check_compression(level: int | None) -> int | None:
    """A PNG zlib level 0-9 (or None: pillow's default, 6); SceneError otherwise."""
    if level is None:
        return None
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) or not 0 <= level <= 9:
        raise SceneError(
            f"PNG compression {level!r} must be a whole number from 0 (none, fastest) to 9"
        )
    return int(level)


def save_png(
    path: str | Path,
    rgba_float: np.ndarray,
    encoding: str = "srgb",
    compression: int | None = None,
) -> Path:
    """Write a linear float image as an 8-bit PNG, atomically.

    Parameters
    ----------
    path : str or Path
        Destination; its parent directories are created if missing.
    rgba_float : (h, w, 4) float
        Linear RGBA (or (h, w, 3), (h, w, 2), (h, w)); see :func:`to_uint8`.
    encoding : {"srgb", "linear"}
        How the colour channels are encoded.
    compression : int, optional
        zlib level 0-9 (default: pillow's 6); 1 writes several times faster than 6 for
        files a few percent larger, 0 stores the pixels uncompressed.

    Returns
    -------
    Path
        ``path``.
    """
    kw = {} if check_compression(compression) is None else {"compress_level": compression}
    image = _pil_image(rgba_float, encoding)
    return _atomic_write(path, lambda f: image.save(f, format="PNG", **kw))


def save_png8(path: str | Path, u8: np.ndarray, compression: int | None = None) -> Path:
    """Write an image already encoded to 8 bits (e.g. a render's ``color8``, or
    :func:`to_uint8` of a float image) as a PNG, atomically, bytes as given.

    Parameters
    ----------
    path : str or Path
    u8 : (h, w, 4) uint8
        (or (h, w, 3), (h, w, 2), (h, w)); row 0 the top.
    compression : int, optional
        As :func:`save_png`.
    """
    kw = {} if check_compression(compression) is None else {"compress_level": compression}
    image = _pil_uint8(_encoded_array(u8))
    return _atomic_write(path, lambda f: image.save(f, format="PNG", **kw))


def save_npy(path: str | Path, array: np.ndarray) -> Path:
    """Write an array (e.g. the linear float32 render) as ``.npy``, atomically, no pickle.

    Parameters
    ----------
    path : str or Path
        Destination, written as given (no ``.npy`` is appended).
    array : ndarray, numeric, any shape

    Returns
    -------
    Path
        ``path``.
    """
    a = np.asarray(array)
    if a.dtype.hasobject:
        raise SceneError(f"cannot save an array of dtype {a.dtype} as .npy; give a numeric array")
    return _atomic_write(path, lambda f: np.save(f, a, allow_pickle=False))


def save_image(
    path: str | Path, rgba: np.ndarray, encoding: str = "srgb", compression: int | None = None
) -> Path:
    """Save by extension: ``.png`` through :func:`save_png`, ``.npy`` through :func:`save_npy`.

    ``encoding`` and ``compression`` apply to PNG only; ``.npy`` stores the array as given
    (linear float).
    """
    _check_encoding(encoding)
    suffix = Path(path).suffix.lower()
    if suffix == ".png":
        return save_png(path, rgba, encoding, compression)
    if suffix == ".npy":
        return save_npy(path, rgba)
    raise SceneError(
        f"{path}: cannot write images with extension {suffix or '(none)'!r}; "
        f"use one of: {', '.join(IMAGE_EXTENSIONS)}"
    )


def png_bytes(rgba: np.ndarray, encoding: str = "srgb", encoded: bool = False) -> bytes:
    """The PNG file of an image as bytes (for Jupyter's ``_repr_png_``).

    Parameters
    ----------
    rgba : (h, w, 4) float
        Linear RGBA; see :func:`to_uint8`.
    encoding : {"srgb", "linear"}
    encoded : bool
        ``rgba`` is already 8-bit (uint8, e.g. a render's ``color8``): written as given.
    """
    buf = io.BytesIO()
    image = _pil_uint8(_encoded_array(rgba)) if encoded else _pil_image(rgba, encoding)
    image.save(buf, format="PNG")
    return buf.getvalue()


# --- heatmaps ----------------------------------------------------------------------------

#: sRGB key colours, evenly spaced from 0 to 1, of matplotlib's perceptual colormaps.
COLORMAPS: dict[str, np.ndarray] = {
    "inferno": np.array(
        [
            (0.001462, 0.000466, 0.013866),
            (0.046915, 0.030324, 0.150164),
            (0.142378, 0.046242, 0.308553),
            (0.258234, 0.038571, 0.406485),
            (0.366529, 0.071579, 0.431994),
            (0.472328, 0.110547, 0.428334),
            (0.578304, 0.148039, 0.404411),
            (0.682656, 0.189501, 0.360757),
            (0.780517, 0.243327, 0.299523),
            (0.865006, 0.316822, 0.226055),
            (0.929644, 0.411479, 0.145367),
            (0.970919, 0.522853, 0.058367),
            (0.987622, 0.645320, 0.039886),
            (0.978806, 0.774545, 0.176037),
            (0.950018, 0.903409, 0.380271),
            (0.988362, 0.998364, 0.644924),
        ]
    ),
    "magma": np.array(
        [
            (0.001462, 0.000466, 0.013866),
            (0.043830, 0.033830, 0.141886),
            (0.123833, 0.067295, 0.295879),
            (0.232077, 0.059889, 0.437695),
            (0.341482, 0.080564, 0.492631),
            (0.445163, 0.122724, 0.506901),
            (0.550287, 0.161158, 0.505719),
            (0.658483, 0.196027, 0.490253),
            (0.767398, 0.233705, 0.457755),
            (0.868793, 0.287728, 0.409303),
            (0.944006, 0.377643, 0.365136),
            (0.981000, 0.498428, 0.369734),
            (0.994738, 0.624350, 0.427397),
            (0.997228, 0.747981, 0.516859),
            (0.993170, 0.870024, 0.626189),
            (0.987053, 0.991438, 0.749504),
        ]
    ),
}


def _colormap(name: str) -> np.ndarray:
    if name not in COLORMAPS:
        raise SceneError(f"cmap = {name!r} is not allowed; use one of: {', '.join(COLORMAPS)}")
    return COLORMAPS[name]


def _apply_colormap(t: np.ndarray, cmap: str) -> np.ndarray:
    """(...) t in [0, 1] -> (..., 3) float64 linear RGB."""
    keys = _colormap(cmap)
    x = np.linspace(0.0, 1.0, len(keys))
    srgb = np.stack([np.interp(t, x, keys[:, i]) for i in range(3)], axis=-1)
    return srgb_to_linear(srgb)


def heatmap(
    values: np.ndarray,
    vmax: float | None = None,
    cmap: str = "inferno",
    mask: np.ndarray | None = None,
    background: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
) -> np.ndarray:
    """Map ``|values|`` through a colormap, e.g. for per-pixel error images.

    Parameters
    ----------
    values : (h, w) float
        Any real values; the absolute value is shown. A ``numpy.ma`` masked array's mask
        is honoured.
    vmax : float, optional
        The value shown as the colormap's last colour (larger values clip to it). Default:
        the largest finite ``|value|`` on the valid pixels (1 if there is none or it is 0).
    cmap : {"inferno", "magma"}
    mask : (h, w) bool, optional
        True where ``values`` is valid (the surface, e.g. ``alpha > 0``). Pixels where it is
        False, and NaN / Inf pixels, get ``background``.
    background : 4 floats
        Linear RGBA for invalid pixels; transparent by default.

    Returns
    -------
    (h, w, 4) float32
        Linear RGBA, alpha 1 on valid pixels.
    """
    if np.ma.isMaskedArray(values):
        masked = np.ma.getmaskarray(values)
        values = np.ma.getdata(values)
    else:
        masked = None
    v = np.abs(_float_array(values))
    if v.ndim != 2:
        raise SceneError(f"heatmap values must have shape (h, w), got {v.shape}")
    valid = np.isfinite(v)
    if masked is not None:
        valid &= ~masked
    if mask is not None:
        m = np.asarray(mask)
        if m.shape != v.shape:
            raise SceneError(f"heatmap mask has shape {m.shape}, values have {v.shape}")
        valid &= m.astype(bool)
    if vmax is None:
        vmax = float(v[valid].max()) if valid.any() else 0.0
        if not vmax > 0.0:
            vmax = 1.0
    elif (
        isinstance(vmax, bool)
        or not isinstance(vmax, (int, float, np.number))
        or not (math.isfinite(float(vmax)) and float(vmax) > 0.0)
    ):
        raise SceneError(f"heatmap vmax = {vmax!r} must be a finite number > 0")
    t = np.clip(np.where(valid, v, 0.0) / float(vmax), 0.0, 1.0)
    out = np.empty((*v.shape, 4), dtype=np.float64)
    out[..., :3] = _apply_colormap(t, cmap)
    out[..., 3] = 1.0
    out[~valid] = _rgba(background, "background")
    return out.astype(np.float32)


def colorbar(height: int, width: int = 16, cmap: str = "inferno") -> np.ndarray:
    """A vertical colour ramp for a :func:`heatmap`: top row = ``vmax``, bottom row = 0.

    Returns
    -------
    (height, width, 4) float32
        Linear RGBA, opaque.
    """
    if (
        isinstance(height, bool)
        or isinstance(width, bool)
        or not isinstance(height, int)
        or not isinstance(width, int)
        or height < 1
        or width < 1
    ):
        raise SceneError(f"colorbar size {height!r} x {width!r} must be whole numbers >= 1")
    t = np.linspace(1.0, 0.0, height) if height > 1 else np.ones(1)
    rgb = _apply_colormap(t, cmap)
    out = np.ones((height, width, 4), dtype=np.float64)
    out[..., :3] = rgb[:, None, :]
    return out.astype(np.float32)


# --- grids -------------------------------------------------------------------------------


def _rgba(color: Sequence[float], what: str) -> np.ndarray:
    try:
        c = np.asarray(color, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise SceneError(f"{what} = {color!r} must be 3 or 4 numbers (linear RGB[A])") from None
    if c.shape == (3,):
        c = np.append(c, 1.0)
    if c.shape != (4,) or not np.isfinite(c).all():
        raise SceneError(f"{what} = {color!r} must be 3 or 4 finite numbers (linear RGB[A])")
    return c


def _load_font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: the fixed bitmap font
        return ImageFont.load_default()


def _fit_text(draw, text: str, font, width: int) -> str:
    """``text``, shortened with an ellipsis until it is at most ``width`` pixels wide."""
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…" if text else ""


def grid(
    images: Sequence[np.ndarray],
    labels: Sequence[str] | None = None,
    ncols: int | None = None,
    padding: int = 4,
    label_height: int = 18,
    background: Sequence[float] = (0.12, 0.12, 0.12, 1.0),
    row_titles: Sequence[str] | None = None,
) -> np.ndarray:
    """Compose equally sized images into one labelled grid.

    Layout (all in pixels; ``lh = label_height`` if ``labels`` is given, else 0;
    ``tw`` = width of the row-title column, 0 without ``row_titles``)::

        W = tw + padding + ncols * (w + padding)
        H = padding + nrows * (lh + h + padding)

    Tile ``i`` goes to row ``i // ncols``, column ``i % ncols``; its label is drawn in
    white, centred in the ``lh`` band above it (shortened with "…" if wider than the tile).

    Parameters
    ----------
    images : sequence of (h, w, 4) float
        Linear RGBA tiles (or (h, w, 3), taken as opaque), all the same h and w. Tiles are
        composited over ``background`` with straight alpha.
    labels : sequence of str, optional
        One per image.
    ncols : int, optional
        Tiles per row; default all in one row.
    padding : int
        Gap around and between tiles.
    label_height : int
        Height of the label band above each tile.
    background : 3 or 4 floats
        Linear RGB[A] of the gaps and label bands.
    row_titles : sequence of str, optional
        One per row, drawn in a column to the left of the grid.

    Returns
    -------
    (H, W, 4) float32
        Linear RGBA (see the module notes on how labels are drawn).
    """
    from PIL import Image, ImageDraw

    if isinstance(images, np.ndarray) and images.ndim == 3:
        images = [images]
    tiles = [_image_array(im) for im in images]
    if not tiles:
        raise SceneError("grid needs at least one image")
    h, w, _ = tiles[0].shape
    for i, t in enumerate(tiles):
        if t.shape[:2] != (h, w) or t.shape[2] not in (3, 4):
            raise SceneError(f"grid image {i} has shape {t.shape}; all must be ({h}, {w}, 4)")
    n = len(tiles)
    for name, value in (("padding", padding), ("label_height", label_height)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise SceneError(f"grid {name} = {value!r} must be a whole number >= 0")
    if ncols is None:
        ncols = n
    if isinstance(ncols, bool) or not isinstance(ncols, int) or ncols < 1:
        raise SceneError(f"grid ncols = {ncols!r} must be a whole number >= 1")
    ncols = min(ncols, n)
    nrows = -(-n // ncols)
    if labels is not None and len(labels) != n:
        raise SceneError(f"grid has {n} images but {len(labels)} labels")
    if row_titles is not None and len(row_titles) != nrows:
        raise SceneError(f"grid has {nrows} rows but {len(row_titles)} row titles")
    lh = label_height if labels is not None else 0
    bg = _rgba(background, "grid background")

    font = _load_font(max(8, min(lh, h) - 6) if lh else max(8, min(18, h) - 6))
    measure = ImageDraw.Draw(Image.new("L", (1, 1)))
    tw = 0
    if row_titles is not None:
        tw = padding + max(
            int(math.ceil(measure.textlength(str(t), font=font))) for t in row_titles
        )
    width = tw + padding + ncols * (w + padding)
    height = padding + nrows * (lh + h + padding)

    # Background and text, in 8-bit sRGB.
    bg8 = to_uint8(bg[None, None, :])[0, 0]
    layer = Image.new("RGBA", (width, height), tuple(int(c) for c in bg8))
    draw = ImageDraw.Draw(layer)
    white = (255, 255, 255, 255)

    def origin(i: int) -> tuple[int, int]:
        r, c = divmod(i, ncols)
        return tw + padding + c * (w + padding), padding + r * (lh + h + padding)

    if lh:
        for i, label in enumerate(labels):
            x0, y0 = origin(i)
            text = _fit_text(draw, str(label), font, w)
            left, top, right, bottom = draw.textbbox((0, 0), text, font=font)
            xy = (x0 + (w - (right - left)) // 2 - left, y0 + (lh - (bottom - top)) // 2 - top)
            draw.text(xy, text, fill=white, font=font)
    if row_titles is not None:
        for r, title in enumerate(row_titles):
            left, top, right, bottom = draw.textbbox((0, 0), str(title), font=font)
            y = padding + r * (lh + h + padding) + lh + (h - (bottom - top)) // 2 - top
            draw.text((padding - left, y), str(title), fill=white, font=font)

    u8 = np.asarray(layer, dtype=np.float64) / 255.0
    out = u8.copy()
    out[..., :3] = srgb_to_linear(u8[..., :3])
    bg_lin = out[0, 0].copy()  # the background as quantized, so the gaps encode to bg8

    for i, tile in enumerate(tiles):
        x0, y0 = origin(i)
        y0 += lh
        t = np.clip(np.nan_to_num(tile, nan=0.0), 0.0, None)
        if t.shape[2] == 3:
            t = np.concatenate([t, np.ones((h, w, 1))], axis=2)
        a = np.clip(t[..., 3:4], 0.0, 1.0)
        out_a = a + bg_lin[3] * (1.0 - a)
        rgb = t[..., :3] * a + bg_lin[:3] * bg_lin[3] * (1.0 - a)
        rgb = np.divide(rgb, out_a, out=np.zeros_like(rgb), where=out_a > 0)
        out[y0 : y0 + h, x0 : x0 + w, :3] = rgb
        out[y0 : y0 + h, x0 : x0 + w, 3] = out_a[..., 0]
    return out.astype(np.float32)
