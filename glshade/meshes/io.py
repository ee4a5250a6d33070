"""Reading mesh files (OBJ, PLY, STL, OFF, GLB/glTF) into a :class:`~glshade.meshes.mesh.Mesh`.

trimesh does the parsing. Files are read with ``process=False``: vertices are neither
welded nor reordered here (the normals code welds by position), so an OBJ split along UV
seams, or an STL with three vertices per triangle, keeps its vertex count.
:func:`load_meshes` keeps a scene's (glTF, multi-material OBJ) parts apart, each with its
node's transform applied; :func:`load_mesh` concatenates them. Polygons are triangulated by
trimesh.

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

import functools
import os
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import trimesh

import glshade.meshes.attributes as attributes
from glshade.errors import MeshError
from glshade.files import read_regular_file, regular_file
from glshade.meshes.filechecks import check_declared, file_object, prepare, resolver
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


_OBJ_MTLLIB = re.compile(rb"^[ \t]*mtllib[ \t]+([^\r\n#]+)", re.MULTILINE)
_MTL_MAP_KD = re.compile(r"^[ \t]*map_Kd[ \t]+([^\r\n#]+)", re.MULTILINE | re.IGNORECASE)


def _check_obj_textures(path: Path, data: bytes) -> None:
    """MeshError if a material library or a ``map_Kd`` image an OBJ names is missing or
    cannot be decoded (trimesh would log a warning and drop the texture)."""
    for raw in _OBJ_MTLLIB.findall(data):
        name = raw.decode(errors="replace").strip()
        mtl = _regular(path.parent / name, f"{path}: mtllib {name}")
        text = read_regular_file(mtl, "material library", MeshError).decode(errors="replace")
        for value in _MTL_MAP_KD.findall(text):
            image = value.split()[-1]  # options (-s 1 1 1, -clamp on) come first
            _check_image(mtl.parent / image, f"{mtl}: map_Kd {image}")


def _regular(path: Path, what: str) -> Path:
    """``path`` if it is a regular file, else MeshError naming ``what`` and the reason the
    shared check gives (no such file, a link loop, a FIFO, ...), then the path."""
    try:
        return regular_file(path, "file", MeshError)
    except MeshError as exc:
        reason = str(exc).removeprefix(f"{path}: ")
        raise MeshError(f"{what}: {reason} ({path})") from None


def _check_image(path: Path, what: str) -> None:
    """MeshError naming ``what`` if the image at ``path`` is missing or undecodable."""
    from PIL import Image, UnidentifiedImageError

    _regular(path, what)  # a FIFO or a device would block the decoder
    try:
        with Image.open(path) as img:
            img.load()
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise MeshError(f"{what}: cannot decode the image ({exc})") from None


def _check_gltf_images(path: Path, data: bytes) -> None:
    """MeshError if a ``.gltf`` names an external image file that is missing or broken."""
    import json

    try:
        doc = json.loads(data)
    except ValueError:
        return  # trimesh reports the syntax error
    for image in doc.get("images", []) if isinstance(doc, dict) else []:
        uri = image.get("uri") if isinstance(image, dict) else None
        if isinstance(uri, str) and not uri.startswith("data:"):
            _check_image(path.parent / uri, f"{path}: image {uri}")


def _read_error(path: Path, ext: str, exc: Exception) -> MeshError:
    if isinstance(exc, ImportError):
        detail = "it is neither valid binary data nor UTF-8 text"
    else:
        detail = f"{type(exc).__name__}: {exc}".strip()
    return MeshError(
        f"{path}: cannot parse the file as {ext.upper()} ({detail}); "
        "is the file complete and of the type its extension says?"
    )


def _checked(path: Path) -> tuple[str, bytes]:
    """The extension and bytes of a mesh file, or MeshError naming what is wrong."""
    path = regular_file(path, "mesh file", MeshError)  # no FIFO, device, link loop
    ext = path.suffix.lower().lstrip(".")
    if ext not in SUPPORTED_EXTENSIONS:
        shown = f"'.{ext}'" if ext else "no extension"
        raise MeshError(
            f"{path}: cannot tell the mesh format from {shown}; supported extensions: "
            + ", ".join("." + e for e in SUPPORTED_EXTENSIONS)
        )
    declared = functools.partial(check_declared, path, ext)  # priced before the read
    data = read_regular_file(path, "mesh file", MeshError, head_check=declared)
    if not data:
        raise MeshError(f"{path}: the file is empty")
    data = prepare(path, ext, data)  # memory budget, OBJ fixes (filechecks.py)
    if ext == "obj":
        _check_obj_indices(path, data)
    return ext, data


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
        concatenated with their node transforms applied, and only the positions are kept
        (:func:`load_meshes` keeps each part with its normals, colours and material).

    Raises
    ------
    MeshError
        The file is missing, a directory, of an unsupported type, unreadable, has no
        triangles, a face index out of range, or non-finite coordinates.

    See Also
    --------
    load_meshes : every part of a file, with its normals, colours and material.

    Examples
    --------
    >>> import glshade
    >>> bunny = glshade.load_mesh("examples/bunny.obj")
    >>> bunny.name, bunny.vertices.shape, bunny.faces.shape, bunny.faces.dtype
    ('bunny', (1839, 3), (3674, 3), dtype('int64'))
    >>> glshade.load_mesh("nothing.obj")
    Traceback (most recent call last):
    ...
    glshade.errors.MeshError: nothing.obj: no such file
    """
    parts = load_meshes(path)
    if len(parts) == 1:
        one = parts[0]
        return one if name is None else replace(one, name=name)
    offsets = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
    return Mesh(
        np.concatenate([p.vertices for p in parts]),
        np.concatenate([p.faces + o for p, o in zip(parts, offsets, strict=True)]),
        name=name or Path(path).stem,
        source=str(path),
    )


