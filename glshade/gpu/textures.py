"""A mesh's base-colour texture on the GPU (sampled by ``shaders/material.glsl``)."""

from __future__ import annotations

import numpy as np

from glshade.errors import RenderError
from glshade.gpu.limits import GLLimits
from glshade.meshes.texture import Sampler

#: The texture unit of the emissive texture (the others are in :mod:`glshade.gpu.uniforms`).
UNIT_EMISSIVE = 7


def base_color_texture(ctx, mesh, limits: GLLimits):
    """An RGBA32F texture of ``mesh.texture`` (linear RGB, alpha 1 where the mesh has none;
    row 0 the top of the image): rows uploaded bottom first so that v = 0 is the image's
    bottom edge, with the mesh's :class:`~glshade.meshes.texture.Sampler` (wrap and filter
    modes, mipmaps built where the minification filter reads them), which
    :func:`glshade.meshes.texture.sample` computes where the texture is magnified."""
    return _texture(ctx, mesh, mesh.texture, mesh.sampler, limits)


def emissive_texture(ctx, mesh, limits: GLLimits):
    """An RGBA32F texture of ``mesh.emissive_texture`` as :func:`base_color_texture`
    makes one, with ``mesh.emissive_sampler``; a 1x1 white texture for a mesh without
    one (its emissive colour is then ``mesh.emissive`` alone)."""
    if mesh.emissive_texture is None:
        return _texture(ctx, mesh, np.ones((1, 1, 3), np.float32), None, limits)
    return _texture(ctx, mesh, mesh.emissive_texture, mesh.emissive_sampler, limits)


def _texture(ctx, mesh, image: np.ndarray, sampler: Sampler | None, limits: GLLimits):
    h, w = image.shape[:2]
    top = limits.max_texture_size
    if w > top or h > top:
        raise RenderError(
            f"{mesh.source or mesh.name}: texture of {w}x{h} texels exceeds this GL's limit "
            f"of {top} per side"
        )
    rgba = np.ones((h, w, 4), dtype=np.float32)
    rgba[..., : image.shape[2]] = image[::-1]
    tex = ctx.texture((w, h), 4, rgba.tobytes(), dtype="f4", alignment=4)
    sampler = sampler or Sampler()
    if sampler.mipmaps:
        tex.build_mipmaps()
    tex.filter = (getattr(ctx, sampler.min_filter), getattr(ctx, sampler.mag_filter))
    tex.repeat_x = sampler.wrap_s == "REPEAT"  # MIRRORED_REPEAT folds in the shader, clamped
    tex.repeat_y = sampler.wrap_t == "REPEAT"
    return tex


def _mirror(sampler: Sampler | None) -> tuple[float, float]:
    sampler = sampler or Sampler()
    return float(sampler.wrap_s == "MIRRORED_REPEAT"), float(sampler.wrap_t == "MIRRORED_REPEAT")


def bind_material(prog, tex, mesh, unit: int, set_uniform, emissive=None) -> None:
    """The uniforms of ``shaders/material.glsl``: the emissive colour, and with a
    base-colour texture ``tex`` (or None) bound to ``unit``, its sampler's, the alpha
    mask's and the emissive texture's (``emissive``, bound to :data:`UNIT_EMISSIVE`)
    (``set_uniform(prog, name, value)`` skips a uniform the program does not use)."""
    set_uniform(prog, "u_emissive", tuple(float(x) for x in mesh.emissive))
    if mesh.alpha_mode == "BLEND":
        set_uniform(prog, "u_alpha", float(mesh.alpha))
    if tex is None:
        return
    tex.use(unit)
    set_uniform(prog, "u_base_color", unit)
    set_uniform(prog, "u_tex_mirror", _mirror(mesh.sampler))
    if emissive is not None:
        emissive.use(UNIT_EMISSIVE)
        set_uniform(prog, "u_emissive_map", UNIT_EMISSIVE)
        set_uniform(prog, "u_emissive_mirror", _mirror(mesh.emissive_sampler))
    if mesh.alpha_mode == "MASK":
        set_uniform(prog, "u_alpha", float(mesh.alpha))
        set_uniform(prog, "u_alpha_cutoff", float(mesh.alpha_cutoff))
