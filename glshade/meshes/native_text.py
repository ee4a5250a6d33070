"""What the numpy mesh readers share: the arrays they return, and tokenizing text.

The readers (:mod:`glshade.meshes.native_obj`, :mod:`glshade.meshes.native_ply`) work on
the file's bytes as a uint8 array: tokens are runs of bytes other than space, tab, CR and
LF, found and counted per line with numpy, never with a loop over lines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Parsed", "blank", "floats", "tokens_per_line", "token_bounds", "whole_numbers"]


@dataclass(frozen=True)
class Parsed:
    """What a file holds, as trimesh would hand it to glshade.

    Attributes
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64, indices into ``vertices``
    normals : (n, 3) float64 or None
        The file's normals as stored (not yet unit length).
    rgb : (n, 3) uint8 or None
        The file's 8-bit vertex colours (sRGB-encoded).
    uvs : (n, 2) float64 or None
        The file's texture coordinates.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    rgb: np.ndarray | None = None
    uvs: np.ndarray | None = None


def floats(text: bytes, count: int) -> np.ndarray | None:
    """``count`` numbers parsed from whitespace-separated ``text`` as trimesh parses them
    (``np.fromstring``), or None when the text does not hold exactly that many."""
    try:
        values = np.fromstring(text.decode("ascii"), sep=" ")
    except ValueError:  # unmatched data
        return None
    return values if values.size == count else None


def blank(buf: np.ndarray) -> np.ndarray:
    """(n,) bool: which bytes of ``buf`` (uint8) are spaces, tabs, CR or LF."""
    return (buf == 32) | (buf == 9) | (buf == 13) | (buf == 10)


def token_bounds(buf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) offsets of the blank-separated tokens of ``buf``."""
    solid = np.concatenate([[False], ~blank(buf), [False]]).view(np.int8)
    edges = np.diff(solid)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def tokens_per_line(buf: np.ndarray) -> np.ndarray:
    """(lines,) int64: how many tokens each LF-ended line of ``buf`` holds."""
    newlines = np.flatnonzero(buf == 10)
    first, _ = token_bounds(buf)
    return np.bincount(np.searchsorted(newlines, first), minlength=len(newlines))


def whole_numbers(buf: np.ndarray, count: int) -> np.ndarray | None:
    """The ``count`` blank-separated decimal numbers of ``buf`` (uint8) as int64, or None
    when a token is not made of digits alone or the count differs. Below 2**53 (every
    index the callers keep) each equals the float64 ``np.fromstring`` parses from it."""
    if (((buf < 48) | (buf > 57)) & ~blank(buf)).any():
        return None
    try:
        values = np.fromstring(buf.tobytes().decode("ascii"), sep=" ", dtype=np.int64)
    except ValueError:
        return None
    return values if values.size == count else None
