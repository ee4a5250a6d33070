"""Checks and repairs of mesh files before trimesh parses them.

:func:`prepare` is called by :func:`glshade.meshes.io.load_mesh` with the file's bytes:

- **Memory budget** (:mod:`glshade.files`): the counts a file *declares* (a PLY header's
  ``element vertex N``, a binary STL's triangle count, an OBJ's ``v``/``f`` records) are
  priced at what reading them costs — about :data:`BYTES_PER_VERTEX` per vertex and
  :data:`BYTES_PER_FACE` per face (trimesh's parse plus glshade's float64 copy, measured:
  trimesh takes 2.7 GB for a binary PLY of 20 M vertices) — and refused beyond the budget
  before anything is allocated. A sparse file that declares 20 M vertices thus fails in
  milliseconds when the budget is smaller, naming both numbers.
- **OBJ text encoding**: OBJ has no declared encoding; a file that is not UTF-8 (a Latin-1
  ``é`` in a comment or an object name) is read as Latin-1 instead of being refused.
- **File names that are not UTF-8** are handed to trimesh in a form it can hash
  (:func:`resolver`).
- **OBJ indices beyond int64**: refused with the line, instead of numpy's OverflowError.
- **OBJ relative (negative) indices**: the OBJ specification defines ``-1`` as the vertex
  defined *most recently before the face line* ("the vertex immediately above", Wavefront
  OBJ spec, *Referencing groups of vertices*), and likewise for ``vt`` and ``vn``.
  trimesh 4.x/5.x resolves them from the end of the *file* (``faces[faces < 0]`` indexes
  the whole vertex array), so a file of several objects, each with ``f -3 -2 -1``, gets
  every face on the last object's vertices. Face lines with negative indices are
  rewritten here with absolute ones before trimesh sees them. This pass costs a Python
  call per face line that has a negative index (the counts before each line come from one
  numpy pass over the bytes); files with absolute indices do not take it.
"""

from __future__ import annotations

import io
import os
import re
from pathlib import Path

import numpy as np

from glshade.errors import MeshError
from glshade.files import check_budget

__all__ = [
    "BYTES_PER_FACE",
    "BYTES_PER_VERTEX",
    "check_declared",
    "file_object",
    "prepare",
    "resolver",
    "resolve_relative_indices",
]

#: Bytes reading one declared vertex costs (trimesh's parse and glshade's copy).
BYTES_PER_VERTEX = 150
#: Bytes reading one declared face costs.
BYTES_PER_FACE = 100

_PLY_ELEMENT = re.compile(rb"^element[ \t]+(\S+)[ \t]+(\S+)", re.MULTILINE)
_OBJ_V = re.compile(rb"^[ \t]*v[ \t]", re.MULTILINE)
_OBJ_F = re.compile(rb"^[ \t]*f[ \t]", re.MULTILINE)
_OBJ_BIG = re.compile(rb"^[ \t]*f[ \t][^\n#]*?(?<![\w.])([+-]?\d{19,})", re.MULTILINE)
_OBJ_NEG = re.compile(rb"^[ \t]*f[ \t][^\n#]*[ \t/]-\d", re.MULTILINE)
_FACE_LINE = re.compile(rb"^([ \t]*f[ \t])([^\n#]*)", re.MULTILINE)
_CORNER = re.compile(rb"(?<![^ \t])(-?\d+)(?:/(-?\d*))?(?:/(-?\d+))?")


def check_declared(path: Path, ext: str, head: bytes, size: int, budget: int | None = None) -> None:
    """Price the counts a PLY header or a binary STL declares, from the file's first bytes
    ``head`` and its ``size``, before the file is read (see
    :func:`glshade.files.read_regular_file`'s ``head_check``).

    Raises
    ------
    MeshError
        The declared contents exceed the memory budget, or a PLY count is not a number.
    """
    if ext == "ply":
        _check_ply(path, head, budget)
    elif ext == "stl":
        _check_stl(path, head, size, budget)


def prepare(path: Path, ext: str, data: bytes, budget: int | None = None) -> bytes:
    """Check ``data`` (the bytes of the mesh file ``path``) and return the bytes trimesh
    should parse: ``data`` itself, or for an OBJ with relative indices the same text with
    absolute ones.

    Raises
    ------
    MeshError
        An OBJ's records exceed the memory budget; an OBJ index beyond int64 or a relative
        index before the first vertex.
    """
    if ext == "obj":
        return _prepare_obj(path, data, budget)
    return data


def _price(path: Path, vertices: int, faces: int, budget: int | None) -> None:
    need = vertices * BYTES_PER_VERTEX + faces * BYTES_PER_FACE
    check_budget(need, f"{path}: {vertices} declared vertices and {faces} faces", MeshError, budget)


def _check_ply(path: Path, data: bytes, budget: int | None) -> None:
    end = data.find(b"end_header", 0, 1 << 16)
    if not data.startswith(b"ply") or end < 0:
        return  # not a PLY header: trimesh's parse error says so
    counts: dict[bytes, int] = {}
    for name, count in _PLY_ELEMENT.findall(data[:end]):
        try:
            n = int(count)
        except ValueError:
            raise MeshError(
                f"{path}: PLY header: element {name.decode(errors='replace')} has count "
                f"{count.decode(errors='replace')!r}, not a whole number"
            ) from None
        if n < 0:
            raise MeshError(f"{path}: PLY header: element {name.decode()} has count {n} < 0")
        counts[name] = counts.get(name, 0) + n
    _price(path, counts.get(b"vertex", 0), counts.get(b"face", 0), budget)


