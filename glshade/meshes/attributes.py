"""What a mesh file says beyond positions: normals, colours, texture, material.

One function, :func:`mesh_from_trimesh`, turns a part that trimesh parsed (one glTF node's
geometry, one OBJ material group, a PLY, ...) into a :class:`~glshade.meshes.mesh.Mesh`
with its node transform applied, and records in ``Mesh.report`` what was used and what
glshade ignores, so nothing in the file is dropped silently (``glshade render --explain``
prints it).

Colour conventions (glTF 2.0 §3.9, and what OBJ/PLY exporters write):

- ``baseColorFactor`` and ``COLOR_0`` are linear; used as they are.
- ``baseColorTexture`` and ``map_Kd`` images are sRGB-encoded; decoded to linear here.
- PLY/OBJ 8-bit vertex colours are sRGB-encoded; decoded to linear.
- MTL ``Kd`` / ``Ks`` are taken as linear RGB, ``Ns`` as the Phong exponent.

trimesh keeps the normals a file gives in its cache; ``Trimesh.vertex_normals`` would
compute them from the faces when the file has none, which is not "the file's normals", so
they are read from the cache only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from glshade.errors import MeshError
from glshade.meshes.mesh import Mesh


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Decode sRGB values in [0, 1] to linear (IEC 61966-2-1), any shape, float64."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _file_normals(g: trimesh.Trimesh) -> np.ndarray | None:
    got = g._cache.cache.get("vertex_normals")  # only set when the file had normals
    if got is None or np.shape(got) != np.shape(g.vertices):
        return None
    return np.asarray(got, dtype=np.float64)


def _image(img: object, what: str) -> np.ndarray:
    """(h, w, 3) float32 linear RGB of a PIL image (sRGB-encoded), row 0 the top."""
    try:
        rgb = np.asarray(img.convert("RGB"), dtype=np.float64) / 255.0
    except Exception as exc:  # PIL raises many kinds for a broken image
        raise MeshError(f"{what}: cannot decode the image ({type(exc).__name__}: {exc})") from None
    return srgb_to_linear(rgb).astype(np.float32)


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


def mesh_from_trimesh(g: trimesh.Trimesh, transform: np.ndarray, name: str, path: Path) -> Mesh:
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
    """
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
    colors = uvs = texture = None
    material: dict = {}
    visual = g.visual
    kind = getattr(visual, "kind", None)
    is_gltf = path.suffix.lower() in (".glb", ".gltf")
    if kind == "vertex":
        raw = np.asarray(visual.vertex_colors, dtype=np.float64)[:, :3] / 255.0
        colors = raw if is_gltf else srgb_to_linear(raw)
        used.append("vertex colours (COLOR_0)" if is_gltf else "vertex colours")
    elif kind == "texture":
        attrs = getattr(visual, "vertex_attributes", {}) or {}
        if "color" in attrs and len(attrs["color"]) == len(vertices):
            raw = np.asarray(attrs["color"], dtype=np.float64)[:, :3]
            colors = raw / 255.0 if raw.max() > 1.0 else raw
            used.append("vertex colours (COLOR_0)")
        mat = visual.material
        image = None
        if isinstance(mat, trimesh.visual.material.PBRMaterial):
            factor = mat.baseColorFactor
            if factor is not None:
                material["color"] = tuple(float(x) / 255.0 for x in np.asarray(factor)[:3])
                used.append("baseColorFactor")
            image = mat.baseColorTexture
            if image is not None:
                used.append("baseColorTexture")
            for key in (
                "metallicFactor",
                "roughnessFactor",
                "metallicRoughnessTexture",
                "normalTexture",
                "occlusionTexture",
                "emissiveTexture",
                "emissiveFactor",
            ):
                value = getattr(mat, key, None)
                if value is not None and not (key == "emissiveFactor" and not np.any(value)):
                    ignored.append(key)
            if getattr(mat, "alphaMode", None) not in (None, "OPAQUE"):
                ignored.append(f"alphaMode {mat.alphaMode}")
        elif isinstance(mat, trimesh.visual.material.SimpleMaterial):
            given = {k.lower(): v for k, v in (mat.kwargs or {}).items()}
            if "kd" in given:
                material["color"] = tuple(float(x) for x in np.asarray(given["kd"])[:3])
                used.append("Kd")
            if "ks" in given:
                material["specular_color"] = tuple(float(x) for x in np.asarray(given["ks"])[:3])
                used.append("Ks")
            if "ns" in given and float(np.asarray(given["ns"]).ravel()[0]) > 0.0:
                material["shininess"] = float(np.asarray(given["ns"]).ravel()[0])
                used.append("Ns")
            image = mat.image
            if image is not None:
                used.append("map_Kd")
            for key in sorted(set(given) - {"kd", "ks", "ns"}):
                ignored.append(key.capitalize() if len(key) == 2 else key)
        if image is not None:
            raw_uv = getattr(visual, "uv", None)
            if raw_uv is None or len(raw_uv) != len(vertices):
                ignored.append("texture (no texture coordinates)")
            else:
                uvs = np.asarray(raw_uv, dtype=np.float64)
                texture = _image(image, f"{name} texture")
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
        material=material,
        source=str(path),
        report=report,
    )
