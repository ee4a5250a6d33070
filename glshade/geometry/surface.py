"""What multiplies the material colour Cm per pixel: vertex colours and a base-colour
texture (SPEC §7), for the upload and for the numpy oracle.

The GPU interpolates the corner colours and texture coordinates with the barycentrics'
own weights and samples the texture with the mesh's sampler (``shaders/material.glsl``).
:func:`pixel_colors` is the same in float64: the b-weighted mean of the corner values, and
:func:`glshade.meshes.texture.sample` (wrap modes, filters, OpenGL's texel centres
``(i + 0.5) / w``, v pointing up: texture row 0 of the image is v = 1).
"""

from __future__ import annotations

import numpy as np

from glshade.meshes.texture import Sampler, sample, sample_lod


def has_surface_color(mesh) -> tuple[bool, bool, bool, bool, bool]:
    """(vertex colours, base-colour texture, alpha mask, emissive colour, alpha blending)
    that a mesh's draw compiles in."""
    textured = mesh.texture is not None
    mask = textured and mesh.alpha_mode == "MASK"
    emissive = any(x > 0.0 for x in mesh.emissive)
    return mesh.colors is not None, textured, mask, emissive, mesh.alpha_mode == "BLEND"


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
    texture : (h, w, c) float
        Row 0 the top of the image (v = 1).
    uv : (n, 2) float64

    Returns
    -------
    (n, c) float64
    """
    clamped = Sampler("CLAMP_TO_EDGE", "CLAMP_TO_EDGE", "LINEAR", "LINEAR")
    return sample(texture, uv, clamped)


def pixel_alpha(mesh, idx: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) float64 the alpha an ``alpha_mode = "MASK"`` mesh has at pixels of triangles
    ``idx`` with barycentrics ``b`` (n, 3): its ``alpha`` times the texture's."""
    alpha = np.full(len(idx), float(mesh.alpha))
    if mesh.texture is not None and mesh.texture.shape[2] == 4:
        uv = np.einsum("nk,nkc->nc", b, mesh.uvs[mesh.faces[idx]])
        alpha *= sample(mesh.texture[..., 3:], uv, mesh.sampler)[:, 0]
    return alpha


def _sample(texture, uv, sampler, grad):
    """The texture at ``uv``: with the derivatives ``grad`` (n, 2, 2) as the GPU
    minifies (:func:`~glshade.meshes.texture.sample_lod`), else magnified."""
    return sample(texture, uv, sampler) if grad is None else sample_lod(texture, uv, sampler, grad)


def pixel_colors(
    mesh, base: np.ndarray, idx: np.ndarray, b: np.ndarray, grad: np.ndarray | None = None
) -> np.ndarray:
    """(n, 3) float64 Cm at pixels of triangles ``idx`` with barycentrics ``b`` (n, 3):
    the material colour ``base`` (3,) times the vertex colours' and the texture's value
    (sampled with the texture coordinates' window derivatives ``grad`` (n, 2, 2) where
    given: mipmaps and the level of detail as the GPU takes them)."""
    cm = np.broadcast_to(np.asarray(base, dtype=np.float64), (len(idx), 3)).copy()
    corners = mesh.faces[idx]  # (n, 3) vertex indices
    if mesh.colors is not None:
        cm *= np.einsum("nk,nkc->nc", b, mesh.colors[corners])
    if mesh.texture is not None:
        uv = np.einsum("nk,nkc->nc", b, mesh.uvs[corners])
        cm *= _sample(mesh.texture, uv, mesh.sampler, grad)[:, :3]
    return cm


def pixel_emissive(
    mesh, idx: np.ndarray, b: np.ndarray, grad: np.ndarray | None = None
) -> np.ndarray:
    """(n, 3) float64 the light emitted at pixels of triangles ``idx`` with barycentrics
    ``b`` (n, 3): ``mesh.emissive`` times the emissive texture sampled at the texture
    coordinates (glTF ``emissiveTexture``), or ``mesh.emissive`` alone."""
    out = np.broadcast_to(np.asarray(mesh.emissive, dtype=np.float64), (len(idx), 3))
    if mesh.emissive_texture is None or not any(mesh.emissive):
        return out
    uv = np.einsum("nk,nkc->nc", b, mesh.uvs[mesh.faces[idx]])
    return out * _sample(mesh.emissive_texture, uv, mesh.emissive_sampler, grad)
