"""Reading the common OBJ and PLY files with numpy alone, without importing trimesh.

trimesh brings scipy and networkx, whose import costs a second or more of a short
command's start-up; most mesh files are plain positions and triangles that numpy reads
in milliseconds. :func:`read_native` is tried by :func:`glshade.meshes.io.load_meshes`
before trimesh, after the file's checks (size budget, OBJ index range, relative indices
resolved). It returns what the trimesh path would return, bit for bit, or None for a file
it does not read exactly as trimesh would; that file is then read by trimesh as before.

Read here:

- **OBJ** made only of ``v x y z`` lines (three numbers), ``f`` lines of positive
  position indices (triangles, quads and larger polygons, triangulated in trimesh's
  order), ``#`` comment lines, ``s``, ``o`` and ``g`` lines and empty lines, in ASCII with
  LF or CRLF line ends (trimesh, not splitting objects or groups, reads such a file as one
  part whatever its ``o`` and ``g`` lines say). As trimesh does with ``process=False``,
  the vertices no face uses are dropped and the faces renumbered (the kept vertices stay
  in file order).
- **PLY** in ``ascii``, ``binary_little_endian`` or ``binary_big_endian``: a ``vertex``
  element with float or double ``x y z`` and optionally ``nx ny nz`` (float or double)
  and ``red green blue`` (``alpha``) as uchar, then a ``face`` element with one list
  property ``vertex_indices`` (or ``vertex_index``) of integers whose counts are all 3 or
  all 4 (quads split as trimesh splits them).

Anything else declines: OBJ texture coordinates, normals, vertex colours, faces all of
one size above four, materials, line continuations, non-ASCII bytes, comments after data
on a line; PLY texture files and coordinates, other elements or properties, mixed or
larger polygons, a body whose length or line count does not match the header, a face
index outside the vertex list (trimesh's path names those errors as it always did).

``GLSHADE_MESH_READER=trimesh`` turns this reader off (every file goes to trimesh).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from glshade import env
from glshade.errors import MeshError
from glshade.meshes.mesh import Mesh
from glshade.meshes.policy import Loader, printable

__all__ = ["READER_ENV", "Parsed", "obj_arrays", "ply_arrays", "read_native"]

READER_ENV = "GLSHADE_MESH_READER"
"""Environment variable (declared in :mod:`glshade.env`): ``auto`` (the default: OBJ and
PLY read here where possible) or ``trimesh`` (every file read by trimesh)."""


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
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    rgb: np.ndarray | None = None


def read_native(path: Path, ext: str, data: bytes, loader: Loader) -> list[Mesh] | None:
    """The meshes of an OBJ or PLY file read without trimesh, or None to let trimesh read it.

    Parameters
    ----------
    path : Path
        The file (for messages, the part's name and ``Mesh.source``).
    ext : str
        Its lower-case extension.
    data : bytes
        Its contents after :func:`glshade.meshes.io._checked`.
    loader : Loader
        The file's references; what it dropped is listed under ``report["ignored"]``.

    Returns
    -------
    list of Mesh or None
        One mesh equal, field by field, to what the trimesh path returns; None where
        this reader does not read the file exactly as trimesh would.

    Raises
    ------
    MeshError
        NaN or Inf coordinates or normals (as the trimesh path words it).
    EnvError
        :data:`READER_ENV` holds something else than ``auto`` or ``trimesh``.
    """
    if env.get(READER_ENV) == "trimesh":
        return None
    if ext == "obj":
        got = obj_arrays(data)
    elif ext == "ply":
        got = ply_arrays(data)
    else:
        return None
    if got is None:
        return None
    return [_mesh(path, got, loader)]


def _mesh(path: Path, got: Parsed, loader: Loader) -> Mesh:
    """The :class:`Mesh` :func:`glshade.meshes.attributes.mesh_from_trimesh` makes of the
    same arrays (identity transform, no texture, no material)."""
    from glshade.meshes.attributes import _unit
    from glshade.meshes.texture import srgb_to_linear

    used: list[str] = []
    normals = colors = None
    if got.normals is not None:
        used.append("vertex normals")
        normals = _unit(got.normals)
    if got.rgb is not None:
        colors = srgb_to_linear(got.rgb.astype(np.float64) / 255.0)
        used.append("vertex colours")
    try:
        return Mesh(
            got.vertices,
            got.faces,
            name=printable(path.stem),
            normals=normals,
            colors=colors,
            material={},
            source=str(path),
            report={"used": used, "ignored": list(loader.dropped)},
        )
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None


def _floats(text: bytes, count: int) -> np.ndarray | None:
    """``count`` numbers parsed from whitespace-separated ``text`` as trimesh parses them
    (``np.fromstring``), or None when the text does not hold exactly that many."""
    try:
        values = np.fromstring(text.decode("ascii"), sep=" ")
    except ValueError:  # unmatched data
        return None
    return values if values.size == count else None


# --- OBJ ---------------------------------------------------------------------------------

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
    if _tokens_per_line(v_bytes).tolist() != [3] * n_v:
        return None
    sizes = _tokens_per_line(f_bytes)
    if len(sizes) != n_f or sizes.min() < 3:
        return None
    v_text = v_bytes.tobytes()
    if b"+e" in v_text or b"-e" in v_text:
        return None  # trimesh rewrites those before parsing
    v = _floats(v_text, 3 * n_v)
    corners = _whole_numbers(f_bytes, int(sizes.sum()))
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


def _quads_split(quads: np.ndarray) -> np.ndarray:
    """(2n, 3) int64: trimesh's triangles of (n, 4) quads, every quad's (0, 1, 2) first,
    then every quad's (2, 3, 0) (``trimesh.geometry.triangulate_quads``)."""
    return np.vstack((quads[:, [0, 1, 2]], quads[:, [2, 3, 0]])).astype(np.int64)


def _obj_triangles(corners: np.ndarray, sizes: np.ndarray) -> np.ndarray | None:
    """(m, 3) int64 triangles of OBJ faces, in trimesh's order, or None.

    ``corners`` holds the faces' 0-based indices one after the other, ``sizes`` each
    face's corner count (>= 3). All triangles or all quads are read by trimesh as one
    array (quads split by :func:`_quads_split`); mixed sizes line by line, a quad as
    (0, 1, 2), (2, 3, 0) and a larger polygon as the fan (0, i + 1, i + 2). Faces all of
    one size above four (trimesh fans them elsewhere) decline."""
    if (sizes == 3).all():
        return corners.reshape(-1, 3)
    if (sizes == 4).all():
        return _quads_split(corners.reshape(-1, 4))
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


def _blank(buf: np.ndarray) -> np.ndarray:
    """(n,) bool: which bytes of ``buf`` (uint8) are spaces, tabs, CR or LF."""
    return (buf == 32) | (buf == 9) | (buf == 13) | (buf == 10)


def _token_bounds(buf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) offsets of the blank-separated tokens of ``buf``."""
    solid = np.concatenate([[False], ~_blank(buf), [False]]).view(np.int8)
    edges = np.diff(solid)
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)


def _tokens_per_line(buf: np.ndarray) -> np.ndarray:
    """(lines,) int64: how many tokens each LF-ended line of ``buf`` holds."""
    newlines = np.flatnonzero(buf == 10)
    first, _ = _token_bounds(buf)
    return np.bincount(np.searchsorted(newlines, first), minlength=len(newlines))


def _whole_numbers(buf: np.ndarray, count: int) -> np.ndarray | None:
    """The ``count`` blank-separated decimal numbers of ``buf`` (uint8) as int64, or None
    when a token is not made of digits alone or the count differs. Below 2**53 (every
    index the callers keep) each equals the float64 ``np.fromstring`` parses from it."""
    if (((buf < 48) | (buf > 57)) & ~_blank(buf)).any():
        return None
    try:
        values = np.fromstring(buf.tobytes().decode("ascii"), sep=" ", dtype=np.int64)
    except ValueError:
        return None
    return values if values.size == count else None


# --- PLY ---------------------------------------------------------------------------------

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
        if code not in _VERTEX_KINDS.get(name, ()) or name in dict(vertex):
            return None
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
        faces = _quads_split(faces)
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
    if ((buf < 32) & ~_blank(buf)).any():
        return None
    width = len(head.vertex)
    n_v, n_f = head.n_vertices, head.n_faces
    per_line = _tokens_per_line(buf)
    if len(per_line) <= n_v or per_line[n_v] not in (4, 5):
        return None
    corners = int(per_line[n_v]) - 1  # 3 or 4 on every face line
    expect = np.concatenate([np.full(n_v, width), np.full(n_f, corners + 1)])
    if len(per_line) < len(expect) or not np.array_equal(per_line[: len(expect)], expect):
        return None
    if per_line[len(expect) :].any():
        return None  # more rows than declared
    split = int(np.flatnonzero(buf == 10)[n_v - 1]) + 1  # the first face line
    values = _floats(body[:split], n_v * width)
    face_rows = _whole_numbers(buf[split:], (corners + 1) * n_f)
    if values is None or face_rows is None:
        return None
    rows = values.reshape(n_v, width)
    columns = {}
    for k, (name, code) in enumerate(head.vertex):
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
