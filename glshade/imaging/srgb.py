"""The sRGB transfer curve and 8-bit quantization of linear images.

Every image glshade takes or returns is **linear** float RGBA, shape (h, w, 4), row 0 at
the top, straight (not premultiplied) alpha, as the renderer produces (SPEC §4). Encoding
to 8-bit sRGB happens once, in :func:`to_uint8`, when an image is written or shown — or on
the GPU with the same tables (:mod:`glshade.gpu.readback`).

Rounding to 8 bits is ``floor(255 x + 0.5)`` after clipping to [0, 1]; NaN becomes 0. Only
colour channels are sRGB-encoded; alpha is always linear. The curve is the formula of
IEC 61966-2-1 in float64 numpy (a colour library's version would be the same few lines, and
the 8-bit tables of :mod:`glshade.imaging.encode` are built from this one).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from glshade.errors import SceneError
from glshade.imaging.encode import encode_uint8

__all__ = ["ENCODINGS", "linear_to_srgb", "srgb_to_linear", "to_uint8"]

ENCODINGS = ("srgb", "linear")


def float_array(x: object) -> np.ndarray:
    """``x`` as float64 (no copy when it already is); a SceneError for a non-numeric dtype."""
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
    a = float_array(x)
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
    a = float_array(x)
    hi = np.power((np.maximum(a, 0.04045) + 0.055) / 1.055, 2.4)
    return _same_float(np.where(a <= 0.04045, a / 12.92, hi), x)


def check_encoding(encoding: str) -> str:
    """``encoding`` if it is one of :data:`ENCODINGS`, else a SceneError listing them."""
    if encoding not in ENCODINGS:
        raise SceneError(
            f"encoding = {encoding!r} is not allowed; use one of: {', '.join(ENCODINGS)}"
        )
    return encoding


def channels_last(a: np.ndarray, given: object) -> np.ndarray:
    """``a`` as (h, w, c) with c in 1..4, from (h, w) or (h, w, c); a SceneError naming the
    shape of ``given`` otherwise."""
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4) or a.shape[0] < 1 or a.shape[1] < 1:
        shape = np.asarray(given).shape
        raise SceneError(f"an image must have shape (h, w), (h, w, 3) or (h, w, 4), got {shape}")
    return a


def image_array(rgba: object, keep_float32: bool = False) -> np.ndarray:
    """(h, w, c) float64 (or float32 kept as it is) with c in 1..4, from (h, w) or (h, w, c)."""
    a = np.asarray(rgba)
    if not (keep_float32 and a.dtype == np.float32):
        a = float_array(rgba)
    return channels_last(a, rgba)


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
    check_encoding(encoding)
    # by table (glshade.imaging.encode): the same bytes as the formula, without a pow
    curve = linear_to_srgb if encoding == "srgb" else None
    return encode_uint8(image_array(rgba, keep_float32=True), curve)


def rgba(color: Sequence[float], what: str) -> np.ndarray:
    """``color`` (3 or 4 finite numbers, linear RGB[A]) as a (4,) float64 RGBA, alpha 1 when
    not given; a SceneError naming ``what`` otherwise."""
    try:
        c = np.asarray(color, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise SceneError(f"{what} = {color!r} must be 3 or 4 numbers (linear RGB[A])") from None
    if c.shape == (3,):
        c = np.append(c, 1.0)
    if c.shape != (4,) or not np.isfinite(c).all():
        raise SceneError(f"{what} = {color!r} must be 3 or 4 finite numbers (linear RGB[A])")
    return c
