"""Reading mesh files (OBJ, PLY, STL, OFF, GLB/glTF) into a :class:`~glshade.meshes.mesh.Mesh`.

trimesh does the parsing, except for the plain OBJ and PLY files that
:mod:`glshade.meshes.native` reads with numpy to the same result without importing
trimesh (and scipy with it). Files are read with ``process=False``: vertices are neither
welded nor reordered here (the normals code welds by position), so an OBJ split along UV
seams, or an STL with three vertices per triangle, keeps its vertex count.
:func:`load_meshes` keeps a scene's (glTF, multi-material OBJ) parts apart, each with its
node's transform applied; :func:`load_mesh` concatenates them. Polygons are triangulated as
trimesh triangulates them.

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

from glshade.errors import MeshError
from glshade.files import read_regular_file, regular_file
from glshade.meshes.filechecks import check_declared, file_object, prepare, resolver
from glshade.meshes.mesh import Mesh
from glshade.meshes.policy import Loader, current, printable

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
_OBJ_USEMTL = re.compile(rb"^[ \t]*usemtl[ \t]+([^\r\n#]+)", re.MULTILINE)
#: The material library glshade hands trimesh in place of the file's: only the names (the
#: materials themselves are read by :mod:`glshade.meshes.mtl`).
_NAMES_MTL = "glshade-material-names.mtl"


def _library_names(raw: str, base: Path) -> list[str]:
    """The file names of an ``mtllib`` line: the whole rest of the line when that file
    exists (a name with spaces), else each word (the specification allows a list)."""
    whole = raw.strip()
    if (base / whole).exists() or len(whole.split()) == 1:
        return [whole]
    return whole.split()


def _obj_materials(path: Path, data: bytes, loader: Loader) -> dict:
    """Material name -> :class:`~glshade.meshes.mtl.MtlMaterial` of every library the OBJ
    names; a library that is missing, unreadable or outside the folder is dropped under
    the loader's policy (the parts keep the default material)."""
    from glshade.meshes.mtl import parse_mtl

    out: dict = {}
    for raw in _OBJ_MTLLIB.findall(data):
        for name in _library_names(raw.decode(errors="replace"), path.parent):
            shown = f"mtllib {printable(name)}"
            target, why = loader.resolve(name)
            if target is None:
                loader.drop(shown, why, "the default material is used")
                continue
            try:
                mtl = regular_file(target, "file", MeshError)
                text = read_regular_file(mtl, "material library", MeshError)
            except MeshError as exc:
                reason = str(exc).removeprefix(f"{target}: ")
                loader.drop(shown, f"{reason} ({target})", "the default material is used")
                continue
            out.update(parse_mtl(text.decode(errors="replace"), mtl.parent, loader))
    return out


def _names_only(data: bytes) -> tuple[bytes, bytes]:
    """The OBJ bytes with its ``mtllib`` lines replaced by one naming
    :data:`_NAMES_MTL`, and that library's text (a ``newmtl`` per ``usemtl`` name), so
    trimesh keeps the parts apart by material name and reads no material itself."""
    names = sorted({n.strip() for n in _OBJ_USEMTL.findall(data)})
    body = _OBJ_MTLLIB.sub(b"", data)
    if not names:
        return body, b""
    lib = b"".join(b"newmtl " + n + b"\n" for n in names)
    return b"mtllib " + _NAMES_MTL.encode() + b"\n" + body, lib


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


class _NamesResolver:
    """trimesh's file resolver, answering for :data:`_NAMES_MTL` with the names-only
    library (everything else as the wrapped resolver does)."""

    def __init__(self, inner, names_lib: bytes) -> None:
        self.inner = inner
        self.names_lib = names_lib
        self.parent = getattr(inner, "parent", None)
        self.file_name = getattr(inner, "file_name", None)
        self.file_path = getattr(inner, "file_path", None)

    def get(self, name: str) -> bytes:
        if name.strip() == _NAMES_MTL:
            return self.names_lib
        raise MeshError(f"{name}: glshade reads an OBJ's materials itself")

    def __getitem__(self, name: str) -> bytes:
        return self.get(name)

    def __getattr__(self, key: str):
        return getattr(self.inner, key)


