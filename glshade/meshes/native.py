"""Reading the common OBJ, PLY and STL files with numpy alone, without importing trimesh.

trimesh brings scipy and networkx, whose import costs a second or more of a short
command's start-up; most mesh files are plain positions and triangles that numpy reads
in milliseconds. :func:`read_native` is tried by :func:`glshade.meshes.io.load_meshes`
before trimesh, after the file's checks (size budget, OBJ index range, relative indices
resolved). It returns what the trimesh path would return, bit for bit, or None for a file
it does not read exactly as trimesh would; that file is then read by trimesh as before.

Read here:

- **OBJ** made only of ``v x y z`` lines (three numbers), ``vt`` (two or three numbers,
  the same on every line) and ``vn`` lines, ``f`` lines whose corners all have one form
  (``a``, ``a/b``, ``a//c`` or ``a/b/c``, positive indices within the records), as
  triangles, quads or larger polygons (triangulated in trimesh's order), ``#`` comment
  lines, ``s``, ``o`` and ``g`` lines and empty lines, in ASCII with LF or CRLF line ends
  (trimesh, not splitting objects or groups, reads such a file as one part whatever its
  ``o`` and ``g`` lines say). As trimesh does with ``process=False``: without texture or
  normal indices, the vertices no face uses are dropped and the faces renumbered (the
  kept vertices stay in file order); with them, a vertex is made per distinct (position,
  texture, normal) corner, in the order trimesh's ``unmerge_faces`` gives them (its
  algorithm followed step by step, with the same numpy calls).
- **PLY** in ``ascii``, ``binary_little_endian`` or ``binary_big_endian``: a ``vertex``
  element with float or double ``x y z`` and optionally ``nx ny nz`` (float or double)
  and ``red green blue`` (``alpha``) as uchar (other scalar properties, such as a
  scanner's ``confidence``, are ignored, as trimesh ignores them), then a ``face``
  element with one list property ``vertex_indices`` (or ``vertex_index``) of integers
  whose counts are all 3 or all 4 (quads split as trimesh splits them).
- **STL** in binary form: three vertices per triangle, as trimesh reads it.

Anything else declines: OBJ vertex colours or a fourth coordinate, corners of mixed
forms or referring to records the file lacks, faces all of one size above four,
materials, line continuations, non-ASCII bytes, comments after data on a line; PLY
texture files and coordinates, vertex list properties, other elements, face properties
besides the index list, mixed or larger polygons, a body whose length or line count does
not match the header, a face index outside the vertex list (trimesh's path names those
errors as it always did); ASCII STL.

``GLSHADE_MESH_READER=trimesh`` turns this reader off (every file goes to trimesh).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from glshade import env
from glshade.errors import MeshError
from glshade.meshes.mesh import Mesh
from glshade.meshes.native_obj import obj_arrays
from glshade.meshes.native_ply import ply_arrays
from glshade.meshes.native_text import Parsed
from glshade.meshes.policy import Loader, printable

__all__ = ["READER_ENV", "Parsed", "obj_arrays", "ply_arrays", "read_native", "stl_arrays"]

READER_ENV = "GLSHADE_MESH_READER"
"""Environment variable (declared in :mod:`glshade.env`): ``auto`` (the default: OBJ and
PLY read here where possible) or ``trimesh`` (every file read by trimesh)."""


def read_native(path: Path, ext: str, data: bytes, loader: Loader) -> list[Mesh] | None:
    """The meshes of an OBJ, PLY or STL file read without trimesh, or None to let trimesh
    read it.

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
    elif ext == "stl":
        got = stl_arrays(data)
    else:
        return None
    if got is None:
        return None
    return [_mesh(path, got, loader)]


_STL_TRIANGLE = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")])


def stl_arrays(data: bytes) -> Parsed | None:
    """Vertices and triangles of a binary STL, or None (an ASCII STL, or a length that
    does not match the triangle count, goes to trimesh).

    Parameters
    ----------
    data : bytes
        The whole file.

    Returns
    -------
    Parsed or None
        Three vertices per triangle, in file order, and faces ``0 1 2``, ``3 4 5``...:
        what trimesh's binary STL reader gives (the facet normals and attribute bytes are
        not used by glshade).
    """
    if len(data) < 84:
        return None
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    if count == 0 or len(data) != 84 + count * _STL_TRIANGLE.itemsize:
        return None
    triangles = np.frombuffer(data, dtype=_STL_TRIANGLE, count=count, offset=84)
    vertices = triangles["corners"].reshape(-1, 3).astype(np.float64)
    return Parsed(vertices, np.arange(3 * count, dtype=np.int64).reshape(-1, 3))


def _mesh(path: Path, got: Parsed, loader: Loader) -> Mesh:
    """The :class:`Mesh` :func:`glshade.meshes.attributes.mesh_from_trimesh` makes of the
    same arrays (identity transform, no texture, no material; texture coordinates are
    carried, and not listed as used, as there)."""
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
            uvs=got.uvs,
            material={},
            source=str(path),
            report={"used": used, "ignored": list(loader.dropped)},
        )
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None
