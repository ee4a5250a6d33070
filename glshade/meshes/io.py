"""Reading mesh files (OBJ, PLY, STL, OFF, GLB/glTF) into a :class:`~glshade.meshes.mesh.Mesh`.

trimesh does the parsing. Files are read with ``process=False``: vertices are neither
welded nor reordered here (the normals code welds by position), so an OBJ split along UV
seams, or an STL with three vertices per triangle, keeps its vertex count. Scenes (glTF,
multi-object OBJ) are flattened with every node's transform applied. Polygons are
triangulated by trimesh.

Everything that can go wrong with the file raises :class:`~glshade.errors.MeshError`
naming the path: missing file, a directory, an unsupported extension, content trimesh
cannot parse (garbage, truncated), a face index outside the vertex list, no triangles at
all, NaN/Inf coordinates (the index of the first bad vertex).

trimesh behaviours worked around:

- An OBJ face index of 0 (invalid; OBJ counts from 1) is silently accepted by trimesh and
  wraps to the last vertex, and an index past the end raises a bare ``IndexError``; OBJ
  face lines are therefore checked here first (one regular expression over the text).
- Random bytes in an ``.stl``/``.obj``/``.off`` make trimesh try a text-encoding detector
  and fail with ``ModuleNotFoundError: charset_normalizer``; that is reported as
  "neither valid binary data nor UTF-8 text".
- A text file with no recognizable records (an OBJ or ASCII STL of junk) parses to an
  empty mesh without complaint; it is reported as having no triangles.

Not caught: a binary STL whose length happens to match the triangle count in its header is
accepted whatever its bytes are (the format has no checksum); its coordinates are only
rejected if they are NaN or Inf.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import trimesh

from glshade.errors import MeshError
from glshade.meshes.mesh import Mesh

SUPPORTED_EXTENSIONS: tuple[str, ...] = ("obj", "ply", "stl", "off", "glb", "gltf")
"""File extensions :func:`load_mesh` reads (case-insensitive)."""

_OBJ_VERTEX = re.compile(rb"^[ \t]*v[ \t]", re.MULTILINE)
_OBJ_FACE_LINE = re.compile(rb"^[ \t]*f[ \t]+([^\r\n#]*)", re.MULTILINE)
# first number of each corner token ("7", "7/2", "7//3", "-1/4/4"): the position index
_OBJ_CORNER = re.compile(rb"(?:^|[ \t])([+-]?\d+)")


def _check_obj_indices(path: Path, data: bytes) -> None:
    """Raise MeshError if an OBJ face refers to a vertex the file does not define.

    Positive indices must be in ``1..n`` and negative (relative) ones in ``-n..-1``, with n
    the number of ``v`` records in the whole file (a relative index is only checked
    against that total, which catches every index that cannot be valid anywhere).
    """
    n_vertices = len(_OBJ_VERTEX.findall(data))
    face_text = b" ".join(_OBJ_FACE_LINE.findall(data))
    corners = _OBJ_CORNER.findall(face_text)
    if not corners:
        return
    idx = np.array(corners).astype(np.int64)
    bad = (idx == 0) | (idx > n_vertices) | (idx < -n_vertices)
    if not bad.any():
        return
    value = int(idx[np.flatnonzero(bad)[0]])
    # error path only: find the line to quote
    where = next(
        (
            f"line {k + 1} ({raw.decode(errors='replace').strip()!r})"
            for k, raw in enumerate(data.splitlines())
            if re.match(rb"[ \t]*f[ \t]", raw) and value in _line_indices(raw)
        ),
        "a face",
    )
    raise MeshError(
        f"{path}: {where} uses vertex index {value}, but the file defines {n_vertices} "
        f"vertices (OBJ indices run from 1 to {n_vertices}, or -1 to -{n_vertices} "
        "counting back)"
    )


def _line_indices(raw: bytes) -> set[int]:
    body = re.sub(rb"^[ \t]*f", b"", raw).split(b"#")[0]
    return {int(m) for m in _OBJ_CORNER.findall(body)}


def _read_error(path: Path, ext: str, exc: Exception) -> MeshError:
    if isinstance(exc, ImportError):
        detail = "it is neither valid binary data nor UTF-8 text"
    else:
        detail = f"{type(exc).__name__}: {exc}".strip()
    return MeshError(
        f"{path}: cannot parse the file as {ext.upper()} ({detail}); "
        "is the file complete and of the type its extension says?"
    )


def load_mesh(path: str | os.PathLike[str], name: str | None = None) -> Mesh:
    """Read a triangle mesh from a file in any format listed in :data:`SUPPORTED_EXTENSIONS`.

    Parameters
    ----------
    path : str or path-like
        The file; its extension picks the format.
    name : str, optional
        What the mesh is called in messages; defaults to the file name without extension.

    Returns
    -------
    Mesh
        ``vertices`` (n, 3) float64 as stored in the file (not welded), ``faces`` (m, 3)
        int64, empty ``analytic``. For a scene (glTF, multi-object OBJ) all meshes are
        concatenated with their node transforms applied.

    Raises
    ------
    MeshError
        The file is missing, a directory, of an unsupported type, unreadable, has no
        triangles, a face index out of range, or non-finite coordinates.
    """
    path = Path(path)
    if not path.exists():
        raise MeshError(f"{path}: no such file")
    if path.is_dir():
        raise MeshError(f"{path}: is a directory, not a mesh file")
    ext = path.suffix.lower().lstrip(".")
    if ext not in SUPPORTED_EXTENSIONS:
        shown = f"'.{ext}'" if ext else "no extension"
        raise MeshError(
            f"{path}: cannot tell the mesh format from {shown}; supported extensions: "
            + ", ".join("." + e for e in SUPPORTED_EXTENSIONS)
        )
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MeshError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
    if not data:
        raise MeshError(f"{path}: the file is empty")
    if ext == "obj":
        _check_obj_indices(path, data)

    try:
        loaded = trimesh.load(str(path), file_type=ext, force="mesh", process=False)
        if isinstance(loaded, trimesh.Scene):  # force="mesh" normally flattens already
            loaded = loaded.to_mesh()
        vertices = np.asarray(loaded.vertices, dtype=np.float64)
        faces = np.asarray(loaded.faces)
    except Exception as exc:  # trimesh raises whatever its parsers hit
        raise _read_error(path, ext, exc) from exc

    if faces.size == 0:
        raise MeshError(
            f"{path}: the file contains no triangles (only points or lines, or content "
            f"trimesh did not recognize as {ext.upper()})"
        )
    try:
        return Mesh(vertices, faces.reshape(-1, 3), name=name or path.stem)
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None
