"""OBJ files read with numpy, to the arrays trimesh's OBJ reader gives with
``process=False`` (see :mod:`glshade.meshes.native` for what is read and what is left to
trimesh).
"""

from __future__ import annotations

import numpy as np

from glshade.meshes.native_ply import quads_split
from glshade.meshes.native_text import Parsed, floats, tokens_per_line, whole_numbers

__all__ = ["obj_arrays"]

# text trimesh reads in a way this reader does not follow (materials found anywhere in
# the text, line continuations, its "+e"/"-e" rewrite of the vertex text)
_OBJ_DECLINE = (b"mtllib", b"usemtl", b"\\")


def obj_arrays(data: bytes) -> Parsed | None:
    """Vertices and triangles of a plain OBJ (see the module notes), or None.

    Parameters
    ----------
    data : bytes
        The file, its relative indices already resolved.

    Returns
    -------
    Parsed or None
        The vertices some face uses, in file order, and the faces renumbered to them:
        what trimesh's OBJ reader returns with ``process=False``.
    """
    if not data.isascii() or any(word in data for word in _OBJ_DECLINE):
        return None
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n")
        if b"\r" in data:
            return None
    buf = np.frombuffer(data, dtype=np.uint8)
    if ((buf < 32) & (buf != 10) & (buf != 9)).any() or (buf == 127).any():
        return None
    padded = np.concatenate([buf, np.frombuffer(b"\n\n", dtype=np.uint8)])
    ends = np.flatnonzero(padded[: len(buf) + 1] == 10)  # the newline ending each line
    starts = np.concatenate([[0], ends[:-1] + 1])
    c0, c1 = padded[starts], padded[starts + 1]
    keyword = (c1 == 32) & np.isin(c0, np.frombuffer(b"vfsog", dtype=np.uint8))
    if not (keyword | (c0 == 10) | (c0 == ord("#"))).all():
        return None
    is_v, is_f = keyword & (c0 == ord("v")), keyword & (c0 == ord("f"))
    n_v, n_f = int(is_v.sum()), int(is_f.sum())
    if n_v == 0 or n_f == 0:
        return None  # trimesh's path reports the missing triangles
    line_kind = np.where(is_v, 1, 0) + np.where(is_f, 2, 0)
    byte_kind = np.repeat(line_kind.astype(np.uint8), ends - starts + 1)[: len(buf)]
    text = buf.copy()
    text[starts[keyword]] = 32  # the keyword letters, now blanks between the fields
    v_bytes = text[byte_kind == 1]
    f_bytes = text[byte_kind == 2]
    if tokens_per_line(v_bytes).tolist() != [3] * n_v:
        return None
    sizes = tokens_per_line(f_bytes)
    if len(sizes) != n_f or sizes.min() < 3:
        return None
    v_text = v_bytes.tobytes()
    if b"+e" in v_text or b"-e" in v_text:
        return None  # trimesh rewrites those before parsing
    v = floats(v_text, 3 * n_v)
    corners = whole_numbers(f_bytes, int(sizes.sum()))
    if v is None or corners is None or (corners < 1).any() or (corners > n_v).any():
        return None
    faces = _obj_triangles(corners - 1, sizes)
    if faces is None:
        return None
    used = np.zeros(n_v, dtype=bool)
    used[faces] = True
    renumber = np.zeros(n_v, dtype=np.int64)
    renumber[used] = np.arange(int(used.sum()))
    return Parsed(v.reshape(-1, 3)[used], renumber[faces])


def _obj_triangles(corners: np.ndarray, sizes: np.ndarray) -> np.ndarray | None:
    """(m, 3) int64 triangles of OBJ faces, in trimesh's order, or None.

    ``corners`` holds the faces' 0-based indices one after the other, ``sizes`` each
    face's corner count (>= 3). All triangles or all quads are read by trimesh as one
    array (quads split by :func:`~glshade.meshes.native_ply.quads_split`); mixed sizes line by line, a quad as
    (0, 1, 2), (2, 3, 0) and a larger polygon as the fan (0, i + 1, i + 2). Faces all of
    one size above four (trimesh fans them elsewhere) decline."""
    if (sizes == 3).all():
        return corners.reshape(-1, 3)
    if (sizes == 4).all():
        return quads_split(corners.reshape(-1, 4))
    if (sizes == sizes[0]).all():
        return None
    count = sizes - 2  # triangles per face
    face = np.repeat(np.arange(len(sizes)), count)
    k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    first = np.repeat(np.cumsum(sizes) - sizes, count)
    tri = np.stack([first, first + k + 1, first + k + 2], axis=1)
    second_half = (sizes[face] == 4) & (k == 1)
    tri[second_half] = first[second_half, None] + np.array([2, 3, 0])
    return corners[tri]
