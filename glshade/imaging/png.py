"""PNG files from numpy arrays: every row filtered "Up", deflated by the standard library's zlib.

Every PNG glshade writes goes through :func:`encode`. pillow (which reads them) writes
PNG too, but its encoder always picks a filter per row by trying all five (libpng's
heuristic), and at the low levels a dataset job uses that search costs about as much as the deflate:
``python benchmarks/png_encode.py`` on the batch's own images (the bunny at 256² and
1024², MSAA 4, 8-bit RGBA; Mesa llvmpipe, 2 cores) took 0.42-0.49 of pillow's time at
zlib level 1 and 0.72-0.74 at level 6, for files from 8 % smaller to 3 % larger
(docs/performance.md). A fixed filter is as valid a PNG as an adaptive one (PNG
specification, section 9); "Up" (each byte less the byte above it) is one numpy
subtraction and gave the smallest files of the five filters but one case (Paeth, 1 %
smaller at 256² level 1, at twice the time).

The rows are converted, filtered and deflated in blocks of about :data:`BLOCK_BYTES`, so
a large image never has a second whole copy in memory.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from glshade.errors import SceneError

__all__ = ["BLOCK_BYTES", "SIGNATURE", "chunk", "encode"]

SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: PNG colour type by channels: grey, grey + alpha, RGB, RGBA.
COLOUR_TYPE = {1: 0, 2: 4, 3: 2, 4: 6}
#: Bytes of filtered rows deflated at a time.
BLOCK_BYTES = 1 << 22
UP = 2  # the filter-type byte that starts every row
#: The most bytes one IDAT chunk holds here (a chunk's length field allows 2**31 - 1).
IDAT_MAX = 1 << 30


def chunk(kind: bytes, data: bytes) -> bytes:
    """A PNG chunk: length, type, data and the CRC of type and data."""
    body = kind + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))


def encode(pixels: np.ndarray, level: int) -> bytes:
    """The bytes of a PNG file of ``pixels``.

    Parameters
    ----------
    pixels : (h, w) or (h, w, c) uint8 or uint16, c in 1..4
        Grey, grey + alpha, RGB or RGBA, row 0 the top; uint16 is written as a 16-bit PNG.
    level : int
        zlib level, 0 (stored) to 9.

    Returns
    -------
    bytes
        Signature, IHDR, IDAT, IEND; no other chunks.
    """
    a = np.asarray(pixels)
    if a.ndim == 2:
        a = a[:, :, None]
    unsigned = a.dtype.kind == "u" and a.dtype.itemsize in (1, 2)  # either byte order
    if not unsigned or a.ndim != 3 or a.shape[2] not in COLOUR_TYPE:
        raise SceneError(f"a PNG holds (h, w[, 1-4]) uint8 or uint16, not {a.dtype} {a.shape}")
    h, w, c = a.shape
    if h < 1 or w < 1 or h >= 2**31 or w >= 2**31:
        raise SceneError(f"a PNG is 1 to 2**31 - 1 pixels a side, not {w}x{h}")
    bits = 8 * a.dtype.itemsize
    big = a.dtype.newbyteorder(">")  # PNG's samples are big-endian
    row_bytes = w * c * a.dtype.itemsize
    header = struct.pack(">IIBBBBB", w, h, bits, COLOUR_TYPE[c], 0, 0, 0)
    z = zlib.compressobj(level)
    parts = []
    step = max(1, BLOCK_BYTES // (row_bytes + 1))
    block = np.empty((min(step, h), row_bytes + 1), np.uint8)
    block[:, 0] = UP
    above = np.zeros((1, row_bytes), np.uint8)  # "Up" on the first row: all zero above it
    for top in range(0, h, step):  # blocks of rows, not rows: a few calls per image
        # the block's rows as big-endian bytes: a view of contiguous 8-bit pixels, else a
        # copy of this block only
        cur = np.ascontiguousarray(a[top : top + step], dtype=big).view(np.uint8)
        cur = cur.reshape(len(cur), row_bytes)
        out = block[: len(cur)]
        np.subtract(cur[:1], above, out=out[:1, 1:])
        np.subtract(cur[1:], cur[:-1], out=out[1:, 1:])
        above = cur[-1:].copy()
        parts.append(z.compress(out.data))
    parts.append(z.flush())
    data = b"".join(parts)
    idat = [chunk(b"IDAT", data[i : i + IDAT_MAX]) for i in range(0, len(data), IDAT_MAX)]
    return b"".join([SIGNATURE, chunk(b"IHDR", header), *idat, chunk(b"IEND", b"")])
