"""Scale-free vector arithmetic and the float32 range the GPU computes in.

Lengths here are taken after dividing by the largest component (max-abs), so that a vector
of 1e200 or 1e-200 has a length and a direction: ``sqrt(x·x)`` overflows to inf above
~1e154 and underflows to 0 below ~1e-154 in float64. Only numpy; every stage may import it.
"""

from __future__ import annotations

import numpy as np

#: The largest finite float32 (what the shader and every uploaded buffer hold).
FLOAT32_MAX = float(np.finfo(np.float32).max)


def max_abs(v: np.ndarray) -> np.ndarray:
    """``np.abs(v).max(axis=-1)`` of float64 vectors (..., k), a component at a time: the
    same values (a maximum rounds nothing) in a tenth of the time for (n, 3), numpy's
    slow case of a reduction over a short last axis."""
    if v.ndim < 2 or v.shape[-1] == 0:  # one vector (a scalar), or numpy's own error
        return np.abs(v).max(axis=-1)
    big = np.abs(v[..., 0])
    for k in range(1, v.shape[-1]):  # components, never vectors
        np.maximum(big, np.abs(v[..., k]), out=big)
    return big


def scaled_norm(v: np.ndarray) -> np.ndarray:
    """Euclidean length of vectors (..., k) without overflow or underflow.

    Parameters
    ----------
    v : (..., k) float64

    Returns
    -------
    (...,) float64
        ``|v|``, exact to rounding for every finite input (inf only when the true length
        exceeds the float64 range).
    """
    v = np.asarray(v, dtype=np.float64)
    big = max_abs(v)
    safe = np.where(big > 0, big, 1.0)
    w = v / safe[..., None]
    return big * np.sqrt(np.einsum("...k,...k->...", w, w))


def cross3(a, b) -> np.ndarray:
    """The cross product of two 3-vectors as float64: ``np.cross``'s values (the same
    products and differences, in the same order) without its axis handling (28 us a call
    against 4 here, ``python -m timeit``; the camera code of a batch view calls it ten
    times)."""
    a0, a1, a2 = (float(x) for x in np.asarray(a, dtype=np.float64))
    b0, b1, b2 = (float(x) for x in np.asarray(b, dtype=np.float64))
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


def unit(v: np.ndarray) -> np.ndarray:
    """``v / |v|`` for vectors (..., k) float64 of any finite scale; 0 where ``v`` is 0.

    The vector is divided by its max-abs component first, so 1e200 and 1e-300 components
    normalise like 1 (no overflow to inf, no underflow to a zero length).
    """
    v = np.asarray(v, dtype=np.float64)
    big = max_abs(v)[..., None]
    w = v / np.where(big > 0, big, 1.0)
    length = np.sqrt(np.einsum("...k,...k->...", w, w))[..., None]
    return np.divide(w, length, out=np.zeros_like(w), where=length > 0)


def fits_float32(x: float) -> bool:
    """Whether a finite float64 value stays finite when cast to float32."""
    return abs(x) <= FLOAT32_MAX
