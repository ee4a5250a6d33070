"""OBJ files read with numpy, to the arrays trimesh's OBJ reader gives with
``process=False`` (see :mod:`glshade.meshes.native` for what is read and what is left to
trimesh).
"""

from __future__ import annotations

import numpy as np

from glshade.meshes.native_ply import quads_split
from glshade.meshes.native_text import (
    Parsed,
    blank,
    floats,
    token_bounds,
    tokens_per_line,
    whole_numbers,
)

__all__ = ["obj_arrays"]

# text trimesh reads in a way this reader does not follow (materials found anywhere in
# the text, line continuations, its "+e"/"-e" rewrite of the vertex text)
_OBJ_DECLINE = (b"mtllib", b"usemtl", b"\\")


def obj_arrays(data: bytes) -> Parsed | None:
    """Vertices, triangles, texture coordinates and normals of a plain OBJ (see the
    module notes), or None.

    Parameters
    ----------
    data : bytes
        The file, its relative indices already resolved.

    Returns
    -------
    Parsed or None
        What trimesh's OBJ reader returns with ``process=False``: without ``vt``/``vn``
        references, the vertices some face uses, in file order, and the faces renumbered
        to them; with them, one vertex per distinct (position, texture, normal) corner,
        ordered by position index, as trimesh's ``unmerge_faces`` makes them.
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
    padded = np.concatenate([buf, np.frombuffer(b"\n\n\n", dtype=np.uint8)])
    ends = np.flatnonzero(padded[: len(buf) + 1] == 10)  # the newline ending each line
    starts = np.concatenate([[0], ends[:-1] + 1])
    c0, c1, c2 = padded[starts], padded[starts + 1], padded[starts + 2]
    keyword = (c1 == 32) & np.isin(c0, np.frombuffer(b"vfsog", dtype=np.uint8))
    two = (c0 == ord("v")) & (c2 == 32)
    is_vt, is_vn = two & (c1 == ord("t")), two & (c1 == ord("n"))
    if not (keyword | is_vt | is_vn | (c0 == 10) | (c0 == ord("#"))).all():
        return None
    is_v, is_f = keyword & (c0 == ord("v")), keyword & (c0 == ord("f"))
    n_v, n_f = int(is_v.sum()), int(is_f.sum())
    if n_v == 0 or n_f == 0:
        return None  # trimesh's path reports the missing triangles
    kind = np.select([is_v, is_f, is_vt, is_vn], [1, 2, 3, 4], 0).astype(np.uint8)
    byte_kind = np.repeat(kind, ends - starts + 1)[: len(buf)]
    text = buf.copy()
    text[starts[keyword | is_vt | is_vn]] = 32  # keywords become blanks between fields
    text[starts[is_vt | is_vn] + 1] = 32
    v = _rows(text[byte_kind == 1], n_v, (3,))
    vt = _rows(text[byte_kind == 3], int(is_vt.sum()), (2, 3))
    vn = _rows(text[byte_kind == 4], int(is_vn.sum()), (3,))
    f_bytes = text[byte_kind == 2]
    sizes = tokens_per_line(f_bytes)
    if v is None or vt is None or vn is None or len(sizes) != n_f or sizes.min() < 3:
        return None
    streams = _corners(f_bytes, int(sizes.sum()), (len(v), len(vt), len(vn)))
    if streams is None:
        return None
    return _assemble(v, vt[:, :2], vn, streams, sizes)


def _rows(buf: np.ndarray, n: int, widths: tuple[int, ...]) -> np.ndarray | None:
    """(n, w) float64: the numbers of ``n`` records (the bytes of their lines, keyword
    blanked), every line holding the same count w out of ``widths``, parsed as trimesh
    parses them; (0, 3) when there are none, None when they do not fit."""
    if n == 0:
        return np.zeros((0, 3))
    per_line = tokens_per_line(buf)
    width = int(per_line[0]) if len(per_line) else 0
    if width not in widths or len(per_line) != n or (per_line != width).any():
        return None
    raw = buf.tobytes()
    if b"+e" in raw or b"-e" in raw:
        return None  # trimesh rewrites those before parsing
    got = floats(raw, n * width)
    return None if got is None else got.reshape(n, width)


def _corners(
    buf: np.ndarray, count: int, records: tuple[int, int, int]
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None] | None:
    """0-based position, texture and normal indices of the ``count`` face corners in
    ``buf`` (the bytes of the ``f`` lines, keyword blanked), every corner of one form:
    ``a``, ``a/b``, ``a//c`` or ``a/b/c``; None for mixed forms, other bytes, or an index
    outside the ``records`` (v, vt, vn counts) it refers to."""
    slash = buf == ord("/")
    space = blank(buf)
    n_slashes = int(slash.sum())
    double = 0
    if n_slashes:
        before = np.concatenate([[True], space[:-1]])
        after = np.concatenate([space[1:], [True]])
        if (slash & (before | after)).any():
            return None  # "a/", "/b": trimesh reads those its own way
        double = int((slash[:-1] & slash[1:]).sum())
        first, _ = token_bounds(buf)
        if len(first) != count:
            return None
        owner = np.searchsorted(first, np.flatnonzero(slash), side="right") - 1
        per_token = np.bincount(owner, minlength=count)  # slashes per corner
        per = int(per_token[0])
        if per not in (1, 2) or (per_token != per).any() or double not in (0, count):
            return None
        if double and per != 2:
            return None
    per = n_slashes // count  # every corner has this many slashes (checked above)
    has = (True, per == 1 or (per == 2 and not double), per == 2)  # position, texture, normal
    text = np.where(slash, np.uint8(32), buf)
    width = sum(has)
    values = whole_numbers(text, count * width)
    if values is None:
        return None
    values = values.reshape(count, width) - 1
    out: list[np.ndarray | None] = []
    column = 0
    for present, n in zip(has, records, strict=True):
        if not present:
            out.append(None)
            continue
        got = values[:, column]
        column += 1
        if n == 0 or got.min() < 0 or got.max() >= n:
            return None  # trimesh would drop or misread what it cannot index
        out.append(got)
    pos, tex, nrm = out
    assert pos is not None
    return pos, tex, nrm


def _assemble(
    v: np.ndarray,
    vt: np.ndarray,
    vn: np.ndarray,
    streams: tuple[np.ndarray, np.ndarray | None, np.ndarray | None],
    sizes: np.ndarray,
) -> Parsed | None:
    """The mesh trimesh's OBJ reader builds from the corner index streams."""
    pos, tex, nrm = streams
    uniform = (sizes == sizes[0]).all()
    if uniform and sizes[0] > 4:
        return None  # trimesh fans those elsewhere, in an order not followed here
    if uniform:  # one (n, k) array per stream, quads split after the vertices are made
        shape = (-1, int(sizes[0]))
        faces, args = pos.reshape(shape), [a.reshape(shape) for a in (tex, nrm) if a is not None]
    else:  # per line, triangulated first
        tri = _triangle_corners(sizes)
        faces, args = pos[tri], [a[tri] for a in (tex, nrm) if a is not None]
    if not args:
        used = np.zeros(len(v), dtype=bool)
        used[faces] = True
        renumber = np.zeros(len(v), dtype=np.int64)
        renumber[used] = np.arange(int(used.sum()))
        return Parsed(v[used], _triangles(renumber[faces]))
    got = _unmerge(faces, args)
    if got is None:
        return None
    new_faces, mask_v, *masks = got
    uvs = vt[masks.pop(0)] if tex is not None else None
    normals = vn[masks.pop(0)] if nrm is not None else None
    return Parsed(v[mask_v], _triangles(new_faces), normals=normals, uvs=uvs)


