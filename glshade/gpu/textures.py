"""A mesh's base-colour texture on the GPU (sampled by ``shaders/material.glsl``)."""

from __future__ import annotations

import numpy as np

from glshade.errors import RenderError
from glshade.gpu.limits import GLLimits


def base_color_texture(ctx, mesh, limits: GLLimits):
    """An RGB32F texture of ``mesh.texture`` (linear RGB, row 0 the top of the image):
    rows uploaded bottom first so that v = 0 is the image's bottom edge, bilinear filter,
    clamped to the edge, no mipmaps (what :func:`glshade.geometry.surface.sample_bilinear`
    computes)."""
    h, w = mesh.texture.shape[:2]
    top = limits.max_texture_size
    if w > top or h > top:
        raise RenderError(
            f"{mesh.source or mesh.name}: texture of {w}x{h} texels exceeds this GL's limit "
            f"of {top} per side"
        )
    data = np.ascontiguousarray(mesh.texture[::-1], dtype=np.float32)
    tex = ctx.texture((w, h), 3, data.tobytes(), dtype="f4", alignment=4)
    tex.filter = (ctx.LINEAR, ctx.LINEAR)
    tex.repeat_x = tex.repeat_y = False
    return tex
