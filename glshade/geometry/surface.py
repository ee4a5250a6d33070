"""What multiplies the material colour Cm per pixel: vertex colours and a base-colour
texture (SPEC §7), for the upload and for the numpy oracle.

The GPU interpolates the corner colours and texture coordinates with the barycentrics'
own weights and samples the texture bilinearly, clamped to the edge, without mipmaps
(``shaders/material.glsl``). :func:`pixel_colors` is the same in float64: the b-weighted
mean of the corner values, and :func:`sample_bilinear` with OpenGL's texel centres
(``(i + 0.5) / w``) and v pointing up (texture row 0 of the image is v = 1).
"""

from __future__ import annotations

import numpy as np


def has_surface_color(mesh) -> tuple[bool, bool]:
    """(vertex colours, base-colour texture) that a mesh's draw compiles in."""
    return mesh.colors is not None, mesh.texture is not None


def corner_attributes(mesh, vertex_color: bool, base_texture: bool) -> tuple[np.ndarray, list]:
    """(m, 3, k) float32 per-corner colours and/or texture coordinates, and their
    attribute parts [(name, format, bytes)], in the order ``in_color``, ``in_uv``."""
    faces = mesh.faces
    cols, parts = [], []
    if vertex_color:
        cols.append(mesh.colors[faces])
        parts.append(("in_color", "3f", 12))
    if base_texture:
        cols.append(mesh.uvs[faces])
        parts.append(("in_uv", "2f", 8))
    return np.concatenate(cols, axis=2).astype(np.float32), parts


def sample_bilinear(texture: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Bilinear samples of a texture at texture coordinates, clamped to the edge.

    Parameters
    ----------
    texture : (h, w, 3) float
        Row 0 the top of the image (v = 1).
    uv : (n, 2) float64

    Returns
    -------
    (n, 3) float64
    """
    h, w = texture.shape[:2]
    tex = np.asarray(texture, dtype=np.float64)[::-1]  # row j <-> v = (j + 0.5) / h
    x = uv[:, 0] * w - 0.5
    y = uv[:, 1] * h - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    i0 = np.clip(x0.astype(np.int64), 0, w - 1)
    i1 = np.clip(x0.astype(np.int64) + 1, 0, w - 1)
    j0 = np.clip(y0.astype(np.int64), 0, h - 1)
    j1 = np.clip(y0.astype(np.int64) + 1, 0, h - 1)
    top = (1 - fx) * tex[j0, i0] + fx * tex[j0, i1]
    bottom = (1 - fx) * tex[j1, i0] + fx * tex[j1, i1]
    return (1 - fy) * top + fy * bottom


def pixel_colors(mesh, base: np.ndarray, idx: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, 3) float64 Cm at pixels of triangles ``idx`` with barycentrics ``b`` (n, 3):
    the material colour ``base`` (3,) times the vertex colours' and the texture's value."""
    cm = np.broadcast_to(np.asarray(base, dtype=np.float64), (len(idx), 3)).copy()
    corners = mesh.faces[idx]  # (n, 3) vertex indices
    if mesh.colors is not None:
        cm *= np.einsum("nk,nkc->nc", b, mesh.colors[corners])
    if mesh.texture is not None:
        uv = np.einsum("nk,nkc->nc", b, mesh.uvs[corners])
        cm *= sample_bilinear(mesh.texture, uv)
    return cm