def _triangles(faces: np.ndarray) -> np.ndarray:
    """(m, 3) int64: triangles as they are, quads split as trimesh splits them."""
    return quads_split(faces) if faces.shape[1] == 4 else faces.astype(np.int64)


def _unmerge(faces: np.ndarray, args: list[np.ndarray]) -> list[np.ndarray] | None:
    """trimesh's ``unmerge_faces(faces, *args)``: one vertex per distinct (position,
    texture, normal) index tuple, ordered by position index; new faces and the index
    masks. Follows trimesh 5's ``grouping.unique_rows`` (rows packed into one uint64),
    and returns None where that packing does not apply (indices beyond 2**20)."""
    stack = np.column_stack([faces.reshape(-1)] + [a.reshape(-1) for a in args])
    precision = int(np.floor(64 / stack.shape[1]))
    threshold = (2 ** (precision - 1)) - 1
    if not (stack.max() < threshold and stack.min() > -threshold):
        return None
    rows = np.zeros(len(stack), dtype=np.uint64)
    packed = (stack.T + (threshold + 1)).astype(np.uint64)
    for offset, column in enumerate(packed):  # two or three columns
        np.bitwise_xor(rows, column << (offset * precision), out=rows)
    unique, inverse = np.unique(rows, return_index=True, return_inverse=True)[1:]
    pairs = stack[unique]
    order = pairs[:, 0].argsort()
    pairs = pairs[order]
    remap = np.zeros(len(order), dtype=np.int64)
    remap[order] = np.arange(len(order))
    new_faces = remap[inverse].reshape((-1, faces.shape[1]))
    return [new_faces, *pairs.T]


def _triangle_corners(sizes: np.ndarray) -> np.ndarray:
    """(m, 3) int64: which corners (indices into the faces' corners one after the other)
    make each triangle of faces of mixed ``sizes`` (each >= 3), as trimesh's line-by-line
    reader splits them: a quad as (0, 1, 2), (2, 3, 0), a larger polygon as the fan
    (0, i + 1, i + 2)."""
    count = sizes - 2  # triangles per face
    face = np.repeat(np.arange(len(sizes)), count)
    k = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    first = np.repeat(np.cumsum(sizes) - sizes, count)
    tri = np.stack([first, first + k + 1, first + k + 2], axis=1)
    second_half = (sizes[face] == 4) & (k == 1)
    tri[second_half] = first[second_half, None] + np.array([2, 3, 0])
    return tri
