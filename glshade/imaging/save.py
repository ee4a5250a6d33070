"""Images to files: 8-bit PNG (from linear float, or bytes already encoded) and ``.npy``,
each written atomically (:func:`glshade.files.atomic_write`); PNG bytes for Jupyter.

PNG encoding is :func:`glshade.imaging.png.encode` (rows filtered "Up", the standard
library's zlib) at level :data:`DEFAULT_COMPRESSION` unless a level is given; the pixels it
is given come from :func:`~glshade.imaging.srgb.to_uint8` or the GPU's 8-bit read-back.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glshade.errors import SceneError
from glshade.files import atomic_write
from glshade.imaging import png
from glshade.imaging.srgb import channels_last, check_encoding, to_uint8

__all__ = [
    "DEFAULT_COMPRESSION",
    "check_compression",
    "png_bytes",
    "save_image",
    "save_npy",
    "save_png",
    "save_png8",
]

IMAGE_EXTENSIONS = (".png", ".npy")

#: The zlib level of a PNG written without one. Chosen by ``benchmarks/png_encode.py`` on
#: rendered RGBA images (Mesa llvmpipe, 2 cores): level 1 encodes in about a quarter of
#: level 6's time (0.24-0.26) for files 23-50 % larger (docs/performance.md).
DEFAULT_COMPRESSION = 1


def _write_png(path: str | Path, u8: np.ndarray, level: int) -> Path:
    return atomic_write(path, lambda f: f.write(png.encode(u8, level)))


def _encoded_array(u8: object) -> np.ndarray:
    """(h, w, c) uint8 with c in 1..4 (from (h, w) or (h, w, c) uint8), else a SceneError."""
    a = np.asarray(u8)
    if a.dtype != np.uint8:
        raise SceneError(f"an 8-bit image must be uint8, got dtype {a.dtype}")
    return channels_last(a, u8)


def check_compression(level: int | None) -> int | None:
    """A PNG zlib level 0-9 (or None: :data:`DEFAULT_COMPRESSION`); SceneError otherwise."""
    if level is None:
        return None
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) or not 0 <= level <= 9:
        raise SceneError(
            f"PNG compression {level!r} must be a whole number from 0 (none, fastest) to 9"
        )
    return int(level)


def compress_level(level: int | None) -> int:
    """The zlib level a PNG is written at: ``level`` checked, :data:`DEFAULT_COMPRESSION`
    for None."""
    checked = check_compression(level)
    return DEFAULT_COMPRESSION if checked is None else checked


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
        zlib level 0-9 (default :data:`DEFAULT_COMPRESSION`, 1: about a quarter of
        the time of 6 for files 23-50 % larger; 9 the smallest, several times slower; 0 stores the
        pixels uncompressed).

    Returns
    -------
    Path
        ``path``.
    """
    level = compress_level(compression)
    return _write_png(path, to_uint8(rgba_float, encoding), level)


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
    level = compress_level(compression)
    return _write_png(path, _encoded_array(u8), level)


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
    return atomic_write(path, lambda f: np.save(f, a, allow_pickle=False))


def save_image(
    path: str | Path, rgba: np.ndarray, encoding: str = "srgb", compression: int | None = None
) -> Path:
    """Save by extension: ``.png`` through :func:`save_png`, ``.npy`` through :func:`save_npy`.

    ``encoding`` and ``compression`` apply to PNG only; ``.npy`` stores the array as given
    (linear float).
    """
    check_encoding(encoding)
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
    u8 = _encoded_array(rgba) if encoded else to_uint8(rgba, encoding)
    return png.encode(u8, DEFAULT_COMPRESSION)
