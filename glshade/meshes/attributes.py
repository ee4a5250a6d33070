"""What a mesh file says beyond positions: normals, colours, texture, material.

One function, :func:`mesh_from_trimesh`, turns a part that trimesh parsed (one OBJ
material group, a PLY, an STL, an OFF; glTF is read by :mod:`glshade.meshes.gltf`) into a
:class:`~glshade.meshes.mesh.Mesh`
with its node transform applied, and records in ``Mesh.report`` what was used and what
glshade ignores, so nothing in the file is dropped silently (``glshade render --explain``
prints it).

Colour conventions (glTF 2.0 §3.9, and what OBJ/PLY exporters write):

- ``map_Kd`` images (and a PLY's ``TextureFile``) are sRGB-encoded; decoded to linear.
- PLY/OBJ 8-bit vertex colours are sRGB-encoded; decoded to linear.
- MTL ``Kd`` / ``Ks`` are taken as linear RGB, ``Ns`` as the Phong exponent.

trimesh keeps the normals a file gives in its cache; ``Trimesh.vertex_normals`` would
compute them from the faces when the file has none, which is not "the file's normals", so
they are read from the cache only.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from glshade.meshes.mesh import Mesh
from glshade.meshes.texture import Sampler, decode_pil, srgb_to_linear

if TYPE_CHECKING:
    import trimesh


def _file_normals(g) -> np.ndarray | None:
    got = g._cache.cache.get("vertex_normals")  # only set when the file had normals
    if got is None or np.shape(got) != np.shape(g.vertices):
        return None
    return np.asarray(got, dtype=np.float64)


def _place(transform: np.ndarray, vertices: np.ndarray, normals: np.ndarray | None):
    """Positions and normals under a 4x4 node transform (normals by the inverse transpose)."""
    if np.allclose(transform, np.eye(4), rtol=0.0, atol=0.0):
        return vertices, normals
    v = vertices @ transform[:3, :3].T + transform[:3, 3]
    if normals is not None:
        normals = normals @ np.linalg.inv(transform[:3, :3])  # n (M^-1)  ==  (M^-T n^T)^T
    return v, normals


def _unit(n: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 0.0, n / np.where(length > 0.0, length, 1.0), 0.0)


def mesh_from_trimesh(
    g: trimesh.Trimesh,
    transform: np.ndarray,
    name: str,
    path: Path,
    materials: dict | None = None,
    texture_file: bool = False,
) -> Mesh:
    """The :class:`Mesh` of one parsed part, with ``report`` = ``{"used", "ignored"}``.

    Parameters
    ----------
    g : trimesh.Trimesh
        Read with ``process=False`` (vertex order as in the file).
    transform : (4, 4) float64
        The node's world transform.
    name : str
        What the part is called in messages.
    path : Path
        The file (for messages and ``Mesh.source``).
    materials : dict, optional
        An OBJ's materials by name (:func:`glshade.meshes.mtl.parse_mtl`); the part's
        trimesh material is looked up by its name.
    texture_file : bool
        The file (a PLY) names a ``TextureFile``: trimesh's material image is that texture
        (elsewhere trimesh makes a grey placeholder image, which is not used).
    """
    from trimesh.visual import ColorVisuals

    used: list[str] = []
    ignored: list[str] = []
    vertices = np.asarray(g.vertices, dtype=np.float64)
    normals = _file_normals(g)
    if normals is not None:
        used.append("vertex normals")
    if not np.allclose(transform, np.eye(4)):
        used.append("node transform")
    vertices, normals = _place(np.asarray(transform, dtype=np.float64), vertices, normals)
    if normals is not None:
        normals = _unit(normals)
    colors = uvs = texture = sampler = None
    material: dict = {}
    visual = g.visual
    kind = getattr(visual, "kind", None)
    if kind == "vertex":  # trimesh's ColorVisuals with colours per vertex
        assert isinstance(visual, ColorVisuals), "only trimesh's ColorVisuals have kind vertex"
        raw = np.asarray(visual.vertex_colors, dtype=np.float64)[:, :3] / 255.0
        colors = srgb_to_linear(raw)
        used.append("vertex colours")
    elif kind == "texture":
        mat = getattr(visual, "material", None)
        raw_uv = getattr(visual, "uv", None)
        if raw_uv is not None and len(raw_uv) == len(vertices):
            uvs = np.asarray(raw_uv, dtype=np.float64)  # carried; used where a texture is
        found = (materials or {}).get(getattr(mat, "name", None))
        image = getattr(mat, "image", None) if texture_file else None
        if image is not None and uvs is not None:  # a PLY's TextureFile, read by trimesh
            texture, sampler = decode_pil(image)[..., :3], Sampler()
            used += ["texture (TextureFile)", "texture coordinates"]
        if found is not None:
            material = dict(found.material)
            used += found.used
            ignored += found.ignored
            if found.texture is not None:
                if uvs is None:
                    ignored.append("map_Kd (no texture coordinates)")
                else:
                    uvs = found.map_uv(uvs)
                    texture, sampler = found.texture, found.sampler
                    used.append("texture coordinates")
    report = {"used": used, "ignored": ignored}
    return Mesh(
        vertices,
        np.asarray(g.faces, dtype=np.int64).reshape(-1, 3),
        name=name,
        normals=normals,
        colors=colors,
        uvs=uvs,
        texture=texture,
        sampler=sampler,
        material=material,
        source=str(path),
        report=report,
    )
