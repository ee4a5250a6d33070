"""8-bit quantization by table, equal to the formula of :func:`glshade.imaging.srgb.to_uint8`.

``q(x) = floor(255 * f(clip(x, 0, 1)) + 0.5)`` with ``f`` the sRGB curve (or the identity
for linear channels) is a monotone step function of ``x``, so it is fixed by its 255
thresholds: ``t[k]`` is the smallest float (of the image's dtype) with ``q(t[k]) >= k + 1``.
They are found once per (curve, dtype) by bisection on the floats' bit patterns, evaluating
the formula itself, so the table reproduces it bit for bit rather than approximating it.

An image is then encoded without any ``pow``: the value at the start of the pixel's bin
(one of 4096 equal bins over [0, 1]) is looked up and raised by one where the pixel lies
past the next threshold. A bin never holds two thresholds — the steepest step of the curve
is the sRGB linear toe, ``255 * 12.92 / 4096 = 0.80`` steps per bin — so one comparison
suffices. NaN is taken as 0 and +inf as 1, as the formula does.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

BINS = 4096
_INT = {np.dtype(np.float32): np.int32, np.dtype(np.float64): np.int64}


def _reference(x: np.ndarray, curve: Callable | None) -> np.ndarray:
    """The formula: float64 evaluation of ``q`` (the definition the table reproduces)."""
    a = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    if curve is not None:
        a = curve(a)
    return np.floor(a * 255.0 + 0.5)


@functools.cache
def tables(curve: Callable | None, dtype: np.dtype) -> tuple[np.ndarray, np.ndarray]:
    """``(thresholds, start)`` of ``q`` with the monotone ``curve`` on [0, 1] (None: the
    identity): (256,) thresholds of ``dtype`` (the last +inf) and the (BINS,) uint8 value
    at each bin's start. The curve must not step faster than :data:`BINS` / 255 per unit
    (the sRGB curve's steepest is 12.92)."""
    dtype = np.dtype(dtype)
    ints = _INT[dtype]
    k = np.arange(1, 256, dtype=np.float64)
    lo = np.zeros(255, dtype=np.int64)  # bit pattern of 0.0: q = 0 < k
    hi = np.full(255, np.array(1.0, dtype=dtype).view(ints), dtype=np.int64)  # q(1) = 255
    while np.any(hi - lo > 1):  # positive floats sort like their bit patterns
        mid = (lo + hi) // 2
        ok = _reference(mid.astype(ints).view(dtype), curve) >= k
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    thr = np.append(hi.astype(ints).view(dtype), np.array(np.inf, dtype=dtype))
    edges = (np.arange(BINS, dtype=np.float64) / BINS).astype(dtype)
    start = np.searchsorted(thr, edges, side="right").astype(np.uint8)
    thr.setflags(write=False)
    start.setflags(write=False)
    return thr, start


def quantize(x: np.ndarray, curve: Callable | None = None) -> np.ndarray:
    """``q(x)`` as uint8, same shape; ``x`` float32 or float64 (other dtypes: float64)."""
    a = np.asarray(x)
    if a.dtype not in _INT:
        a = a.astype(np.float64)
    thr, start = tables(curve, a.dtype)
    a = np.nan_to_num(a, nan=0.0, posinf=1.0, neginf=0.0)
    np.clip(a, 0.0, 1.0, out=a)
    i = (a * BINS).astype(np.int32)
    np.minimum(i, BINS - 1, out=i)
    v = start[i]
    v += a >= thr[v]
    return v


def encode_uint8(rgba: np.ndarray, curve: Callable | None = None) -> np.ndarray:
    """(h, w, c) uint8 of a (h, w, c) float image: the colour channels (the first 3, or
    the first of 1-2) through ``curve``'s table (e.g. the sRGB encoding), the others
    linear."""
    a = np.asarray(rgba)
    ncolor = 3 if a.shape[2] >= 3 else 1
    out = np.empty(a.shape, dtype=np.uint8)
    out[:, :, :ncolor] = quantize(a[:, :, :ncolor], curve)
    if a.shape[2] > ncolor:
        out[:, :, ncolor:] = quantize(a[:, :, ncolor:], None)
    return out
