"""PLY files read with numpy, to the arrays trimesh's PLY reader gives (see
:mod:`glshade.meshes.native` for what is read and what is left to trimesh).

The header is read line by line (a few lines); a binary body is viewed with one
structured dtype per element, an ASCII body tokenized with numpy and parsed with
``np.fromstring``, as trimesh parses it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glshade.meshes.native_text import Parsed, blank, floats, tokens_per_line, whole_numbers

__all__ = ["ply_arrays", "quads_split"]


def quads_split(quads: np.ndarray) -> np.ndarray:
    """(2n, 3) int64: trimesh's triangles of (n, 4) quads, every quad's (0, 1, 2) first,
    then every quad's (2, 3, 0) (``trimesh.geometry.triangulate_quads``)."""
    return np.vstack((quads[:, [0, 1, 2]], quads[:, [2, 3, 0]])).astype(np.int64)


# the PLY type names trimesh reads
_PLY_TYPES = {
    b"char": "i1",
    b"uchar": "u1",
    b"short": "i2",
    b"ushort": "u2",
    b"int": "i4",
    b"int8": "i1",
    b"int16": "i2",
    b"int32": "i4",
    b"int64": "i8",
    b"uint": "u4",
    b"uint8": "u1",
    b"uint16": "u2",
    b"uint32": "u4",
    b"uint64": "u8",
    b"float": "f4",
    b"float16": "f2",
    b"float32": "f4",
    b"float64": "f8",
    b"double": "f8",
}
_FORMATS = {b"ascii": "<", b"binary_little_endian": "<", b"binary_big_endian": ">"}
_POSITION = ("x", "y", "z")
_NORMAL = ("nx", "ny", "nz")
_RGB = ("red", "green", "blue")
_VERTEX_KINDS = {
    **dict.fromkeys(_POSITION + _NORMAL, ("f4", "f8")),
    **dict.fromkeys((*_RGB, "alpha"), ("u1",)),
}
_INDEX_NAMES = ("vertex_indices", "vertex_index")
# vertex properties trimesh reads as texture coordinates
_TEXCOORD = ("texture_u", "texture_v", "u", "v", "s", "t")


@dataclass(frozen=True)
class _Header:
    """A PLY header this reader takes: the body's offset and format, the vertex
    properties (name, numpy type with byte order) in file order, the face list's count
    and index types."""

    body: int
    ascii: bool
    n_vertices: int
    n_faces: int
    vertex: list[tuple[str, str]]
    count_type: str
    index_type: str


def _ply_header(data: bytes) -> _Header | None:
    """The header of a PLY this reader takes (see the module notes), or None."""
    lines: list[list[bytes]] = []
    pos = 0
    while True:  # the header's lines only (a few dozen at most)
        nl = data.find(b"\n", pos, pos + 4096)
        if nl < 0:
            return None
        raw = data[pos:nl]
        pos = nl + 1
        if not raw.isascii() or any(b < 32 and b not in (9, 13) for b in raw):
            return None
        words = raw.split()
        if b"end_header" in words:
            if words != [b"end_header"]:
                return None
            break
        lines.append(words)
        if len(lines) > 1000:
            return None
    if len(lines) < 2 or lines[0] != [b"ply"] or len(lines[1]) != 3:
        return None
    fmt = lines[1]
    if fmt[0] != b"format" or fmt[1] not in _FORMATS or fmt[2] != b"1.0":
        return None
    endian = _FORMATS[fmt[1]]
    elements: list[tuple[bytes, int, list[list[bytes]]]] = []
    for words in lines[2:]:
        key = words[0] if words else b""
        if key in (b"comment", b"obj_info"):
            if b"texturefile" in b" ".join(words).lower():
                return None
        elif key == b"element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif key == b"property" and elements and len(words) in (3, 5):
            elements[-1][2].append(words[1:])
        else:
            return None
    if [(name, len(props) > 0) for name, _, props in elements] != [
        (b"vertex", True),
        (b"face", True),
    ] or len(elements[1][2]) != 1:
        return None
    (_, n_v, vprops), (_, n_f, fprops) = elements
    vertex: list[tuple[str, str]] = []
    for words in vprops:
        if len(words) != 2 or words[0] not in _PLY_TYPES:
            return None
        name, code = words[1].decode(), _PLY_TYPES[words[0]]
        if name in _TEXCOORD or name in dict(vertex):
            return None
        if name in _VERTEX_KINDS and code not in _VERTEX_KINDS[name]:
            return None  # other properties (a scanner's confidence...) are ignored
        vertex.append((name, endian + code))
    names = {name for name, _ in vertex}
    if not names >= set(_POSITION):
        return None
    if names & set(_NORMAL) and not names >= set(_NORMAL):
        return None
    if names & {*_RGB, "alpha"} and not names >= set(_RGB):
        return None
    face = fprops[0]
    if len(face) != 4 or face[0] != b"list" or face[3].decode() not in _INDEX_NAMES:
        return None
    count, index = _PLY_TYPES.get(face[1], "f"), _PLY_TYPES.get(face[2], "f")
    if count[0] not in "iu" or index[0] not in "iu" or n_v == 0 or n_f == 0:
        return None
    return _Header(pos, fmt[1] == b"ascii", n_v, n_f, vertex, endian + count, endian + index)


