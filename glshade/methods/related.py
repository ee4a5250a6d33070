"""Two methods from the seed paper's related work, shipped the way a third party ships
one: this module imports only glshade's public API, and glshade's own pyproject registers
them under the entry-point group ``glshade.methods``.

- ``hybrid`` (Hast, Barrera & Bengtsson, the paper's ref. [12]): Gouraud for the diffuse
  term, Phong for the specular term.
- ``schlick`` (the paper's ref. [11]): Phong's normal interpolation with Schlick's
  rational specular ``x / (n - n x + x)`` instead of ``x^n``.
"""

from __future__ import annotations

import numpy as np

from glshade import Method


class Hybrid(Method):
    """``I = Cm ka + sum Il (kd Cm d_g + ks Cs s_p)``: ``d_g`` Gouraud's (lit at the
    vertices, interpolated), ``s_p`` Phong's (per-pixel renormalized normal, gated by its
    own N.L > 0). With ks = 0 it is ``gouraud``; its specular part is ``phong``'s."""

    name = "hybrid"
    description = "Gouraud's diffuse per vertex + Phong's specular per pixel (Hast et al.)"
    glsl = "hybrid.glsl"
    vertex_normal = True
    position = "lighting"
    normal = True

    def evaluate(self, px) -> np.ndarray:
        if px.surface_color:  # lit at the vertices with Cm = 1, times the pixel's Cm
            corner = px.lighting(px.vertex_normals, px.triangles, specular=False, cm=np.ones(3))
            diffuse = np.einsum("nk,nkc->nc", px.b, corner[px.idx]) * px.material_color
        else:
            corner = px.lighting(px.vertex_normals, px.triangles, specular=False)  # (m, 3, 3)
            diffuse = np.einsum("nk,nkc->nc", px.b, corner[px.idx])
        return diffuse + px.lighting(px.phong_normals(), px.positions, diffuse=False)


class Schlick(Method):
    """Phong with ``x^n`` replaced by Schlick's ``x / (n - n x + x)``, x = clamp(N.H, 0, 1):
    no ``pow``, one division; a broader highlight than ``x^n`` for the same n."""

    name = "schlick"
    description = "Phong's normal with Schlick's rational specular x / (n - n x + x)"
    glsl = "schlick.glsl"
    vertex_normal = True
    position = "lighting"
    replaces = frozenset({"specular"})
    normal = True

    def evaluate(self, px) -> np.ndarray:
        n = px.material.shininess
        return px.lighting(
            px.phong_normals(), px.positions, specular_term=lambda x: x / (n - n * x + x)
        )


HYBRID = Hybrid()
SCHLICK = Schlick()
