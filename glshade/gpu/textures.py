"""A mesh's base-colour texture on the GPU (sampled by ``shaders/material.glsl``)."""

from __future__ import annotations

import numpy as np

from glshade.errors import RenderError
from glshade.gpu.limits import GLLimits
from glshade.meshes.texture import Sampler


def base_color_texture(ctx, mesh, limits: GLLimits):
    """An RGBA32F texture of ``mesh.texture`` (linear RGB, alpha 1 where the mesh has none;
    row 0 the top of the image): rows uploaded bottom first so that v = 0 is the image's
    bottom edge, with the mesh's :class:`~glshade.meshes.texture.Sampler` (wrap and filter
    modes, mipmaps built where the minification filter reads them), which
    :func:`glshade.meshes.texture.sample` computes where the texture is magnified."""
    h, w = mesh.texture.shape[:2]
    top = limits.max_texture_size
    if w > top or h > top:
        raise RenderError(
            f"{mesh.source or mesh.name}: texture of {w}x{h} texels exceeds this GL's limit "
            f"of {top} per side"
        )
    rgba = np.ones((h, w, 4), dtype=np.float32)
    rgba[..., : mesh.texture.shape[2]] = mesh.texture[::-1]
    tex = ctx.texture((w, h), 4, rgba.tobytes(), dtype="f4", alignment=4)
    sampler = mesh.sampler or Sampler()
    if sampler.mipmaps:
        tex.build_mipmaps()
    tex.filter = (getattr(ctx, sampler.min_filter), getattr(ctx, sampler.mag_filter))
    tex.repeat_x = sampler.wrap_s == "REPEAT"  # MIRRORED_REPEAT folds in the shader, clamped
    tex.repeat_y = sampler.wrap_t == "REPEAT"
    return tex


def bind_material(prog, tex, mesh, unit: int, set_uniform) -> None:
    """The uniforms of ``shaders/material.glsl``: the emissive colour, and with a
    base-colour texture ``tex`` (or None) bound to ``unit``, its sampler's and the alpha
    mask's (``set_uniform(prog, name, value)`` skips a uniform the program does not use)."""
    set_uniform(prog, "u_emissive", tuple(float(x) for x in mesh.emissive))
    if tex is None:
        return
    tex.use(unit)
    sampler = mesh.sampler or Sampler()
    set_uniform(prog, "u_base_color", unit)
    mirror = (
        float(sampler.wrap_s == "MIRRORED_REPEAT"),
        float(sampler.wrap_t == "MIRRORED_REPEAT"),
    )
    set_uniform(prog, "u_tex_mirror", mirror)
    if mesh.alpha_mode == "MASK":
        set_uniform(prog, "u_alpha", float(mesh.alpha))
        set_uniform(prog, "u_alpha_cutoff", float(mesh.alpha_cutoff))