def _check_stl(path: Path, head: bytes, size: int, budget: int | None) -> None:
    if len(head) >= 84:  # a binary STL is 84 + 50 n bytes for its n triangles
        n = int(np.frombuffer(head[80:84], dtype="<u4")[0])
        if size == 84 + 50 * n:
            _price(path, 3 * n, n, budget)


def _prepare_obj(path: Path, data: bytes, budget: int | None) -> bytes:
    _price(path, len(_OBJ_V.findall(data)), len(_OBJ_F.findall(data)), budget)
    big = _OBJ_BIG.search(data)
    if big:
        line = data.count(b"\n", 0, big.start()) + 1
        raise MeshError(
            f"{path}: line {line} uses index {big.group(1).decode()}, beyond any vertex "
            "list (OBJ indices count the vertices defined in the file)"
        )
    if _OBJ_NEG.search(data):
        data = resolve_relative_indices(data, path)
    return data


def file_object(data: bytes, ext: str) -> io.BytesIO | io.StringIO:
    """What to hand trimesh for ``data``: the bytes, or for an OBJ that is not UTF-8 its
    text decoded as Latin-1 (every byte is a character; the legacy encoding of such
    files), since trimesh would otherwise guess an encoding with a library it does not
    require, and fail."""
    if ext == "obj":
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            return io.StringIO(data.decode("latin-1"))
    return io.BytesIO(data)


def resolver(path: Path):
    """trimesh's resolver for the files ``path`` refers to (MTL, textures, glTF buffers).

    trimesh names the loaded geometry after the file and hashes that name as UTF-8; a
    file name that is not UTF-8 (``surrogateescape`` characters) is therefore given to it
    with those bytes shown as U+FFFD. The folder the resolver reads from is unchanged."""
    import trimesh

    res = trimesh.resolvers.FilePathResolver(str(path))
    try:
        res.file_name.encode("utf-8")
    except UnicodeEncodeError:
        shown = os.fsencode(res.file_name).decode("utf-8", errors="replace")
        res.file_name = shown
        res.file_path = os.path.join(res.parent, shown)
    return res


def _record_counts(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Start offset of every line, and the (lines, 3) counts of ``v``, ``vt``, ``vn``
    records on the lines *before* each line (numpy over the bytes, no loop over lines)."""
    buf = np.frombuffer(data + b"\n\0\0\0", dtype=np.uint8)
    starts = np.concatenate([[0], np.flatnonzero(buf[: len(data)] == 10) + 1])
    blank = (buf == 32) | (buf == 9)
    idx = np.where(blank, len(buf) - 1, np.arange(len(buf)))
    first = np.minimum.accumulate(idx[::-1])[::-1][starts]  # first non-blank of each line
    first = np.minimum(first, len(buf) - 4)
    c0, c1, c2 = buf[first], buf[first + 1], buf[first + 2]
    sep1 = (c1 == 32) | (c1 == 9)
    sep2 = (c2 == 32) | (c2 == 9)
    is_v = (c0 == ord("v")) & sep1
    is_vt = (c0 == ord("v")) & (c1 == ord("t")) & sep2
    is_vn = (c0 == ord("v")) & (c1 == ord("n")) & sep2
    kinds = np.stack([is_v, is_vt, is_vn], axis=1).astype(np.int64)
    before = np.cumsum(kinds, axis=0) - kinds
    return starts, before


def resolve_relative_indices(data: bytes, path: Path | str = "OBJ") -> bytes:
    """OBJ bytes with every negative ``f`` index replaced by the absolute one it means.

    ``-k`` on a face line is the k-th most recent ``v`` (``vt``, ``vn`` for the second and
    third numbers of a corner) defined *before that line*: absolute ``n + 1 - k`` with
    ``n`` the count so far (OBJ spec). Positive indices are kept.

    Raises
    ------
    MeshError
        A relative index reaching before the first record (``-5`` after 3 vertices).
    """
    starts, before = _record_counts(data)

    def line(m: re.Match) -> bytes:
        row = int(np.searchsorted(starts, m.start(), side="right")) - 1
        counts = before[row]

        def absolute(token: bytes, slot: int) -> bytes:
            if not token.startswith(b"-"):
                return token
            k = int(token)
            value = int(counts[slot]) + 1 + k
            if value < 1:
                kind, plural = (
                    ("vertex", "vertices"),
                    ("texture", "texture coordinates"),
                    ("normal", "normals"),
                )[slot]
                n = int(counts[slot])
                raw = m.group(0).decode(errors="replace").strip()
                raise MeshError(
                    f"{path}: line {row + 1} ({raw!r}) uses {kind} index {k}, but the file "
                    f"defines {n} {plural} before that line (a relative index counts back "
                    f"from the line: -1 to -{n})"
                )
            return str(value).encode()

        def corner(c: re.Match) -> bytes:
            v = absolute(c.group(1), 0)
            if c.group(2) is None:
                return v
            out = v + b"/" + absolute(c.group(2), 1) if c.group(2) else v + b"/"
            if c.group(3) is not None:
                out += b"/" + absolute(c.group(3), 2)
            return out

        return m.group(1) + _CORNER.sub(corner, m.group(2))

    return _FACE_LINE.sub(line, data)