def load_meshes(path: str | os.PathLike[str]) -> list[Mesh]:
    """Read every mesh of a file, one :class:`Mesh` per scene-graph node (glTF/GLB) or per
    material group (OBJ), with what the file says about it (:mod:`glshade.meshes.attributes`).

    Parameters
    ----------
    path : str or path-like
        The file; its extension picks the format (:data:`SUPPORTED_EXTENSIONS`).

    Returns
    -------
    list of Mesh
        In the file's node order. Each part has its node's transform applied to its
        positions (and to its normals, by the inverse transpose), its vertex normals,
        colours, texture coordinates, base-colour texture and material keys when the file
        has them, and ``report`` saying what was used and what was ignored. A part's
        ``name`` is the file's stem, or ``stem:node`` when the file has several.

    Raises
    ------
    MeshError
        As :func:`load_mesh`; also for a texture the file names that is missing or cannot
        be decoded, and for NaN/Inf normals or texture coordinates.

    See Also
    --------
    load_mesh : the parts concatenated into one mesh of positions.

    Examples
    --------
    >>> import glshade
    >>> parts = glshade.load_meshes("examples/teapot.obj")
    >>> [(part.name, part.faces.shape) for part in parts]
    [('teapot', (992, 3))]
    >>> parts[0].source
    'examples/teapot.obj'
    """
    path = Path(path)
    ext, data = _checked(path)
    if ext == "obj":
        _check_obj_textures(path, data)
    elif ext == "gltf":
        _check_gltf_images(path, data)
    try:
        loaded = trimesh.load(
            file_object(data, ext),
            file_type=ext,
            resolver=resolver(path),
            force="scene",
            process=False,
        )
        nodes = [
            (node, *loaded.graph[node]) for node in loaded.graph.nodes_geometry
        ]  # (node name, 4x4 transform, geometry name)
        geometry = loaded.geometry
    except MeshError:
        raise
    except Exception as exc:  # trimesh raises whatever its parsers hit
        raise _read_error(path, ext, exc) from exc
    parts = []
    for node, transform, geom_name in nodes:
        g = geometry[geom_name]
        if not isinstance(g, trimesh.Trimesh) or len(g.faces) == 0:
            continue  # points and lines: nothing to shade
        label = path.stem if len(nodes) == 1 else f"{path.stem}:{node}"
        try:
            parts.append(attributes.mesh_from_trimesh(g, np.asarray(transform), label, path))
        except MeshError as exc:
            raise MeshError(f"{path}: {exc}") from None
    if not parts:
        raise MeshError(
            f"{path}: the file contains no triangles (only points or lines, or content "
            f"trimesh did not recognize as {ext.upper()})"
        )
    return parts