def ply_arrays(data: bytes) -> Parsed | None:
    """Vertices, triangles, normals and colours of a PLY (see the module notes), or None.

    Parameters
    ----------
    data : bytes
        The whole file.

    Returns
    -------
    Parsed or None
        The arrays as trimesh's PLY reader gives them (values read as the header's types,
        then widened to float64 / int64).
    """
    head = _ply_header(data)
    if head is None:
        return None
    if head.ascii:
        got = _ply_ascii_body(head, data[head.body :])
    else:
        got = _ply_binary_body(head, data[head.body :])
    if got is None:
        return None
    columns, faces = got
    faces = faces.astype(np.int64)
    if faces.min() < 0 or faces.max() >= head.n_vertices:
        return None  # trimesh's path names the face
    if faces.shape[1] == 4:
        faces = quads_split(faces)
    names = {name for name, _ in head.vertex}

    def stack(keys: tuple[str, ...]) -> np.ndarray:
        return np.column_stack([columns[k] for k in keys])

    return Parsed(
        stack(_POSITION).astype(np.float64),
        faces,
        normals=stack(_NORMAL).astype(np.float64) if names >= set(_NORMAL) else None,
        rgb=stack(_RGB) if names >= set(_RGB) else None,
    )


def _ply_binary_body(head: _Header, body: bytes) -> tuple[dict, np.ndarray] | None:
    """The vertex columns and (m, 3) or (m, 4) face indices of a binary body, or None
    when its length does not match the header or the faces are not all triangles or all
    quads."""
    vertex = np.dtype(head.vertex)
    v_size = head.n_vertices * vertex.itemsize
    count = np.dtype(head.count_type)
    if len(body) < v_size + count.itemsize:
        return None
    width = int(np.frombuffer(body, dtype=count, count=1, offset=v_size)[0])
    if width not in (3, 4):
        return None
    face = np.dtype([("count", count), ("index", np.dtype(head.index_type), (width,))])
    if len(body) != v_size + head.n_faces * face.itemsize:
        return None  # trimesh reports a file of unexpected length
    vertices = np.frombuffer(body, dtype=vertex, count=head.n_vertices)
    faces = np.frombuffer(body, dtype=face, count=head.n_faces, offset=v_size)
    if (faces["count"] != width).any():
        return None  # mixed sizes: trimesh reads them all as the first one's
    return {name: vertices[name] for name, _ in head.vertex}, faces["index"]


def _ply_ascii_body(head: _Header, body: bytes) -> tuple[dict, np.ndarray] | None:
    """The vertex columns and (m, 3) face indices of an ASCII body, or None when its
    lines do not hold the declared rows (one per line, every field present, nothing else
    but blank lines after them) or the faces are not all triangles or all quads of whole
    numbers."""
    if not body.isascii() or (b"\r" in body and body.count(b"\r") != body.count(b"\r\n")):
        return None
    buf = np.frombuffer(body, dtype=np.uint8)
    if ((buf < 32) & ~blank(buf)).any():
        return None
    width = len(head.vertex)
    n_v, n_f = head.n_vertices, head.n_faces
    per_line = tokens_per_line(buf)
    if len(per_line) <= n_v or per_line[n_v] not in (4, 5):
        return None
    corners = int(per_line[n_v]) - 1  # 3 or 4 on every face line
    expect = np.concatenate([np.full(n_v, width), np.full(n_f, corners + 1)])
    if len(per_line) < len(expect) or not np.array_equal(per_line[: len(expect)], expect):
        return None
    if per_line[len(expect) :].any():
        return None  # more rows than declared
    split = int(np.flatnonzero(buf == 10)[n_v - 1]) + 1  # the first face line
    values = floats(body[:split], n_v * width)
    face_rows = whole_numbers(buf[split:], (corners + 1) * n_f)
    if values is None or face_rows is None:
        return None
    rows = values.reshape(n_v, width)
    columns = {}
    for k, (name, code) in enumerate(head.vertex):
        if name not in _VERTEX_KINDS:
            continue  # ignored, as trimesh ignores it
        column = rows[:, k]
        if code[1] == "u" and not ((column == np.floor(column)) & (column >= 0)).all():
            return None  # a colour not whole or negative
        if code[1] == "u" and (column > 255).any():
            return None  # beyond uchar (trimesh wraps it)
        columns[name] = column.astype(code)
    face_rows = face_rows.reshape(n_f, corners + 1)
    if (face_rows[:, 0] != corners).any():
        return None
    index = face_rows[:, 1:]
    if index.max() > min(n_v - 1, np.iinfo(np.dtype(head.index_type)).max):
        return None  # out of range, or beyond the index type (trimesh wraps it)
    return columns, index.astype(head.index_type)