#: The lights, cameras and notes of the glTF files read last (at most 16), by path, for a
#: scene that sets none; see :func:`file_scene`.
_LAST_SCENE: dict = {}


def file_scene(path: str | os.PathLike[str]):
    """The :class:`~glshade.meshes.gltf.GltfFile` (lights, cameras, notes) of the glTF
    file ``path`` as :func:`load_meshes` last read it, or None."""
    return _LAST_SCENE.get(str(Path(path)))


def load_meshes(
    path: str | os.PathLike[str],
    strict: bool | None = None,
    allow_outside: bool | None = None,
) -> list[Mesh]:
    """Read every mesh of a file, one :class:`Mesh` per scene-graph node (glTF/GLB) or per
    material group (OBJ), with what the file says about it (:mod:`glshade.meshes.attributes`).

    Parameters
    ----------
    path : str or path-like
        The file; its extension picks the format (:data:`SUPPORTED_EXTENSIONS`).
    strict : bool, optional
        A material library or texture that is missing, broken or outside the model's
        folder is an error instead of a warning (default: ``GLSHADE_STRICT``).
    allow_outside : bool, optional
        Read files outside the model's folder (default: no; see ``docs/files.md``).

    Returns
    -------
    list of Mesh
        In the file's node order. Each part has its node's transform applied to its
        positions (and to its normals, by the inverse transpose), its vertex normals,
        colours, texture coordinates, base-colour texture and material keys when the file
        has them, and ``report`` saying what was used and what was ignored. A part's
        ``name`` is the file's stem, or ``stem:node`` when the file has several.

    ``strict`` and ``allow_outside`` (default: :func:`glshade.meshes.policy.current`)
    say what happens to a material library or texture that is missing, broken or outside
    the model's folder: by default it is dropped with a
    :class:`~glshade.meshes.policy.MeshWarning` and listed under "ignored".

    Raises
    ------
    MeshError
        As :func:`load_mesh`; for NaN/Inf normals or texture coordinates; under ``strict``
        for a material library or texture that cannot be used.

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
    policy = current(strict, allow_outside)
    ext, data = _checked(path)
    loader = Loader(path, policy)
    if ext in ("gltf", "glb"):
        from glshade.meshes.gltf import read_gltf

        got = read_gltf(path, data, loader)
        if not got.parts:
            raise MeshError(
                f"{path}: the file contains no triangles"
                + (f" ({'; '.join(got.notes)})" if got.notes else "")
            )
        for part in got.parts:
            part.report["ignored"] = list(part.report["ignored"]) + loader.dropped + got.notes
        # only the lights, cameras and notes, for the few files read last
        _LAST_SCENE.pop(str(path), None)
        _LAST_SCENE[str(path)] = replace(got, parts=[])
        while len(_LAST_SCENE) > 16:
            _LAST_SCENE.pop(next(iter(_LAST_SCENE)))
        return got.parts
    from glshade.meshes.native import read_native

    native = read_native(path, ext, data, loader)
    if native is not None:  # a plain OBJ or PLY, read without importing trimesh
        return native
    import glshade.meshes.attributes as attributes
    from glshade.meshes.lazy import import_trimesh

    trimesh = import_trimesh()

    materials = {}
    texture_file = ext == "ply" and b"TextureFile" in data[: data.find(b"end_header") + 1]
    if ext == "obj":
        materials = _obj_materials(path, data, loader)
        data, names_lib = _names_only(data)
        res = resolver(path)
        res = _NamesResolver(res, names_lib)
    else:
        res = resolver(path)
    try:
        loaded = trimesh.load(
            file_object(data, ext),
            file_type=ext,
            resolver=res,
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
            part = attributes.mesh_from_trimesh(
                g, np.asarray(transform), printable(label), path, materials, texture_file
            )
        except MeshError as exc:
            raise MeshError(f"{path}: {exc}") from None
        part.report["ignored"] = list(part.report["ignored"]) + loader.dropped
        parts.append(part)
    if not parts:
        raise MeshError(
            f"{path}: the file contains no triangles (only points or lines, or content "
            f"trimesh did not recognize as {ext.upper()})"
        )
    return parts
